"""Weights and options of the whole-body stage, and the seed's walk modes (table 3.1)."""

from __future__ import annotations

import enum
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError

#: Momentum components, in the order of :attr:`WholeBodyParameters.momentum_selection`.
MOMENTUM_COMPONENTS = ("Px", "Py", "Pz", "Lx", "Ly", "Lz")


class WalkMode(enum.Enum):
    """Walk modes of the seed's table 3.1 that the whole-body stage honours (seed numbers)."""

    NORMAL = 0
    HIP_HEIGHT = 1
    UPPER_BODY_WAYPOINTS = 3
    UPPER_BODY_EXTERNAL = 4


@dataclass(frozen=True)
class WholeBodyParameters:
    """Weights and options of the whole-body stage (units of the cost terms in brackets).

    Attributes:
        com_weight: Weight of the CoM task [1/m^2]; ignored when ``com_hard``.
        com_hard: Make the CoM task a hard equality (as the feet) instead of a weighted one.
        trunk_orientation_weight: Weight of the trunk orientation task (roll = pitch = 0, yaw =
            mean of the feet yaws) [1/rad^2].
        waist_orientation_weight: Weight of the same orientation task on the waist (floating
            base) [1/rad^2]; it keeps the pelvis level on robots with waist joints.
        momentum_weight: Weight ``w_L`` of the angular momentum task [1/(N m s)^2]. placo's task
            divides its Jacobian by the period (``A_L / T``), so the weight is tiny.
        momentum_selection: Which of ``(Px, Py, Pz, Lx, Ly, Lz)`` are controlled (the seed's
            selection matrix S); linear components select the CoM task axes.
        posture_weight: Weight of the half-sitting posture task [1/rad^2].
        upper_body_weight: Weight of the upper-body joint targets (arm swing excluded) [1/rad^2].
        arm_swing_gain: Gain ``k`` of the arm swing heuristic (0: off), see
            :class:`~mpcwalk.body.arm_swing.ArmSwing`; negative swings the arms against the legs.
        arm_swing_weight: Weight of the hand forward-position tasks [1/m^2].
        iterations_per_sample: placo solves per sampling period.
        initial_iterations: Solves at the first sample, to bring half-sitting onto the walk start.
        mode: Walk mode (seed table 3.1).
        com_height_offsets: ``HIP_HEIGHT`` mode: CoM height offset [m] reached in each single
            support phase (step), in order; the last one is held.
        upper_body_waypoints: ``UPPER_BODY_WAYPOINTS`` mode: ``(time [s], {joint: angle [rad]})``
            pairs in increasing time.
        upper_body_hook: ``UPPER_BODY_EXTERNAL`` mode: ``hook(t [s], q) -> {joint: angle}``
            called every sample, the seed's "other plugin".
        joint_limits: Enforce the joint position limits.
        velocity_limits: Enforce the joint velocity limits.
        check_legs: Check the walk against the legs before the IK
            (:func:`mpcwalk.body.reach.check_leg_kinematics`), raising ``LegReachError``.
    """

    com_weight: float = 100.0
    com_hard: bool = True
    trunk_orientation_weight: float = 1e-2
    waist_orientation_weight: float = 1e-2
    momentum_weight: float = 1e-6
    momentum_selection: tuple[bool, bool, bool, bool, bool, bool] = (True,) * 6
    posture_weight: float = 3e-4
    upper_body_weight: float = 1e-1
    arm_swing_gain: float = 0.0
    arm_swing_weight: float = 1e-1
    iterations_per_sample: int = 2
    initial_iterations: int = 200
    mode: WalkMode = WalkMode.NORMAL
    com_height_offsets: tuple[float, ...] = ()
    upper_body_waypoints: tuple[tuple[float, Mapping[str, float]], ...] = ()
    upper_body_hook: Callable[[float, np.ndarray], Mapping[str, float]] | None = field(
        default=None, compare=False)
    joint_limits: bool = True
    velocity_limits: bool = True
    check_legs: bool = True

    def __post_init__(self) -> None:
        for name in ("com_weight", "trunk_orientation_weight", "waist_orientation_weight",
                     "momentum_weight", "posture_weight", "upper_body_weight", "arm_swing_weight"):
            if not math.isfinite(getattr(self, name)) or getattr(self, name) < 0.0:
                raise ParameterError(name, getattr(self, name), "a finite number >= 0")
        if not math.isfinite(self.arm_swing_gain):
            raise ParameterError("arm_swing_gain", self.arm_swing_gain, "a finite number")
        selection = tuple(bool(s) for s in self.momentum_selection)
        if len(selection) != 6:
            raise ParameterError("momentum_selection", self.momentum_selection,
                                 f"six booleans for {', '.join(MOMENTUM_COMPONENTS)}")
        object.__setattr__(self, "momentum_selection", selection)
        for name in ("iterations_per_sample", "initial_iterations"):
            if int(getattr(self, name)) < 1:
                raise ParameterError(name, getattr(self, name), "an integer >= 1")
        if not isinstance(self.mode, WalkMode):
            raise ParameterError("mode", self.mode, ", ".join(m.name for m in WalkMode))
        needs = {WalkMode.HIP_HEIGHT: "com_height_offsets",
                 WalkMode.UPPER_BODY_WAYPOINTS: "upper_body_waypoints",
                 WalkMode.UPPER_BODY_EXTERNAL: "upper_body_hook"}
        if self.mode in needs and not getattr(self, needs[self.mode]):
            raise ParameterError(needs[self.mode], getattr(self, needs[self.mode]),
                                 f"must be given in mode {self.mode.name}")
