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
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any, Protocol

import numpy as np

from ..errors import CommandError, FootstepError
from ..params import WalkingParameters
from ..steps.footsteps import Footstep, FootstepPlan
from ..steps.reference import ZmpReference, zmp_reference
from ..trajectory import WalkTrajectory
from .preview import PreviewController, PreviewState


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

    def describe(self) -> dict[str, Any]:
        """Settings recorded in the diagnostics."""
        gains = self.controller.gains
        return {"solver": "closed-form", "period": gains.sampling_period,
                "horizon_time": gains.preview_time}

    def initial_state(self, com_xy: np.ndarray) -> PreviewState:
        """The robot at rest above ``com_xy`` [m]."""
        return self.controller.initial_state(com_xy)

    def cycle(self, state: PreviewState, reference: ZmpReference) -> CycleOutput:
        """One preview step with the window ``p_ref(k) .. p_ref(k + N)`` of ``reference``."""
        start = time.perf_counter()
        rows = np.minimum(state.sample + np.arange(self.controller.preview_samples + 1),
                          reference.sample_count - 1)
        next_state, jerk = self.controller.step(state, reference.zmp[rows])
        elapsed = time.perf_counter() - start
        return CycleOutput(next_state, state.com_state[None].copy(), jerk[None], elapsed,
                           solve_time=elapsed)


class _Recorder:
    """Accumulates cycles into arrays and diagnostics."""

    def __init__(self, generator: StreamingGenerator):
        self.generator = generator
        self.states: list[np.ndarray] = []
        self.jerks: list[np.ndarray] = []
        self.outputs: list[CycleOutput] = []
        self.cycle_starts: list[int] = []
        self.sample = 0

    def add(self, output: CycleOutput, limit: int) -> None:
        keep = max(0, min(len(output.jerks), limit - self.sample))
        self.states.append(output.com_states[:keep])
        self.jerks.append(output.jerks[:keep])
        self.outputs.append(output)
        self.cycle_starts.append(self.sample)
        self.sample += len(output.jerks)

    def trajectory(self, reference: ZmpReference) -> WalkTrajectory:
        count = sum(len(j) for j in self.jerks)
        if count < reference.sample_count:
            reference = truncate_reference(reference, count)
        states = np.concatenate(self.states) if self.states else np.zeros((0, 3, 2))
        jerks = np.concatenate(self.jerks) if self.jerks else np.zeros((0, 2))
        outputs = self.outputs
        fallbacks = [i for i, o in enumerate(outputs) if o.fell_back]
        diagnostics = {
            "cycle_times": np.array([o.cycle_time for o in outputs]),
            "build_times": np.array([o.build_time for o in outputs]),
            "solve_times": np.array([o.solve_time for o in outputs]),
            "iterations": np.array([o.iterations for o in outputs]),
            "statuses": [o.status for o in outputs],
            "fallbacks": {"count": len(fallbacks), "cycles": fallbacks},
            "cycle_samples": np.array(self.cycle_starts),
            "samples_per_cycle": self.generator.cycle_samples,
        }
        describe = getattr(self.generator, "describe", None)
        diagnostics.update(describe() if describe else {})
        return WalkTrajectory.from_states(reference, states, jerks, self.generator.name, diagnostics)


def truncate_reference(reference: ZmpReference, count: int) -> ZmpReference:
    """The first ``count`` samples of a reference (same schedule)."""
    return replace(reference, time=reference.time[:count], zmp=reference.zmp[:count],
                   phase_index=reference.phase_index[:count],
                   left_foot=reference.left_foot[:count], right_foot=reference.right_foot[:count])


def run_generator(generator: StreamingGenerator, reference: ZmpReference,
                  initial: Any | None = None) -> WalkTrajectory:
    """Run a streaming generator over a whole reference, from rest above ``reference.zmp[0]``.

    Returns:
        The trajectory; ``diagnostics`` holds per-cycle ``cycle_times`` [s], ``statuses``,
        ``fallbacks`` (``count``, ``cycles``) and the generator's settings.
    """
    recorder = _Recorder(generator)
    state = initial if initial is not None else generator.initial_state(reference.zmp[0])
    while recorder.sample < reference.sample_count:
        output = generator.cycle(state, reference)
        recorder.add(output, reference.sample_count)
        state = output.state
    return recorder.trajectory(reference)


class OnlineWalker:
    """Walks while a planner appends or replaces the footsteps that have not started yet.

    After every change the reference is rebuilt from the new plan; the change is accepted only if
    the reference of the samples already walked is unchanged (a step whose swing or ZMP shift has
    begun cannot move, and steps cannot be added once the final ZMP shift has begun). The
    generator then plans from its current state on the new reference.

    Args:
        generator: A streaming generator (:class:`~mpcwalk.com.mpc.QpWalkingMpc` or
            :class:`PreviewStreaming`).
        plan: The footsteps known at the start.
        params: Walking parameters (the generator's own model must match them).
    """

    def __init__(self, generator: StreamingGenerator, plan: FootstepPlan,
                 params: WalkingParameters | None = None):
        self.generator = generator
        self.params = params or WalkingParameters()
        self.plan = plan
        self.reference = zmp_reference(plan, self.params)
        self.state = generator.initial_state(self.reference.zmp[0])
        if hasattr(generator, "reset"):
            generator.reset()
        self._recorder = _Recorder(generator)

    @property
    def sample(self) -> int:
        """Index of the next sample to compute."""
        return self._recorder.sample

    @property
    def finished(self) -> bool:
        """Whether the walk reached the end of the current reference."""
        return self.sample >= self.reference.sample_count

    def first_open_support(self) -> int:
        """Index in ``plan.supports`` of the first support that can still be changed."""
        phases = self.reference.schedule.phases
        for index in range(1, len(self.plan.supports)):
            if phases[2 * index].start_sample >= self.sample:  # its swing has not begun
                return index
        return len(self.plan.supports)

    def replan(self, plan: FootstepPlan) -> None:
        """Switch to ``plan``, which must agree with the current one on the samples walked.

        Raises:
            FootstepError: If the change would alter the past.
        """
        reference = zmp_reference(plan, self.params)
        done = self.sample
        if reference.sample_count < done or not all(
            np.allclose(new[:done], old[:done], atol=1e-12)
            for new, old in ((reference.zmp, self.reference.zmp),
                             (reference.left_foot, self.reference.left_foot),
                             (reference.right_foot, self.reference.right_foot))
        ) or not np.array_equal(reference.support[:done], self.reference.support[:done]):
            raise FootstepError(
                self.first_open_support(),
                f"at t = {done * self.params.sampling_period:.3f} s this change would alter "
                "footsteps or ZMP shifts already under way; only supports from index "
                f"{self.first_open_support()} on can change",
            )
        self.plan, self.reference = plan, reference

    def append(self, steps: Sequence[Footstep]) -> None:
        """Add support feet after the last one."""
        plan = self.plan
        self.replan(FootstepPlan(plan.left_start, plan.right_start, plan.supports + tuple(steps)))

    def replace(self, steps: Sequence[Footstep], first_index: int | None = None) -> None:
        """Replace the supports from ``first_index`` (the first open one if None) by ``steps``."""
        first = self.first_open_support() if first_index is None else first_index
        plan = self.plan
        supports = plan.supports[:first] + tuple(steps)
        self.replan(FootstepPlan(plan.left_start, plan.right_start, supports))

    def apply_command(self, command: Any) -> None:
        """Apply a text command (a line, or a value parsed by :mod:`mpcwalk.steps.commands`).

        Footstep commands (``:stepseq``, ``:arc``, ``:arccentered``, ``:lastsupport``) extend
        the current plan from its last support; ``:finish`` does nothing (the walk ends with
        the plan). Parameter commands are refused while walking.

        Raises:
            CommandError: For a parameter command, or if :mod:`mpcwalk.steps.commands` is missing.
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
        session = commands.CommandSession(params=self.params, plan=self.plan)
        self.replan(session.apply(command).plan)

    def advance(self, cycles: int = 1) -> None:
        """Run ``cycles`` control cycles (fewer if the walk ends)."""
        for _ in range(cycles):
            if self.finished:
                return
            output = self.generator.cycle(self.state, self.reference)
            self._recorder.add(output, self.reference.sample_count)
            self.state = output.state

    def advance_to(self, time_s: float) -> None:
        """Run cycles until the walk reaches time ``time_s`` [s] (or its end)."""
        target = int(np.ceil(time_s / self.params.sampling_period - 1e-9))
        while self.sample < target and not self.finished:
            self.advance()

    def run_to_end(self) -> WalkTrajectory:
        """Run to the end of the current plan and return the whole trajectory."""
        while not self.finished:
            self.advance()
        return self.trajectory()

    def trajectory(self) -> WalkTrajectory:
        """The trajectory of the samples walked so far."""
        return self._recorder.trajectory(self.reference)
