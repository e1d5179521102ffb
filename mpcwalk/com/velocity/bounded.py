"""What a velocity walker keeps: every record (the default) or the last seconds of them.

A :class:`~mpcwalk.com.velocity.walker.VelocityWalker` made with ``history_seconds=S`` runs for
hours in bounded memory, as :class:`~mpcwalk.com.online.OnlineWalker` does with its
:class:`~mpcwalk.com.history.RingHistory`:

- its per-sample and per-cycle records (CoM states, jerks, ZMP centring references, cycle
  diagnostics) are the last ``S`` seconds, in preallocated arrays overwritten in turn
  (:class:`RingRecords`); ``on_cycle`` sees every cycle's :class:`VelocityCycleRecord`, for
  callers who stream them out;
- the walk's history the references read (:class:`~mpcwalk.com.velocity.reference.WalkHistory`)
  keeps at least the samples of the longest mean-velocity window back, the only ones a cycle
  reads;
- supports the horizon can no longer reach are forgotten (:meth:`Recording.forget_walked`): the
  walker keeps the last :data:`KEEP_SUPPORTS` before the current one and renumbers the rest
  (``start`` and ``final`` move by whole steps, so every phase falls on the same sample);
- the polygon, hull and kinematic-row caches are a :class:`StepCache`, in both modes: what no
  cycle of the last step used is dropped when a new footstep is fixed.

The walk itself is the same in both modes, bit for bit: forgetting only renumbers supports no
cycle reads (tested against the full walker on walks with command changes and a stop). With
``history_seconds`` set, :meth:`~mpcwalk.com.velocity.results.WalkResults.trajectory` and the
plan are not available (they need the whole walk): :attr:`Recording.records` holds the window.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...errors import ParameterError
from ...steps.footsteps import Footstep
from .horizon import FootRef

#: Supports kept before the current one when old ones are forgotten (a cycle reads two).
KEEP_SUPPORTS = 4
#: Supports forgotten at once (so that the plan's cached arrays change once per chunk).
FORGET_CHUNK = 8

_MISSING = object()


class StepCache(dict):
    """Cached rows by what they depend on, evicted by step (a dict: the walker's plans use it).

    :meth:`get` takes an entry from this step's entries, or moves it there from the previous
    step's; :meth:`new_step` (a footstep was fixed) drops the previous step's entries no cycle
    asked for since, and makes this step's the previous. Entries depend only on their keys, so
    what is dropped is made again, equal, if it is asked for later.
    """

    def __init__(self) -> None:
        super().__init__()
        self.previous: dict = {}

    def get(self, key: Any, default: Any = None) -> Any:
        """The entry of ``key`` (moved to this step's), or ``default``."""
        value = dict.get(self, key, _MISSING)
        if value is _MISSING:
            value = self.previous.pop(key, _MISSING)
            if value is _MISSING:
                return default
            self[key] = value
        return value

    def new_step(self) -> None:
        """Drop what the last step did not use; this step's entries become the previous."""
        self.previous = dict(self)
        self.clear()

    @property
    def size(self) -> int:
        """Entries held (this step's and the previous step's)."""
        return len(self) + len(self.previous)


@dataclass(frozen=True)
class VelocityCycleRecord:
    """What one cycle of the velocity walker computed (``on_cycle``'s argument).

    Attributes:
        first_sample: Walk index of the cycle's first sample.
        com_states: ``(m, 3, 2)`` states ``[c, c', c'']`` of the x and y axes at its samples.
        jerks: ``(m, 2)`` jerk applied from each sample [m/s^3].
        zmp_reference: ``(m, 2)`` ZMP centring reference the QP tracked [m].
        footsteps: The supports fixed in this cycle, in order: the footsteps whose swing began,
            and in the walk's first cycle the standing foot it leaves from (supports are
            only fixed, except that a zero command before the first shift cancels the start).
        support_index: Walk index of the first of them (supports counted from the first).
        diagnostics: The cycle's diagnostics (times, status, rows, command...).
    """

    first_sample: int
    com_states: np.ndarray
    jerks: np.ndarray
    zmp_reference: np.ndarray
    footsteps: tuple[Footstep, ...]
    support_index: int
    diagnostics: dict


class RingRecords:
    """The last ``seconds`` of a velocity walk, in preallocated arrays overwritten in turn.

    Args:
        seconds: How much of the walk to keep [s].
        sampling_period: The walk's sampling period [s].
        cycle_samples: Samples per cycle (to size the cycle ring).

    Raises:
        ParameterError: If ``seconds`` is not finite and > 0.
    """

    def __init__(self, seconds: float, sampling_period: float, cycle_samples: int):
        if not (math.isfinite(seconds) and seconds > 0):
            raise ParameterError("history_seconds", seconds, "finite and > 0 [s], or None (keep all)")
        self.seconds = seconds
        self.capacity = capacity = max(cycle_samples, int(math.ceil(seconds / sampling_period - 1e-9)))
        self._states = np.zeros((capacity, 3, 2))
        self._jerks = np.zeros((capacity, 2))
        self._centres = np.zeros((capacity, 2))
        self.count = 0  # samples recorded in all
        self.cycle_capacity = capacity // cycle_samples + 1
        self._cycles: list[dict | None] = [None] * self.cycle_capacity
        self.cycle_count = 0

    def add_samples(self, states: np.ndarray, jerks: np.ndarray, centres: np.ndarray) -> None:
        """Write one cycle's ``(m, 3, 2)`` states, ``(m, 2)`` jerks and centres over the oldest."""
        m, begin = len(states), self.count % self.capacity
        rows = (np.arange(begin, begin + m) % self.capacity if begin + m > self.capacity
                else slice(begin, begin + m))
        self._states[rows], self._jerks[rows], self._centres[rows] = states, jerks, centres
        self.count += m

    def add_cycle(self, diagnostics: dict) -> None:
        """Keep one cycle's diagnostics over the oldest."""
        self._cycles[self.cycle_count % self.cycle_capacity] = diagnostics
        self.cycle_count += 1

    def _order(self) -> np.ndarray:
        held = min(self.count, self.capacity)
        return np.arange(self.count - held, self.count) % self.capacity

    @property
    def first_sample(self) -> int:
        """Walk index of the first sample held."""
        return self.count - min(self.count, self.capacity)

    @property
    def com_states(self) -> np.ndarray:
        """``(S, 3, 2)`` states of the samples held, oldest first."""
        return self._states[self._order()]

    @property
    def jerks(self) -> np.ndarray:
        """``(S, 2)`` jerks [m/s^3] of the samples held."""
        return self._jerks[self._order()]

    @property
    def zmp_reference(self) -> np.ndarray:
        """``(S, 2)`` ZMP centring references [m] of the samples held."""
        return self._centres[self._order()]

    @property
    def cycles(self) -> list[dict]:
        """Diagnostics of the cycles held, oldest first."""
        held = min(self.cycle_count, self.cycle_capacity)
        return [self._cycles[i % self.cycle_capacity]
                for i in range(self.cycle_count - held, self.cycle_count)]


class Recording:
    """The records half of :class:`~mpcwalk.com.velocity.walker.VelocityWalker` (a mixin).

    Reads the walker's ``history_seconds``, ``on_cycle``, ``m``, ``params``, ``supports``,
    ``start``, ``final``, ``sample`` and its caches; gives the known feet of a cycle's plan
    from its window on (every cycle's cost is then independent of the walk's length).
    """

    def reset_records(self) -> None:
        """Start empty per-sample and per-cycle records (also a probe copy's, :mod:`.fallback`)."""
        self._states, self._jerks, self._centres, self._cycles = [], [], [], []
        self.records = None if self.history_seconds is None else RingRecords(
            self.history_seconds, self.params.sampling_period, self.m)

    def record_samples(self, first: int, states: np.ndarray, jerk: np.ndarray,
                       centres: np.ndarray, jerks: np.ndarray) -> None:
        """Keep one cycle's samples: ``(m, 3, 2)`` states, its ``(2,)`` jerk, ``(m, 2)`` centres.

        ``jerks``: the ``(m, 2)`` jerk of every sample (kept: a new array each cycle).
        """
        if self.records is None:
            self._states.append(states)
            self._jerks.append(jerks)
            self._centres.extend(centres)
        else:
            self.records.add_samples(states, jerk, centres)
        self._last_samples = (first, states, jerk, centres)

    def record_cycle(self, diagnostics: dict) -> None:
        """Keep one cycle's diagnostics and hand its record to ``on_cycle``."""
        if self.records is None:
            self._cycles.append(diagnostics)
        else:
            self.records.add_cycle(diagnostics)
        self.cycle_count += 1
        count = self.support_count
        footsteps = tuple(self.supports[max(0, self.streamed - self.forgotten):])
        footsteps = footsteps if count > self.streamed else ()  # a cancelled start fixes none
        self.streamed = count
        if self.on_cycle is not None:
            first, states, jerk, centres = self._last_samples
            self.on_cycle(VelocityCycleRecord(
                first, states, np.repeat(jerk[None], len(states), axis=0), np.asarray(centres),
                footsteps, count - len(footsteps), diagnostics))

    def _known_feet(self, first: int) -> list[FootRef]:
        """``FootRef.known`` of the supports from ``first`` on, each made once: a new list.

        Supports are only appended (or replaced wholesale), so the FootRefs made for them are
        kept and extended in place when they grow, and made again when their last support is
        not the walker's any more (a copy that walked on extended them with its own). A cycle
        copies only the plan's window (:meth:`plan_window`), not the walk's every support.
        """
        steps, refs, supports = self._known_steps, self._known_refs, self.supports
        count = len(steps)
        if count > len(supports) or (count and supports[count - 1] is not steps[-1]):
            steps, refs, count = [], [], 0
            self._known_steps, self._known_refs = steps, refs
        if count < len(supports):
            added = supports[count:]
            steps.extend(added)
            refs.extend(FootRef.known(step) for step in added)
        return refs[first:]

    def plan_window(self) -> int:
        """Index of the first support in the cycle's plan: the horizon reads two before the current.

        :data:`KEEP_SUPPORTS` before the current support are kept, the window moving by
        :data:`FORGET_CHUNK` supports; the plan's timing counts steps from it, so that every phase
        falls on the same sample.
        """
        if self.start is None or self.sample < self.start:
            return 0
        current = min((self.sample - self.start) // (self.double + self.single), len(self.supports) - 1)
        return max(0, current - KEEP_SUPPORTS) // FORGET_CHUNK * FORGET_CHUNK

    @property
    def support_count(self) -> int:
        """Supports fixed since the walk began (forgotten ones included)."""
        return self.forgotten + len(self.supports)

    def forget_walked(self) -> None:
        """Drop the supports the horizon can no longer reach (with ``history_seconds`` only).

        Keeps the :data:`KEEP_SUPPORTS` supports before the one of the next sample and renumbers
        the others, :data:`FORGET_CHUNK` or more at a time: ``start`` moves by as many steps
        (the speed ramp keeps its own start), ``final`` by as many supports.
        """
        if self.history_seconds is None or self.start is None or self.sample < self.start:
            return
        step = self.double + self.single
        current = min((self.sample - self.start) // step, len(self.supports) - 1)
        drop = current - KEEP_SUPPORTS
        if drop < FORGET_CHUNK:
            return
        if self._ramp[1] is None:  # the ramp from standing starts at the first shift
            self._ramp = (self._ramp[0], self.start)
        self.start += drop * step
        if self.final is not None:
            self.final -= drop
        self.supports = self.supports[drop:]
        known = len(self._known_steps)
        self._known_steps = self._known_steps[drop:] if known > drop else []
        self._known_refs = self._known_refs[drop:] if known > drop else []
        self.forgotten += drop
