"""Upper-body strategies of the whole-body stage: arm swing (seed 2.3.7) and the walk modes.

**Arm swing.** The seed's heuristic: "the hand movement has a linear relationship with the foot
of the same side in the waist coordinates". With :math:`f_x(t)` the forward coordinate of a sole
target and :math:`h_x(t)` that of the same-side hand, both in the waist (floating base) frame,

.. math::

    h_x(t) = h_x(0) + k \\, (f_x(t) - f_x(0)),

where :math:`k` is :attr:`~mpcwalk.body.wholebody.WholeBodyParameters.arm_swing_gain` and the
``(0)`` values are those of the robot standing at the start. With :math:`k < 0` a hand moves
back while its foot moves forward, as in human walking: the arms' angular momentum about the
vertical then opposes the legs'. It is imposed by a soft position task on the hand's x in the
waist frame (y and z are left to the posture task). The best gain depends on the ratio of arm
to leg inertia; and the angular momentum task of :mod:`mpcwalk.body.wholebody` (``Lz`` selected)
already moves the free joints against :math:`L_z`, so with both on the compensations add up and
can overshoot (measure with ``mpcwalk walk --whole-body --arm-swing GAIN --summary-json``).

**Walk modes** (the seed's table 3.1). A whole-body stage can honour four of the five:

====  ==============================  =====================================================
mode  seed meaning                    here
====  ==============================  =====================================================
0     normal walking                  :attr:`WalkMode.NORMAL`
1     modification of the hip height  :attr:`WalkMode.HIP_HEIGHT`: a CoM height offset per
                                      step, reached along a quintic during the step
2     stepping over                   not honoured: it changes the foot trajectories, which
                                      belong to the reference, not to the whole-body stage
3     upper body through way-points   :attr:`WalkMode.UPPER_BODY_WAYPOINTS`: joint way-points
                                      interpolated per joint (quintic, rest at way-points)
4     upper body left to a plugin     :attr:`WalkMode.UPPER_BODY_EXTERNAL`: a hook
                                      ``hook(t, q) -> {joint: angle}`` called every sample
====  ==============================  =====================================================
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import ParameterError
from .wholebody_params import WalkMode, WholeBodyParameters

if TYPE_CHECKING:  # pragma: no cover
    from ..trajectory import WalkTrajectory
    from .robots import RobotDescription

#: Gain of ``mpcwalk walk --arm-swing`` when no value is given (see :class:`ArmSwing`).
DEFAULT_ARM_SWING_GAIN = -1.0


def _quintic(s: np.ndarray | float) -> np.ndarray | float:
    return s**3 * (10.0 - 15.0 * s + 6.0 * s * s)


def single_support_phases(support: Sequence[str]) -> list[tuple[int, int]]:
    """``(first sample, sample count)`` of every single-support phase (every step), in order."""
    labels = np.asarray(support)
    single = labels != "double"
    phases, k = [], 0
    while k < len(labels):
        if single[k]:
            start = k
            while k < len(labels) and labels[k] == labels[start]:
                k += 1
            phases.append((start, k - start))
        else:
            k += 1
    return phases


def com_height_offsets(trajectory: WalkTrajectory, params: WholeBodyParameters) -> np.ndarray:
    """``(K,)`` CoM height offsets [m] of the ``HIP_HEIGHT`` mode (zeros in the other modes).

    During step ``j`` (its single-support phase) the offset moves from its previous value to
    ``com_height_offsets[j]`` along the rest-to-rest quintic; steps past the end of the list
    keep the last value.
    """
    offsets = np.zeros(trajectory.sample_count)
    if params.mode is not WalkMode.HIP_HEIGHT:
        return offsets
    wanted = list(params.com_height_offsets)
    previous = 0.0
    for index, (start, count) in enumerate(single_support_phases(trajectory.support)):
        target = wanted[min(index, len(wanted) - 1)]
        s = (np.arange(count) + 1.0) / count
        offsets[start:start + count] = previous + _quintic(s) * (target - previous)
        offsets[start + count:] = target
        previous = target
    return offsets


def interpolate_waypoints(
    waypoints: Sequence[tuple[float, Mapping[str, float]]],
) -> Callable[[float, np.ndarray], dict[str, float]]:
    """A hook ``(t, q) -> {joint: angle}`` through joint way-points.

    Each joint is interpolated over the way-points that name it, along the rest-to-rest quintic
    between consecutive ones (zero velocity and acceleration at every way-point), and held
    before the first and after the last.

    Args:
        waypoints: ``(time [s], {joint: angle [rad]})`` pairs in strictly increasing time.

    Raises:
        ParameterError: If the times do not increase or an angle is not finite.
    """
    times = [float(t) for t, _ in waypoints]
    if any(b <= a for a, b in zip(times, times[1:])) or not all(map(math.isfinite, times)):
        raise ParameterError("upper_body_waypoints", times, "strictly increasing finite times")
    series: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for name in sorted({name for _, angles in waypoints for name in angles}):
        points = [(float(t), float(angles[name])) for t, angles in waypoints if name in angles]
        if not all(math.isfinite(a) for _, a in points):
            raise ParameterError("upper_body_waypoints", name, "finite angles [rad]")
        series[name] = (np.array([t for t, _ in points]), np.array([a for _, a in points]))

    def hook(t: float, q: np.ndarray) -> dict[str, float]:
        targets = {}
        for name, (ts, angles) in series.items():
            i = int(np.searchsorted(ts, t, side="right"))
            if i == 0 or i == len(ts):
                targets[name] = float(angles[max(i - 1, 0)])
                continue
            s = (t - ts[i - 1]) / (ts[i] - ts[i - 1])
            targets[name] = float(angles[i - 1] + _quintic(s) * (angles[i] - angles[i - 1]))
        return targets

    return hook


@dataclass(frozen=True)
class UpperBodyTargets:
    """Upper-body joint targets of the current walk mode (empty in NORMAL and HIP_HEIGHT).

    Attributes:
        hook: ``(t, q) -> {joint: angle}``, or None.
        joint_names: The robot's joints, to check the hook's answers.
    """

    hook: Callable[[float, np.ndarray], Mapping[str, float]] | None
    joint_names: tuple[str, ...]

    @classmethod
    def from_parameters(cls, params: WholeBodyParameters,
                        joint_names: Sequence[str]) -> UpperBodyTargets:
        """The strategy of ``params.mode``."""
        hook = None
        if params.mode is WalkMode.UPPER_BODY_WAYPOINTS:
            hook = interpolate_waypoints(params.upper_body_waypoints)
        elif params.mode is WalkMode.UPPER_BODY_EXTERNAL:
            hook = params.upper_body_hook
        return cls(hook, tuple(joint_names))

    @property
    def active(self) -> bool:
        """Whether the mode sets upper-body targets."""
        return self.hook is not None

    def targets(self, t: float, q: np.ndarray) -> dict[str, float]:
        """Joint targets [rad] at time ``t`` [s] for the configuration ``q``.

        Raises:
            ParameterError: If the hook names an unknown joint or gives a non-finite angle.
        """
        if self.hook is None:
            return {}
        answer = {str(k): float(v) for k, v in dict(self.hook(float(t), np.array(q))).items()}
        for name, angle in answer.items():
            if name not in self.joint_names:
                raise ParameterError("upper-body joint", name, "a joint of the robot: " +
                                     ", ".join(self.joint_names))
            if not math.isfinite(angle):
                raise ParameterError(name, angle, "a finite angle [rad]")
        return answer


class ArmSwing:
    """Hand forward-position tasks following the same-side foot in the waist frame.

    Args:
        gain: ``k`` of the module docstring (dimensionless); negative for a natural swing.
        robot: placo ``RobotWrapper`` standing at the walk's start (kinematics updated).
        waist_frame: Frame of the floating base.
        description: Robot description (hand and foot frames).
    """

    def __init__(self, gain: float, robot: Any, waist_frame: str, description: RobotDescription):
        self.gain = float(gain)
        self.robot = robot
        self.waist_frame = waist_frame
        self.hands = {side: description.frames[f"{side}_hand"] for side in ("left", "right")}
        feet = {side: description.frames[f"{side}_foot"] for side in ("left", "right")}
        self.hand_start = {side: robot.get_T_a_b(waist_frame, hand)[:3, 3].copy()
                           for side, hand in self.hands.items()}
        self.foot_start = {side: float(robot.get_T_a_b(waist_frame, foot)[0, 3])
                           for side, foot in feet.items()}
        self.tasks: dict[str, Any] = {}

    def add_tasks(self, solver: Any, weight: float) -> None:
        """Add the two soft hand tasks (x in the waist frame) to a placo solver."""
        for side, hand in self.hands.items():
            task = solver.add_relative_position_task(self.waist_frame, hand,
                                                     self.hand_start[side])
            task.mask.set_axises("x")
            task.configure(f"{side}_arm_swing", "soft", weight)
            self.tasks[side] = task

    def hand_target(self, side: str, foot_pose: np.ndarray) -> np.ndarray:
        """Hand target [m] in the waist frame for a sole pose row ``x, y, z, ...`` (world)."""
        waist = np.asarray(self.robot.get_T_world_frame(self.waist_frame))
        foot_x = float((waist[:3, :3].T @ (np.asarray(foot_pose[:3]) - waist[:3, 3]))[0])
        target = self.hand_start[side].copy()
        target[0] += self.gain * (foot_x - self.foot_start[side])
        return target

    def update(self, left_foot: np.ndarray, right_foot: np.ndarray) -> None:
        """Move the hand targets for the current sole targets (rows ``x, y, z, r, p, y``)."""
        for side, pose in (("left", left_foot), ("right", right_foot)):
            self.tasks[side].target = self.hand_target(side, pose)
