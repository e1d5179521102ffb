"""What an online walker keeps of the cycles it ran: bounded by default.

A walker that runs for hours cannot keep every cycle. Each cycle gives a :class:`CycleRecord`
(the samples it computed with their reference rows, and the generator's diagnostics), handed
to a *history*:

- :class:`RingHistory` (the default): the last ``seconds`` of samples and their cycles, in
  preallocated arrays that are overwritten in turn; memory does not grow with the walk;
- :class:`FullHistory`: every cycle, for offline runs (memory grows with the walk);
- :class:`NoHistory`: nothing (with a per-cycle callback, the caller keeps what it needs).

Both recording histories give a :class:`~mpcwalk.trajectory.WalkTrajectory` of what they hold.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from ..errors import ParameterError
from ..params import WalkingParameters
from ..trajectory import WalkTrajectory

#: Support labels, coded as ``int8`` in the ring buffer.
SUPPORT_LABELS = ("double", "left", "right")
_LABEL_CODES = {label: code for code, label in enumerate(SUPPORT_LABELS)}


@dataclass(frozen=True)
class CycleRecord:
    """The samples one cycle computed, with their reference rows.

    Attributes:
        first_sample: Walk index of the cycle's first sample.
        time: ``(m,)`` sample times [s].
        com_states: ``(m, 3, 2)`` cart-table states ``[c, c', c'']`` of the x and y axes.
        jerks: ``(m, 2)`` jerks applied from each sample [m/s^3].
        zmp_reference: ``(m, 2)`` ZMP reference [m], world frame.
        left_foot: ``(m, 6)`` left sole poses [m, rad].
        right_foot: ``(m, 6)`` right sole poses.
        support: ``(m,)`` support labels.
        output: The generator's cycle output (diagnostics: times, status, iterations).
    """

    first_sample: int
    time: np.ndarray
    com_states: np.ndarray
    jerks: np.ndarray
    zmp_reference: np.ndarray
    left_foot: np.ndarray
    right_foot: np.ndarray
    support: np.ndarray
    output: Any


class History(Protocol):
    """What a walker hands every cycle to."""

    def record(self, record: CycleRecord) -> None:
        """Keep (or not) one cycle."""


@dataclass(frozen=True)
class RecordedSamples:
    """The reference rows of recorded samples, as :meth:`WalkTrajectory.from_states` reads them."""

    params: WalkingParameters
    time: np.ndarray
    zmp: np.ndarray
    left_foot: np.ndarray
    right_foot: np.ndarray
    support: np.ndarray
    schedule: Any = None

    @property
    def sample_count(self) -> int:
        """Number of samples."""
        return len(self.time)


def _diagnostics(outputs: list[Any], starts: list[int], fallback_count: int) -> dict[str, Any]:
    fallbacks = [i for i, o in enumerate(outputs) if o.fell_back]
    return {
        "cycle_times": np.array([o.cycle_time for o in outputs]),
        "build_times": np.array([o.build_time for o in outputs]),
        "solve_times": np.array([o.solve_time for o in outputs]),
        "iterations": np.array([o.iterations for o in outputs]),
        "statuses": [o.status for o in outputs],
        "attempts": [list(getattr(o, "attempts", ())) for o in outputs],
        "active_rows": np.array([getattr(o, "active_rows", 0) for o in outputs]),
        "fallbacks": {"count": fallback_count, "cycles": fallbacks},
        "cycle_samples": np.array(starts),
    }


class NoHistory:
    """Keeps nothing."""

    def record(self, record: CycleRecord) -> None:
        """Drop the cycle."""


class FullHistory:
    """Keeps every cycle (memory grows with the walk: for offline runs)."""

    def __init__(self) -> None:
        self.records: list[CycleRecord] = []

    def record(self, record: CycleRecord) -> None:
        """Keep the cycle."""
        self.records.append(record)

    def trajectory(self, params: WalkingParameters, generator: str,
                   settings: dict[str, Any] | None = None) -> WalkTrajectory:
        """Every sample recorded, with the diagnostics of every cycle."""
        records = self.records

        def stack(name: str, empty: tuple[int, ...]) -> np.ndarray:
            arrays = [getattr(r, name) for r in records]
            return np.concatenate(arrays) if arrays else np.zeros(empty)

        samples = RecordedSamples(params, stack("time", (0,)), stack("zmp_reference", (0, 2)),
                                  stack("left_foot", (0, 6)), stack("right_foot", (0, 6)),
                                  stack("support", (0,)).astype(str))
        outputs = [r.output for r in records]
        diagnostics = _diagnostics(outputs, [r.first_sample for r in records],
                                   sum(o.fell_back for o in outputs))
        diagnostics.update(settings or {})
        return WalkTrajectory.from_states(samples, stack("com_states", (0, 3, 2)),
                                          stack("jerks", (0, 2)), generator, diagnostics)


class RingHistory:
    """The last ``seconds`` of a walk, in preallocated arrays overwritten in turn.

    Args:
        seconds: How much of the walk to keep [s].
        sampling_period: The walk's sampling period [s].
        cycle_samples: Samples per cycle of the generator (to size the cycle ring).

    Raises:
        ParameterError: If ``seconds`` is not finite and > 0.
    """

    def __init__(self, seconds: float, sampling_period: float, cycle_samples: int = 1):
        if not (math.isfinite(seconds) and seconds > 0):
            raise ParameterError("history_seconds", seconds, "finite and > 0 [s]")
        self.seconds = seconds
        self.capacity = capacity = max(1, int(math.ceil(seconds / sampling_period - 1e-9)))
        self._time = np.zeros(capacity)
        self._states = np.zeros((capacity, 3, 2))
        self._jerks = np.zeros((capacity, 2))
        self._zmp = np.zeros((capacity, 2))
        self._left = np.zeros((capacity, 6))
        self._right = np.zeros((capacity, 6))
        self._support = np.zeros(capacity, dtype=np.int8)
        self.count = 0  # samples recorded in all
        self.cycle_capacity = cycles = capacity // max(1, cycle_samples) + 1
        self._outputs: list[Any] = [None] * cycles
        self._starts = np.zeros(cycles, dtype=np.int64)
        self.cycle_count = 0
        self.fallback_count = 0

    def record(self, record: CycleRecord) -> None:
        """Write the cycle over the oldest samples."""
        m = len(record.time)
        begin = self.count % self.capacity
        rows = np.arange(begin, begin + m) % self.capacity if begin + m > self.capacity \
            else slice(begin, begin + m)
        self._time[rows] = record.time
        self._states[rows] = record.com_states
        self._jerks[rows] = record.jerks
        self._zmp[rows] = record.zmp_reference
        self._left[rows] = record.left_foot
        self._right[rows] = record.right_foot
        self._support[rows] = [_LABEL_CODES[label] for label in record.support]
        self.count += m
        slot = self.cycle_count % self.cycle_capacity
        self._outputs[slot] = record.output
        self._starts[slot] = record.first_sample
        self.cycle_count += 1
        self.fallback_count += bool(record.output.fell_back)

    def trajectory(self, params: WalkingParameters, generator: str,
                   settings: dict[str, Any] | None = None) -> WalkTrajectory:
        """The samples held (the last ``seconds``, oldest first) and the cycles that made them.

        ``diagnostics["fallbacks"]["count"]`` counts the whole walk; the other diagnostics
        cover the cycles held, oldest first.
        """
        held = min(self.count, self.capacity)
        order = (np.arange(self.count - held, self.count)) % self.capacity
        labels = np.array(SUPPORT_LABELS)[self._support[order]]
        samples = RecordedSamples(params, self._time[order], self._zmp[order], self._left[order],
                                  self._right[order], labels)
        cycles = min(self.cycle_count, self.cycle_capacity)
        slots = np.arange(self.cycle_count - cycles, self.cycle_count) % self.cycle_capacity
        kept = [int(s) for s in slots]
        outputs = [self._outputs[s] for s in kept]
        diagnostics = _diagnostics(outputs, [int(self._starts[s]) for s in kept], self.fallback_count)
        diagnostics.update(settings or {})
        return WalkTrajectory.from_states(samples, self._states[order], self._jerks[order],
                                          generator, diagnostics)
