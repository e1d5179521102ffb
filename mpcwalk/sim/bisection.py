"""The largest push survived, by bracketing and bisection on a monotone pass/fail test.

Survival is assumed monotone in the push magnitude: if a push is survived, every weaker one is.
The search

1. probes ``upper``; while it is survived (up to ``max_expansions`` times) it doubles ``upper``;
2. bisects ``[survived, failed]`` until the bracket is at most ``tolerance`` wide;
3. probes zero only when no probe was survived (the unpushed run may itself fall).

The result keeps every probe, so a table can show how the bracket was found.
"""

from __future__ import annotations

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
