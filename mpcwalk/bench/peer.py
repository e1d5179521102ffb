"""placo's ``WalkPatternGenerator`` on an mpcwalk footstep plan: the peer of ``mpcwalk bench``.

placo (Rhoban) plans the CoM of a whole walk as one QP over its supports: a LIPM whose jerk is
constant over each planning step ``dt``, the ZMP inside each support polygon (hard, at the
planning steps) and drawn to the support's centre (soft), the CoM at rest at the end. ``replan``
solves it again from a time of a previous trajectory over the supports left. :class:`PlacoPeer`
gives it mpcwalk's walk: the standing foot that moves first then every support of the
:class:`~mpcwalk.steps.footsteps.FootstepPlan` as 4x4 frames, through ``make_supports(start, middle,
end)``; the single and double support times; one start/end double support lasting
``initial_time + double_support_time``, which is mpcwalk's initial phase plus its first ZMP shift
and, with :func:`peer_walking_parameters` (``final_phase_time = initial_time``), its last shift
plus its final phase, so both walks match phase by phase; the CoM height, foot size, feet
spacing; ``zmp_margin = 0``. ``dt`` must divide the support times: 0.02 s (39 steps per 0.78 s
single support, one per 0.02 s double support) is the coarsest that does for the seed's timing.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..errors import MissingDependency, ParameterError
from ..params import WalkingParameters
from ..steps.footsteps import Footstep, FootstepPlan, Side


def _placo() -> Any:
    try:
        import placo  # noqa: PLC0415
    except ImportError as error:  # pragma: no cover - depends on the environment
        raise MissingDependency("placo", "wholebody") from error
    return placo


@contextlib.contextmanager
def _silenced_native_output():
    """File descriptors 1 and 2 to /dev/null inside the block.

    placo prints "WARNING: Can't find head frames in the model, camera_look_at won't work" (on
    stderr) on loading a robot without a head, which says nothing about the benchmark (the peer
    never uses the camera).
    """
    import ctypes

    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    with open(os.devnull, "w") as sink:
        os.dup2(sink.fileno(), 1)
        os.dup2(sink.fileno(), 2)
    try:
        yield
    finally:
        ctypes.CDLL(None).fflush(None)
        for fd, copy in zip((1, 2), saved):
            os.dup2(copy, fd)
            os.close(copy)


def peer_walking_parameters(params: WalkingParameters) -> WalkingParameters:
    """``params`` with the final phase as long as the initial one, the timing placo can express."""
    return replace(params, final_phase_time=params.initial_time)


def _whole(name: str, duration: float, dt: float) -> int:
    count = round(duration / dt)
    if count < 1 or abs(count * dt - duration) > 1e-9:
        raise ParameterError("placo dt", dt, f"must divide {name} = {duration:g} s")
    return count


def placo_parameters(params: WalkingParameters, dt: float = 0.02, zmp_margin: float = 0.0):
    """``placo.HumanoidParameters`` with mpcwalk's timing, CoM height and feet.

    Args:
        params: Walking parameters (see :func:`peer_walking_parameters` for the final phase).
        dt: placo's planning step [s]; it must divide the support times.
        zmp_margin: Margin [m] by which placo shrinks its support polygons.

    Raises:
        ParameterError: If ``dt`` does not divide a support time, or the final phase does not
            last as long as the initial one.
    """
    placo = _placo()
    if abs(params.final_phase_time - params.initial_time) > 1e-9:
        raise ParameterError("final_phase_time", params.final_phase_time,
                             f"the initial phase time {params.initial_time:g} s for placo, which "
                             "has one duration for its start and end supports "
                             "(use peer_walking_parameters)")
    single = _whole("single_support_time", params.single_support_time, dt)
    double = _whole("double_support_time", params.double_support_time, dt)
    start_end = _whole("initial_time + double_support_time",
                       params.initial_time + params.double_support_time, dt)
    parameters = placo.HumanoidParameters()
    parameters.single_support_duration = params.single_support_time
    parameters.single_support_timesteps = single
    parameters.double_support_ratio = double / single
    parameters.startend_double_support_ratio = start_end / single
    parameters.walk_com_height = params.com_height
    parameters.walk_foot_height = params.step_height
    parameters.foot_length = params.foot_length
    parameters.foot_width = params.foot_width
    parameters.feet_spacing = params.feet_spacing
    parameters.zmp_margin = zmp_margin
    parameters.walk_trunk_pitch = 0.0
    return parameters


def placo_footstep(step: Footstep, params: WalkingParameters):
    """One mpcwalk footstep as a ``placo.Footstep`` (sole frame on the ground, z up)."""
    placo = _placo()
    footstep = placo.Footstep(params.foot_width, params.foot_length)
    footstep.side = placo.HumanoidRobot_Side.left if step.side is Side.LEFT else (
        placo.HumanoidRobot_Side.right)
    frame = np.eye(4)
    cos, sin = math.cos(step.yaw), math.sin(step.yaw)
    frame[:2, :2] = [[cos, -sin], [sin, cos]]
    frame[:2, 3] = step.x, step.y
    footstep.frame = frame
    return footstep


def placo_supports(plan: FootstepPlan, params: WalkingParameters):
    """Placo's supports for a plan: start double support, then single and double supports, end."""
    placo = _placo()
    first = plan.supports[0]
    steps = [plan.start(first.side.other), *plan.supports]
    footsteps = placo.Footsteps()
    footsteps.extend([placo_footstep(step, params) for step in steps])
    return placo.FootstepsPlanner.make_supports(footsteps, 0.0, True, True, True)


@dataclass(frozen=True)
class PlacoSamples:
    """A placo trajectory sampled: ``time`` (K,) [s], ``com_position`` (K, 3), ``zmp`` (K, 2) [m]."""

    time: np.ndarray
    com_position: np.ndarray
    zmp: np.ndarray


class PlacoPeer:
    """Placo's walk pattern generator set up for one mpcwalk plan on one robot.

    Args:
        plan: The footstep plan.
        params: Walking parameters; their final phase must last as long as the initial one
            (:func:`peer_walking_parameters`).
        robot: Robot name (``robots/<name>``) whose URDF placo loads.
        dt: placo's planning step [s].
        zmp_margin: Margin of placo's ZMP constraints [m].
    """

    def __init__(self, plan: FootstepPlan, params: WalkingParameters, robot: str = "hrp2like",
                 dt: float = 0.02, zmp_margin: float = 0.0):
        from ..body.placo_urdf import placo_urdf
        from ..body.robots import robot_description

        placo = _placo()
        self.plan_value, self.params, self.dt = plan, params, dt
        self.parameters = placo_parameters(params, dt, zmp_margin)
        with _silenced_native_output():
            self.robot = placo.HumanoidRobot("", 0, placo_urdf(robot_description(robot)))
            self.generator = placo.WalkPatternGenerator(self.robot, self.parameters)
        self.omega = math.sqrt(params.gravity / params.com_height)
        self._supports = placo_supports(plan, params)
        self._schedule, t = [], 0.0  # (start [s], end [s], support) of every support
        p = self.parameters
        for support in self._supports:
            duration = (p.startend_double_support_duration() if support.start or support.end else
                        p.double_support_duration() if support.is_both() else p.single_support_duration)
            self._schedule.append((t, t + duration, support))
            t += duration

    @property
    def initial_com(self) -> np.ndarray:
        """``(3,)`` initial CoM [m]: above the midpoint of the standing feet."""
        return np.array([*self.plan_value.initial_com_xy, self.params.com_height])

    def plan(self):
        """The whole walk planned from rest (``WalkPatternGenerator.plan``)."""
        return self.generator.plan(self._supports, self.initial_com, 0.0)

    @property
    def duration(self) -> float:
        """Duration of the walk [s]."""
        return self._schedule[-1][1]

    def supports_from(self, t: float, horizon: float | None = None):
        """The supports left at time ``t`` [s], the current one marked as partly elapsed.

        Args:
            t: Replanning time [s].
            horizon: If given, keep only the supports that start before ``t + horizon`` [s]
                (the horizon is rounded up to whole supports); None keeps the rest of the walk.
        """
        placo = _placo()
        schedule = self._schedule
        index = next((i for i, (_, end, _) in enumerate(schedule) if t < end - 1e-9),
                     len(schedule) - 1)
        supports = placo.Supports()
        for position, (start, end, support) in enumerate(schedule[index:]):
            beyond = horizon is not None and position > 0 and start >= t + horizon - 1e-9
            if beyond and supports[len(supports) - 1].is_both():
                break  # placo needs a double support after every single support
            elapsed = (t - start) / (end - start) if position == 0 else 0.0
            kept = support.elapsed_ratio
            support.elapsed_ratio = min(max(elapsed, 0.0), 1.0 - 1e-6)
            supports.append(support)  # appends a copy
            support.elapsed_ratio = kept  # the walk's own supports stay unelapsed (for plan())
        return supports

    def replan_inputs(self, t: float, horizon: float | None = None):
        """``(supports, t')`` for a replan at ``t`` [s], ``t'`` nudged 1 us past a support's start.

        placo's replan reads the old trajectory's foot velocity at ``t'``; exactly at the end of
        a double support it asks that double support for its side and throws.
        """
        if any(abs(t - start) < 1e-6 for start, _, _ in self._schedule[1:]):
            t += 1e-6
        return self.supports_from(t, horizon), t

    def replan(self, trajectory, t: float, horizon: float | None = None):
        """``WalkPatternGenerator.replan`` from ``trajectory`` at time ``t`` [s]."""
        supports, t = self.replan_inputs(t, horizon)
        return self.generator.replan(supports, trajectory, t)

    def _at(self, trajectory, t: float) -> tuple[np.ndarray, np.ndarray]:
        t = min(t, trajectory.t_end)
        return trajectory.get_p_world_CoM(t), trajectory.get_p_world_ZMP(t, self.omega)

    def sample(self, trajectory, times: np.ndarray) -> PlacoSamples:
        """CoM and ZMP of a placo trajectory at ``times`` [s] (clipped to its time range)."""
        com, zmp = zip(*(self._at(trajectory, t) for t in times))
        return PlacoSamples(np.asarray(times, dtype=float), np.array(com), np.array(zmp))

    def receding(self, times: np.ndarray, period: float, horizon: float | None,
                 clock=None) -> tuple[PlacoSamples, list[float]]:
        """Placo run as an MPC: replanned every ``period`` over ``horizon``, first part kept.

        Args:
            times: ``(K,)`` sample times [s] of the output.
            period: Time between replans [s].
            horizon: Replanning horizon [s] (None: the rest of the walk).
            clock: Timer (``time.perf_counter`` if None).

        Returns:
            The executed CoM and ZMP at ``times``, and the duration of every replan [s].
        """
        import time as _time

        clock = clock or _time.perf_counter
        trajectory = self.generator.plan(self.supports_from(0.0, horizon), self.initial_com, 0.0)
        com, zmp, durations = np.empty((len(times), 3)), np.empty((len(times), 2)), []
        next_replan = period
        for k, t in enumerate(times):
            if t >= next_replan - 1e-9 and t < self.duration - 1e-9:
                supports, t_replan = self.replan_inputs(t, horizon)
                start = clock()
                trajectory = self.generator.replan(supports, trajectory, t_replan)
                durations.append(clock() - start)
                next_replan += period
            com[k], zmp[k] = self._at(trajectory, t)
        return PlacoSamples(np.asarray(times, dtype=float), com, zmp), durations


# --------------------------------------------------------------------------------------------
