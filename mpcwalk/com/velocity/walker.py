"""The velocity-driven walker: the QP chooses the footsteps (Herdt et al. 2010), cycle by cycle.

:class:`VelocityWalker` starts standing. ``set_velocity(vx, vy, wz)`` (robot frame, the seed
descendant's ``:setVelReference``) may be called before any cycle; ``advance()`` runs one MPC
period: it decides the timing, fixes the yaws of the next footsteps from the yaw-rate command,
builds and solves the QP (:mod:`~mpcwalk.com.velocity.problem`), applies the first jerk for one
period (integrated exactly at every sample) and fixes a footstep whose swing begins.

- **Start.** The first non-zero command schedules the first ZMP shift ``start_delay`` later (at
  the earliest at the end of the initial phase), so that the horizon sees it coming; the first
  support is the right foot when the command goes left (``vy > 0``, or ``vy = 0`` and
  ``wz > 0``), the left foot otherwise. A zero command before that shift cancels it.
- **Headings.** The heading reference integrates ``wz``; the footstep landing at time ``t`` gets
  the heading at ``t``, within ``max_turn`` of the previous support's yaw; the velocity reference
  at a sample is the command rotated by the heading predicted there.
- **Stop.** A zero command while walking brings the feet side by side: the next footstep not
  yet lifted lands at ``(0, +-feet_spacing, 0)`` in the frame of the last support (the
  seed's ``:lastsupport``); then the ZMP shifts to the middle and the CoM comes to rest at the
  middle of the feet (the rest term of :class:`~mpcwalk.com.velocity.problem.VelocityCycle`).
  When that landing cannot catch the CoM (the QP is infeasible: a stop just as the swing of a
  lateral walk's leading foot begins), the cycle is planned again as a step with a zero
  velocity reference whose footstep the QP chooses, and the stop lands the step after it
  (``stop_deferred`` in the diagnostics). The walk is over once that last swing has begun: a
  walker does not restart (start a new one).

:meth:`VelocityWalker.trajectory` gives the usual :class:`~mpcwalk.trajectory.WalkTrajectory`
(feet and support labels from :func:`~mpcwalk.steps.reference.zmp_reference` of the chosen
:attr:`~VelocityWalker.plan`, so whole body, plots and the simulator take it unchanged; its ZMP
reference is the centring reference the QP tracked).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np

from ...errors import CommandError, ParameterError
from ...params import WalkingParameters, samples_in
from ...steps.footsteps import Footstep, Side, standing_feet
from ..qp.params import QpParameters
from ..qp.problem import prediction
from ..qp.sampling import KeySampler
from .bounded import Recording, StepCache, VelocityCycleRecord
from .command import allowed_command
from .cycle_kernels import advance_recorded
from .fallback import FINE_POINTS, side_by_side, solve_cycle
from .fused import FusedCycle
from .horizon import FootRef, HorizonPlan, Timing
from .params import KinematicRegion, VelocityCommand, VelocityQpParameters, velocity_walking_parameters
from .problem import VelocityCycle, VelocityQp, describe_cycle
from .reference import HeadingReference, WalkHistory, instant_reference, window_terms
from .reference_kernels import window_terms_compiled
from .results import WalkResults
from .solvers import VelocitySolution, solve_casadi, solve_daqp, solve_daqp_working, solve_proxsuite
from .working_set import WorkingSet


class VelocityWalker(Recording, WalkResults):
    """Walks after a velocity command; the QP places the footsteps.

    Args:
        params: Walking parameters (default: 0.7 s single, 0.1 s double support); every phase
            time must be a whole number of MPC periods.
        qp: QP settings (weights, period, horizon, solver, command policy).
        region: Kinematic region of the footsteps (:class:`KinematicRegion` default).
        standing: ``(left, right)`` standing feet (side by side at the origin by default).
        history_seconds: Keep the last ``history_seconds`` of records only, and forget the
            supports walked (bounded memory, :mod:`~mpcwalk.com.velocity.bounded`); None (the
            default) keeps the whole walk, for :meth:`trajectory` and :attr:`plan`.
        on_cycle: Called with every cycle's
            :class:`~mpcwalk.com.velocity.bounded.VelocityCycleRecord`, after it is recorded.

    Raises:
        ParameterError: If a phase time is not a whole number of MPC periods, or the region
            lets the soles overlap or does not contain the side-by-side stance.
    """

    name = "velocity-qp"

    def __init__(self, params: WalkingParameters | None = None, qp: VelocityQpParameters | None = None,
                 region: KinematicRegion | None = None,
                 standing: tuple[Footstep, Footstep] | None = None,
                 history_seconds: float | None = None,
                 on_cycle: Callable[[VelocityCycleRecord], None] | None = None):
        self.params = params = params or velocity_walking_parameters()
        self.qp = qp = qp or VelocityQpParameters()
        self.region = region = region or KinematicRegion()
        period = params.sampling_period
        self.m = samples_in("period", qp.period, period, minimum=1)
        self.n = samples_in("horizon_time", qp.horizon_time, qp.period, minimum=1)
        for name, value in (("double_support_time", params.double_support_time),
                            ("single_support_time", params.single_support_time),
                            ("initial_phase_time", params.initial_time)):
            samples_in(name, value, qp.period, minimum=1)
        region.check_soles(params)
        for side in Side:  # the region's half-planes, once per region (~50 us a side) before a cycle
            region.halfplanes(side)
        low, high = region.lateral_interval(0.0)
        if not low - 1e-12 <= params.feet_spacing <= high + 1e-12:
            raise ParameterError("feet_spacing", params.feet_spacing,
                                 f"within the kinematic region's lateral offsets at dx = 0 "
                                 f"({low:.3g} .. {high:.3g} m), so that the feet can stop side by side")
        self.double = params.samples("double_support_time")
        self.single = params.samples("single_support_time")
        self.pred = prediction(period, self.m, self.n, params.com_height, params.gravity)
        self._fine_from_state = np.ascontiguousarray(self.pred.state_from_state[: self.m])
        self._fine_from_jerk = np.ascontiguousarray(self.pred.state_from_input[: self.m, :, 0])
        sampling = QpParameters(period=qp.period, horizon_time=qp.horizon_time,
                                points_per_period=qp.points_per_period,
                                max_com_acceleration=qp.max_com_acceleration)
        self.sampler = KeySampler(sampling, self.m, self.n, period)
        self.fine_sampler = KeySampler(replace(sampling, points_per_period=min(FINE_POINTS, self.m)),
                                       self.m, self.n, period)
        step = self.double + self.single
        self.windows = [(step, qp.forward_velocity_weight, 0.0),
                        (2 * step, 0.0, qp.lateral_velocity_weight)]
        self.builder = VelocityQp(self.pred, qp, self.windows)
        self.standing = standing or standing_feet(feet_spacing=params.feet_spacing)
        left, right = self.standing
        self._standing_refs = (FootRef.known(left), FootRef.known(right))
        self.sample = 0
        self.com_state = np.zeros((3, 2))
        self.com_state[0] = 0.5 * (left.position + right.position)
        self.heading = 0.5 * (left.yaw + right.yaw)
        self.command = VelocityCommand()
        self.start: int | None = None
        self.supports: list[Footstep] = []
        self.final: int | None = None
        self.history_seconds, self.on_cycle = history_seconds, on_cycle
        self.cycle_count = self.forgotten = self.streamed = 0  # cycles, supports forgotten, recorded
        self.reset_records()
        self.history = WalkHistory(keep=None if history_seconds is None else 2 * step + self.m)
        self.defer_stop = False  # this cycle plans a step in place instead of the stop
        self._ramp: tuple[tuple[float, float], int | None] = ((0.0, 0.0), None)  # from, start
        self._polygons = StepCache()  # polygon, hull and kinematic rows shared by the cycles
        self.working = WorkingSet()  # the daqp working subset's buffers and warm start
        self.fused, self.fused_cycle = True, FusedCycle(self)  # the default cycle's one call
        self._known_steps: list[Footstep] = []  # the supports whose FootRef is made ...
        self._known_refs: list[FootRef] = []  # ... and those FootRefs (_known_feet)
        self._variable_refs: dict[tuple, FootRef] = {}  # FootRefs of variables (_variable_foot)

    # ----------------------------------------------------------------------------- commands
    @property
    def step_time(self) -> float:
        """Double plus single support [s]."""
        return self.params.step_time

    @property
    def time(self) -> float:
        """Time of the next sample [s]."""
        return self.sample * self.params.sampling_period

    @property
    def stopped(self) -> bool:
        """Whether the last step has begun: the walk ends standing."""
        return self.final is not None

    def set_velocity(self, vx: float, vy: float = 0.0, wz: float = 0.0) -> VelocityCommand:
        """Command the walking velocity from the next cycle on (robot frame).

        Args:
            vx: Forward velocity [m/s].
            vy: Lateral velocity, to the left [m/s].
            wz: Yaw rate [rad/s].

        Returns:
            The command in force (clamped with ``on_infeasible_command='clamp'``).

        Raises:
            VelocityCommandError: If the region does not allow it and the policy is ``'error'``.
            CommandError: For a non-zero command once the walk is stopping.
        """
        command = allowed_command(VelocityCommand(vx, vy, wz), self.region, self.step_time,
                                  self.qp.on_infeasible_command)
        if self.stopped and not command.is_zero:
            raise CommandError(":setVelReference", f"the walk is stopping (its last step began "
                               f"before t = {self.time:.3f} s); a stopped walker does not restart: "
                               "start a new VelocityWalker from its final feet")
        if self.start is not None and self.sample > self.start and not self.command.is_zero:
            reference = self._heading_reference()  # ramp on from the speed commanded now
            self._ramp = (tuple(float(v) for v in reference.speed(self.command, self.sample)),
                          self.sample)
        self.command = command
        return command

    def apply_command(self, command: Any) -> VelocityCommand:
        """Apply ``:setVelReference vx vy vyaw`` (a line, or the parsed value).

        Raises:
            CommandError: For any other command (footstep commands belong to
                :class:`~mpcwalk.com.online.OnlineWalker`), or a malformed line.
        """
        from ...steps import commands

        if isinstance(command, str):
            command = commands.parse_command(command)
        if not isinstance(command, commands.SetVelocityReference):
            raise CommandError(str(command), "the velocity walker takes :setVelReference vx vy vyaw "
                               "only; footstep commands drive OnlineWalker")
        return self.set_velocity(command.vx, command.vy, command.vyaw)

    # ----------------------------------------------------------------------------- planning
    def _update_start(self) -> None:
        k, command = self.sample, self.command
        if self.start is None and not command.is_zero and not self.stopped:
            delay = math.ceil(self.qp.start_delay / self.qp.period - 1e-9) * self.m
            self.start = max(self.params.samples("initial_phase_time"), k + delay)
            goes_left = command.vy > 1e-9 or (abs(command.vy) <= 1e-9 and command.wz > 1e-9)
            left, right = self.standing
            self.supports = [right if goes_left else left]
        elif self.start is not None and k < self.start and command.is_zero:
            self.start, self.supports = None, []

    def _heading_reference(self) -> HeadingReference:
        """The heading reference of the current state (made once per state: a cycle asks often)."""
        key = (self.heading, self.command, self.start, self.final, self.sample, self._ramp)
        cached = self.__dict__.get("_heading_cache")
        if cached is not None and cached[0] == key:
            return cached[1]
        moving = not (self.start is None or self.stopped or self.command.is_zero)
        origin = max(self.sample, self.start or 0)
        period = self.params.sampling_period
        ramp_from, ramp_start = self._ramp
        reference = HeadingReference(self.heading, self.command.wz if moving else 0.0, origin, period,
                                     (self.start or 0) if ramp_start is None else ramp_start,
                                     round(self.qp.start_ramp_time / period), ramp_from)
        self._heading_cache = (key, reference)
        return reference

    def _stop_feet(self, count: int) -> tuple[bool, FootRef]:
        """``(last support beside the one before, landing beside the last)``, made once per support."""
        last, before = self.supports[count - 1], self.supports[count - 2] if count >= 2 else None
        cached = self.__dict__.get("_stop_cache")
        if cached is not None and cached[0] is last and cached[1] is before:
            return cached[2], cached[3]
        spacing = self.params.feet_spacing
        beside = before is not None and side_by_side(last, before, spacing)
        other = last.side.other
        landing = FootRef.known(last.relative(0.0, other.sign * spacing, 0.0, other))
        self._stop_cache = (last, before, beside, landing)
        return beside, landing

    def _variable_foot(self, side: Side, yaw: float, slot: int) -> FootRef:
        """The FootRef of a footstep variable, made once per (side, yaw, slot): its key is kept."""
        refs, key = self._variable_refs, (side is Side.LEFT, yaw, slot)  # an enum hashes in Python
        foot = refs.get(key)
        if foot is None:
            if len(refs) >= 1024:
                refs.clear()
            foot = refs[key] = FootRef(side, yaw, None, slot)
        return foot

    def horizon(self) -> HorizonPlan:
        """The supports of the current cycle's horizon."""
        self._update_start()
        k, fine, step = self.sample, self.m * self.n, self.double + self.single
        first = self.plan_window()
        feet = self._known_feet(first)
        final = self.final
        stopping = (self.start is not None and self.command.is_zero and final is None
                    and not self.defer_stop)
        if stopping:
            count = len(self.supports)
            beside, landing = self._stop_feet(count)
            if beside and k <= self.start + (count - 1) * step:
                final = count - 1
            else:
                feet.append(landing)
                final = count
        elif self.start is not None and final is None:
            timing = Timing(self.double, self.single, self.start, None)
            index, heading = len(self.supports), self._heading_reference()
            while timing.double_start(index) + self.double <= k + fine:
                previous = feet[index - first - 1]
                wanted = float(heading.at(timing.double_start(index)))
                turn = math.remainder(wanted - previous.yaw, 2 * math.pi)
                yaw = previous.yaw + min(max(turn, -self.region.max_turn), self.region.max_turn)
                feet.append(self._variable_foot(previous.side.other, yaw, index - len(self.supports)))
                index += 1
        timing = Timing(self.double, self.single, None if self.start is None else self.start + first * step,
                        None if final is None else final - first)
        return HorizonPlan(feet, timing, self._standing_refs, self.params, self._polygons, first)

    def describe(self, fine: bool = False) -> tuple[HorizonPlan, VelocityCycle]:
        """The horizon and the data of the current cycle's QP (nothing is advanced).

        ``fine``: at the finer key samples of :mod:`~mpcwalk.com.velocity.fallback`.
        """
        plan = self.horizon()
        walking = self._walking(plan)
        heading = self._heading_reference()
        if self.builder.compiled:
            mean, positions, headings, reference, self._current_reference = window_terms_compiled(
                self.windows, self.sample, self.m, self.n, self.com_state[0], heading,
                self.command, self.history, walking)
        else:
            mean, positions, headings, reference = window_terms(
                self.windows, self.sample, self.m, self.n, self.com_state[0], heading,
                self.command, self.history, walking)
            self._current_reference = instant_reference(
                np.arange(self.sample, self.sample + self.m), self.sample, heading, self.command,
                self.history, walking)
        sampler = self.fine_sampler if fine else self.sampler
        cycle = describe_cycle(plan, self.sample, self.com_state, reference, sampler,
                               self.region, self.qp, mean, positions, stopping=not walking,
                               window_headings=headings, compiled=self.builder.compiled)
        return plan, cycle

    def _walking(self, plan: HorizonPlan) -> bool:
        return self.start is not None and plan.timing.final is None

    def solve(self, cycle: VelocityCycle, solver: str | None = None,
              described: float = 0.0) -> VelocitySolution:
        """Solve one cycle's QP with ``solver`` (the configured one if None).

        ``described``: time already spent describing the cycle [s], added to ``build_time``.
        """
        solver = solver or self.qp.solver
        start = time.perf_counter()
        index = self.cycle_count
        if solver == "casadi":
            solution = solve_casadi(cycle, self.pred, self.qp, self.windows, index=index)
            return replace(solution, build_time=solution.build_time + described)
        problem = self.builder.build(cycle)
        build = time.perf_counter() - start + described
        if solver == "daqp" and self.builder.compiled:
            return solve_daqp_working(problem, cycle, self.working, self.qp, self.m, self.n,
                                      index, build_time=build)
        if solver == "daqp":
            return replace(solve_daqp(problem, self.qp, index, compiled=self.builder.compiled),
                           build_time=build)
        return replace(solve_proxsuite(problem, self.qp, index), build_time=build)

    # ----------------------------------------------------------------------------- cycles
    def advance(self, cycles: int = 1) -> None:
        """Run ``cycles`` MPC periods.

        Raises:
            NoSolutionFound: If a cycle's QP has no solution (with the solver's status).
        """
        for _ in range(cycles):
            started = time.perf_counter()
            plan, count, solution, jerk, footsteps, fine, deferred = solve_cycle(self)
            self.apply_cycle(plan, jerk, footsteps)
            self.record_cycle({
                "cycle_time": time.perf_counter() - started,
                "build_time": solution.build_time, "solve_time": solution.solve_time,
                "status": solution.status, "iterations": solution.iterations,
                "active_rows": solution.active_rows, "rows": solution.row_count,
                "footstep_variables": count, "stop_deferred": deferred,
                "fine_sampling": fine,
                "command": (self.command.vx, self.command.vy, self.command.wz)})

    def apply_cycle(self, plan: HorizonPlan, jerk: np.ndarray, footsteps: np.ndarray) -> None:
        """Apply a cycle's first jerk for one MPC period and fix the footsteps whose swing begins."""
        k, m, history, final_before = self.sample, self.m, self.history, self.final
        fine, states, headings, jerks = (np.empty((m, 3, 2)), np.empty((m, 3, 2)), np.empty(m),
                                         np.empty((m, 2)))
        heading, held = self._heading_reference(), history.reserve(m)
        advance_recorded(self._fine_from_state, self._fine_from_jerk, self.com_state, jerk[None],
                         float(heading.heading), float(heading.rate), float(heading.period),
                         int(heading.origin), k, fine, states, headings, jerks, self._current_reference,
                         history.positions, history.references, history.headings, held)
        history.count += m
        constant, weights = plan.cycle_centres(k, m, self.n)[:2]
        centres = constant + weights @ footsteps if weights.shape[1] else constant.copy()
        count = len(self.supports)
        timing, known = plan.timing, count - plan.first  # the plan counts from plan.first
        if plan.timing.final is not None and self.final is None:
            final = timing.final
            if final == known and timing.swing_start(final) < k + m:
                last = plan.feet[final]
                self.supports.append(Footstep(*last.position, last.yaw, last.side))
                self.final = final + plan.first
            elif final == known - 1 and timing.double_start(final) < k + m:
                self.final = final + plan.first
        first = len(plan.feet) - plan.slot_count  # the variables are the last feet
        for index, foot in enumerate(plan.feet[first:], start=first):
            if foot.slot is not None and timing.swing_start(index) < k + m:
                x, y = footsteps[foot.slot]
                self.supports.append(Footstep(float(x), float(y), foot.yaw, foot.side))
        self.record_samples(k, states, jerk, centres, jerks)
        if len(self.supports) > count:
            self._polygons.new_step()
        heading = heading if self.final == final_before else self._heading_reference()  # a new final
        self.heading = float(heading.at(k + m))
        self.com_state = fine[-1]
        self.sample = k + m
        self.forget_walked()

    def advance_to(self, time_s: float) -> None:
        """Run cycles until the walk reaches ``time_s`` [s]."""
        target = int(math.ceil(time_s / self.params.sampling_period - 1e-9))
        while self.sample < target:
            self.advance()
