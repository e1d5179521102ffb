"""Streaming CoM generators for planners: footsteps change while the robot walks.

A *streaming generator* has ``cycle_samples`` (sampling periods per cycle), ``initial_state``
and ``cycle(state, reference) -> CycleOutput``; it reads the reference afresh every cycle, so a
reference rebuilt after a change of the footsteps takes effect at the next cycle. Two exist:
:class:`~mpcwalk.com.mpc.QpWalkingMpc` (replans from the current state every MPC period) and
:class:`PreviewStreaming` around :class:`~mpcwalk.com.preview.PreviewController` (its preview
window reads the new reference). :func:`run_generator` runs either on a fixed reference, and
:class:`OnlineWalker` runs either while footsteps not yet started are appended or replaced;
both give a :class:`~mpcwalk.trajectory.WalkTrajectory` with per-cycle diagnostics.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from ..errors import CommandError, FootstepError, MpcwalkError
from ..params import FeasibilityLimits, WalkingParameters
from ..steps.footsteps import Footstep, FootstepPlan
from ..steps.reference import ZmpReference
from ..steps.rolling import RollingReference
from ..trajectory import WalkTrajectory
from .consistency import check_gains_match
from .history import CycleRecord, History, RingHistory
from .lookahead import refuse_unsolvable
from .preview import PreviewController, PreviewState
from .streaming_run import run_generator, truncate_reference  # noqa: F401  (their home was here)


@dataclass(frozen=True)
class CycleOutput:
    """What one cycle of a streaming generator produced.

    Attributes:
        state: Generator state ``len(jerks)`` samples later.
        com_states: ``(m, 3, 2)`` cart-table states at the cycle's samples ``k .. k + m - 1``.
        jerks: ``(m, 2)`` jerks applied from each of those samples [m/s^3].
        cycle_time: Computation time of the cycle [s].
        status: Solver status (``"closed-form"`` for preview control).
        fell_back: Whether the cycle's warm-started solve was rejected for a cold one.
        build_time: Time to build the problem [s].
        solve_time: Time in the solver [s].
        iterations: Solver iterations (0 when not applicable).
        attempts: The solves of the cycle's fallback chain (:mod:`mpcwalk.com.qp.chain`), empty
            when no solver was called (preview control, the QP's unconstrained shortcut).
        active_rows: Constraint rows active at the cycle's solution.
    """

    state: Any
    com_states: np.ndarray
    jerks: np.ndarray
    cycle_time: float
    status: str = "closed-form"
    fell_back: bool = False
    build_time: float = 0.0
    solve_time: float = 0.0
    iterations: int = 0
    attempts: tuple[str, ...] = ()
    active_rows: int = 0


class StreamingGenerator(Protocol):
    """What :func:`run_generator` and :class:`OnlineWalker` need of a CoM generator."""

    name: str
    cycle_samples: int

    def initial_state(self, com_xy: np.ndarray) -> Any:
        """The robot at rest above ``com_xy`` [m]."""

    def cycle(self, state: Any, reference: ZmpReference) -> CycleOutput:
        """One cycle from ``state`` (which knows its sample) on ``reference``."""


class PreviewStreaming:
    """Kajita's preview controller as a streaming generator (one sample per cycle).

    Args:
        controller: The preview controller.
    """

    cycle_samples = 1

    def __init__(self, controller: PreviewController):
        self.controller = controller
        self.name = controller.name
        self._checked: ZmpReference | None = None  # the last reference checked against the gains

    def describe(self) -> dict[str, Any]:
        """Settings recorded in the diagnostics."""
        gains = self.controller.gains
        return {"solver": "closed-form", "period": gains.sampling_period,
                "horizon_time": gains.preview_time}

    def initial_state(self, com_xy: np.ndarray) -> PreviewState:
        """The robot at rest above ``com_xy`` [m]."""
        return self.controller.initial_state(com_xy)

    def cycle(self, state: PreviewState, reference: ZmpReference) -> CycleOutput:
        """One preview step with the window ``p_ref(k) .. p_ref(k + N)`` of ``reference``.

        Raises:
            ReferenceMismatch: If the reference's model is not the one of the gains.
        """
        start = time.perf_counter()
        if reference is not self._checked:
            check_gains_match(self.controller.gains, reference)
            self._checked = reference
        rows = np.minimum(state.sample - reference.first_sample
                          + np.arange(self.controller.preview_samples + 1), reference.sample_count - 1)
        next_state, jerk = self.controller.step(state, reference.zmp[rows])
        elapsed = time.perf_counter() - start
        return CycleOutput(next_state, state.com_state[None].copy(), jerk[None], elapsed,
                           solve_time=elapsed)


class OnlineWalker:
    """Walks for as long as a planner appends or replaces the footsteps that have not started.

    Every change (:meth:`append`, :meth:`replace`, :meth:`replan`, :meth:`apply_command`) is
    checked like ``stepseq`` (each new support in the frame of the one before it, from the
    support under way, :func:`~mpcwalk.steps.footsteps.check_continuation`) and must leave the
    samples already walked unchanged; otherwise it raises
    :class:`~mpcwalk.errors.FootstepError` naming the step, and the walker keeps walking the
    old plan. A generator with a ``twin`` (the QP) also walks the change ahead on its twin,
    from the walker's state to the end of the plan, and the change is refused if a cycle would
    have no solution (:func:`~mpcwalk.com.lookahead.refuse_unsolvable`). :meth:`check_change`
    runs the same checks without changing anything (for a planner to try a change first).

    Memory and cost do not grow with the walk: the reference is a window from the phase under
    way to the end of the plan (:class:`~mpcwalk.steps.rolling.RollingReference`; a change
    rebuilds only its tail), and the walker keeps the last ``history_seconds`` of samples in a
    ring buffer (:class:`~mpcwalk.com.history.RingHistory`) unless told otherwise
    (``history=FullHistory()`` keeps everything, for offline runs; ``on_cycle`` sees every
    cycle's :class:`~mpcwalk.com.history.CycleRecord`).

    Support indices are walk indices: support ``j`` is the ``j``-th support since the start;
    ``plan.supports[0]`` is support :attr:`support_offset`.

    Args:
        generator: A streaming generator (:class:`~mpcwalk.com.mpc.QpWalkingMpc` or
            :class:`PreviewStreaming`).
        plan: The footsteps known at the start (checked for feasibility).
        params: Walking parameters (the generator's own model must match them).
        limits: Step limits every change is checked against (the defaults if None).
        lead_time: How far ahead of the next sample a change may start to alter the reference
            [s] (0: anything not walked yet); a constrained QP needs some (see
            :class:`~mpcwalk.steps.rolling.RollingReference`).
        history_seconds: Length of the default ring history [s].
        history: Where cycles are recorded (a :class:`~mpcwalk.com.history.RingHistory` of
            ``history_seconds`` if None).
        on_cycle: Called with every cycle's record, after it is recorded.
        look_ahead: Walk every change ahead on the generator's twin (if it has one).
    """

    def __init__(self, generator: StreamingGenerator, plan: FootstepPlan,
                 params: WalkingParameters | None = None, *, limits: FeasibilityLimits | None = None,
                 lead_time: float = 0.0, history_seconds: float = 10.0,
                 history: History | None = None,
                 on_cycle: Callable[[CycleRecord], None] | None = None, look_ahead: bool = True):
        self.generator = generator
        self.params = params = params or WalkingParameters()
        self.rolling = RollingReference(plan, params, limits, lead_time)
        self.history = history if history is not None else RingHistory(
            history_seconds, params.sampling_period, generator.cycle_samples)
        self.on_cycle = on_cycle
        self.twin = generator.twin() if look_ahead and hasattr(generator, "twin") else None
        self.state = generator.initial_state(self.reference.zmp[0])
        if hasattr(generator, "reset"):
            generator.reset()
        self._sample = 0
        self.cycle_count = 0

    @property
    def reference(self) -> ZmpReference:
        """The reference window the generator reads (from the phase under way to the end)."""
        return self.rolling.reference

    @property
    def plan(self) -> FootstepPlan:
        """The plan of the window: the feet at its start and the supports from there."""
        return self.rolling.plan

    @property
    def support_offset(self) -> int:
        """Walk index of ``plan.supports[0]``."""
        return self.rolling.support_offset

    @property
    def limits(self) -> FeasibilityLimits:
        """The step limits every change is checked against."""
        return self.rolling.limits

    @property
    def sample(self) -> int:
        """Index of the next sample to compute."""
        return self._sample

    @property
    def finished(self) -> bool:
        """Whether the walk reached the end of the current plan."""
        return self._sample >= self.rolling.end_sample

    def first_open_support(self) -> int:
        """Walk index of the first support that can still be changed."""
        return self.rolling.first_open_support(self._sample)

    def check_change(self, steps: Sequence[Footstep], first_index: int | None = None) -> None:
        """Raise :class:`FootstepError` unless :meth:`replace` would accept the change.

        Args:
            steps: The new supports.
            first_index: Walk index of the first support replaced (the first open one if None;
                the support count appends).
        """
        first = self.first_open_support() if first_index is None else first_index
        self._change(first, steps, keep=False)

    def replace(self, steps: Sequence[Footstep], first_index: int | None = None) -> None:
        """Replace the supports from walk index ``first_index`` (the first open one if None).

        Raises:
            FootstepError: Naming the step, if a step is infeasible or the change would alter
                the past; the plan is then unchanged.
        """
        first = self.first_open_support() if first_index is None else first_index
        self._change(first, steps)

    def _change(self, first: int, steps: Sequence[Footstep], keep: bool = True) -> None:
        """Make the change (``keep=False``: only try it); a refused change is taken back."""
        rolling = self.rolling
        saved = rolling.saved()
        reference = rolling.change(first, steps, self._sample)
        try:
            if self.twin is not None:
                refuse_unsolvable(self.twin, self.state, reference, first)
        except BaseException:  # refused, or the look-ahead itself failed: nothing changes
            rolling.restore(saved)
            raise
        if not keep:
            rolling.restore(saved)

    def append(self, steps: Sequence[Footstep]) -> None:
        """Add supports after the last one (checked from it; see :meth:`replace`)."""
        self._change(self.rolling.support_count, steps)

    def replan(self, plan: FootstepPlan) -> None:
        """Switch to ``plan``, replacing the supports from the first that differs.

        ``plan`` continues :attr:`plan`: its ``supports[0]`` is support :attr:`support_offset`.

        Raises:
            FootstepError: As :meth:`replace`.
        """
        current = self.plan.supports
        new = plan.supports
        same = next((i for i, (a, b) in enumerate(zip(current, new)) if a != b),
                    min(len(current), len(new)))
        if same == len(current) == len(new):
            return
        first = max(same, 1)
        self._change(self.support_offset + first, new[first:])

    def apply_command(self, command: Any) -> None:
        """Apply a text command (a line, or a value parsed by :mod:`mpcwalk.steps.commands`).

        Footstep commands (``:stepseq``, ``:arc``, ``:arccentered``, ``:lastsupport``) extend
        the current plan from its last support; ``:finish`` does nothing (the walk ends with
        the plan). Parameter commands are refused while walking.

        Raises:
            CommandError: For a parameter command, or if :mod:`mpcwalk.steps.commands` is missing.
            FootstepError: Naming the step (walk index), for an infeasible step.
        """
        try:
            from ..steps import commands
        except ImportError as error:  # pragma: no cover - commands ships with mpcwalk
            raise CommandError(str(command), "mpcwalk.steps.commands is not available") from error
        if isinstance(command, str):
            command = commands.parse_command(command)
        if isinstance(command, commands.Finish):
            return
        if isinstance(command, commands.SetParameter):
            raise CommandError(command.command, "walking parameters cannot change while walking")
        session = commands.CommandSession(params=self.params, plan=self.plan, limits=self.limits)
        try:
            plan = session.apply(command).plan
        except FootstepError as error:
            index = None if error.step_index is None else error.step_index + self.support_offset
            raise FootstepError(index, error.reason) from error
        self.replan(plan)

    def advance(self, cycles: int = 1) -> None:
        """Run ``cycles`` control cycles (fewer if the walk ends)."""
        rolling = self.rolling
        for _ in range(cycles):
            if self.finished:
                return
            reference = rolling.reference
            output = self.generator.cycle(self.state, reference)
            k = self._sample
            keep = max(0, min(len(output.jerks), reference.end_sample - k))
            row = k - reference.first_sample
            rows = slice(row, row + keep)
            phases = reference.schedule.phases
            labels = np.array([phases[i].support_label for i in reference.phase_index[rows]])
            record = CycleRecord(k, reference.time[rows], output.com_states[:keep],
                                 output.jerks[:keep], reference.zmp[rows],
                                 reference.left_foot[rows], reference.right_foot[rows], labels,
                                 output)
            self.history.record(record)
            if self.on_cycle is not None:
                self.on_cycle(record)
            self.state = output.state
            self._sample = k + len(output.jerks)
            self.cycle_count += 1
            rolling.forget_before(self._sample)

    def advance_to(self, time_s: float) -> None:
        """Run cycles until the walk reaches time ``time_s`` [s] (or its end)."""
        target = int(np.ceil(time_s / self.params.sampling_period - 1e-9))
        while self._sample < target and not self.finished:
            self.advance()

    def run_to_end(self) -> WalkTrajectory:
        """Run to the end of the current plan and return the history's trajectory."""
        while not self.finished:
            self.advance()
        return self.trajectory()

    def trajectory(self) -> WalkTrajectory:
        """The samples the history holds (the last ``history_seconds`` by default).

        Raises:
            MpcwalkError: If the history keeps no samples.
        """
        build = getattr(self.history, "trajectory", None)
        if build is None:
            raise MpcwalkError(f"{type(self.history).__name__} keeps no samples; use RingHistory "
                               "or FullHistory, or collect them with on_cycle")
        describe = getattr(self.generator, "describe", None)
        settings = {"samples_per_cycle": self.generator.cycle_samples, **(describe() if describe else {})}
        return build(self.params, self.generator.name, settings)
