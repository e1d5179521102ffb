"""The largest push survived, by bracketing and bisection on a monotone pass/fail test.

Survival is assumed monotone in the push magnitude: if a push is survived, every weaker one is.
The search

1. probes ``upper``; while it is survived (up to ``max_expansions`` times) it doubles ``upper``;
2. bisects ``[survived, failed]`` until the bracket is at most ``tolerance`` wide;
3. probes zero only when no probe was survived (the unpushed run may itself fall).

The result keeps every probe, so a table can show how the bracket was found.

Survival of a walking robot is not always monotone near its threshold (a push a little larger
may be survived where a smaller one was not: the swing foot lands differently). :func:`scan_survival`
tests that assumption on a grid around the bracket, without assuming it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from ..errors import ParameterError


@dataclass(frozen=True)
class BisectionResult:
    """The bracket around the largest magnitude survived.

    Attributes:
        largest_survived: The largest magnitude probed that was survived, or None when not even
            zero was (the unpushed run fails).
        smallest_failed: The smallest magnitude probed that failed, or None when every probe up
            to the expanded upper bound was survived.
        probes: ``(magnitude, survived)`` of every probe, in the order they were run.
    """

    largest_survived: float | None
    smallest_failed: float | None
    probes: tuple[tuple[float, bool], ...]

    @property
    def evaluations(self) -> int:
        """Number of probes (simulations) run."""
        return len(self.probes)


def largest_survived(survives: Callable[[float], bool], upper: float, tolerance: float,
                     max_expansions: int = 3) -> BisectionResult:
    """Bracket and bisect the largest magnitude for which ``survives`` holds.

    Args:
        survives: Pass/fail test of one magnitude (one simulation), monotone: true below the
            threshold, false above.
        upper: First magnitude probed (> 0), in the unit of the magnitude.
        tolerance: Width of the final bracket (> 0), same unit.
        max_expansions: How many times ``upper`` is doubled while it is survived.

    Returns:
        The bracket and the probes.
    """
    if not upper > 0.0:
        raise ParameterError("upper", upper, "must be > 0")
    if not tolerance > 0.0:
        raise ParameterError("tolerance", tolerance, "must be > 0")
    if max_expansions < 0:
        raise ParameterError("max_expansions", max_expansions, "must be >= 0")
    probes: list[tuple[float, bool]] = []

    def probe(value: float) -> bool:
        result = bool(survives(value))
        probes.append((value, result))
        return result

    low: float | None = None
    high: float | None = upper
    for _ in range(max_expansions + 1):
        if not probe(high):
            break
        low, high = high, 2.0 * high
    else:
        return BisectionResult(low, None, tuple(probes))
    floor = 0.0 if low is None else low
    while high - floor > tolerance:
        middle = 0.5 * (floor + high)
        if probe(middle):
            floor, low = middle, middle
        else:
            high = middle
    if low is None and probe(0.0):
        low = 0.0
    return BisectionResult(low, high, tuple(probes))


@dataclass(frozen=True)
class ScanResult:
    """Pass/fail on a grid of magnitudes, and what it says of the monotonicity bisection assumes.

    Attributes:
        magnitudes: The grid, increasing.
        survived: The outcome at each magnitude.
    """

    magnitudes: tuple[float, ...]
    survived: tuple[bool, ...]

    @property
    def every_survived(self) -> float | None:
        """The largest grid magnitude up to which every grid magnitude was survived (None: not the first)."""
        last = None
        for value, passed in zip(self.magnitudes, self.survived):
            if not passed:
                break
            last = value
        return last

    @property
    def last_survived(self) -> float | None:
        """The largest grid magnitude survived (None: none)."""
        passed = [value for value, ok in zip(self.magnitudes, self.survived) if ok]
        return max(passed) if passed else None

    @property
    def flips(self) -> int:
        """How often the outcome changes along the grid (1 for a monotone test with one threshold inside)."""
        return sum(a != b for a, b in zip(self.survived, self.survived[1:]))

    @property
    def outcomes(self) -> str:
        """The outcomes as a string of ``1`` (survived) and ``0``, in grid order."""
        return "".join("1" if passed else "0" for passed in self.survived)


def scan_grid(low: float, high: float, step: float) -> tuple[float, ...]:
    """The multiples of ``step`` in ``[low, high]`` (at least the one nearest above ``low``).

    Raises:
        ParameterError: Unless ``step > 0`` and ``0 <= low <= high``.
    """
    if not step > 0.0:
        raise ParameterError("scan step", step, "must be > 0")
    if not 0.0 <= low <= high:
        raise ParameterError("scan range", (low, high), "0 <= low <= high")
    first, last = math.ceil(low / step - 1e-9), math.floor(high / step + 1e-9)
    return tuple(step * k for k in range(first, max(first, last) + 1))


def scan_survival(survives: Callable[[float], bool], magnitudes: tuple[float, ...]) -> ScanResult:
    """Run ``survives`` at every magnitude of the grid (no monotonicity assumed)."""
    return ScanResult(tuple(magnitudes), tuple(bool(survives(value)) for value in magnitudes))
