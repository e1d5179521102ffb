"""The ``[walk]`` table of a ``robot.toml``: how a robot walks when nothing else is said.

Read by :mod:`mpcwalk.body.robots` into :attr:`RobotDescription.walk
<mpcwalk.body.robots.RobotDescription>`, used by :mod:`mpcwalk.body.fitted_walk` to fit the
walking parameters, the step limits and the arm swing to the robot. Every key is optional; a
missing key takes the seed's (HRP-2's) value, that of :class:`~mpcwalk.params.WalkingParameters`,
:class:`~mpcwalk.params.FeasibilityLimits` and :data:`~mpcwalk.body.arm_swing.DEFAULT_ARM_SWING_GAIN`::

    [walk]
    step_height = 0.12        # swing foot apex [m]
    max_forward = 0.40        # step limits [m], as FeasibilityLimits
    max_backward = 0.25
    min_width = 0.05
    max_width = 0.45
    max_rotation = 0.6109     # [rad]
    arm_swing_gain = -1.0     # k of the arm swing, chosen so that the swing lowers peak |L_z|
    arm_swing_weight = 0.1    # weight of the hand tasks [1/m^2]
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

from ..errors import ParameterError


@dataclass(frozen=True)
class RobotWalkSettings:
    """The ``[walk]`` table (module docstring); lengths in [m], angles in [rad].

    Attributes:
        step_height: Swing foot apex height [m].
        max_forward: Largest forward step [m].
        max_backward: Largest backward step [m].
        min_width: Smallest lateral distance between successive supports [m].
        max_width: Largest lateral distance between successive supports [m].
        max_rotation: Largest change of yaw in one step [rad].
        arm_swing_gain: Arm swing gain ``k`` (:mod:`mpcwalk.body.arm_swing`).
        arm_swing_weight: Weight of the hand tasks of the arm swing [1/m^2].
    """

    step_height: float = 0.12
    max_forward: float = 0.40
    max_backward: float = 0.25
    min_width: float = 0.05
    max_width: float = 0.45
    max_rotation: float = math.radians(35.0)
    arm_swing_gain: float = -1.0
    arm_swing_weight: float = 0.1

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ParameterError(f"[walk] {f.name}", value, "a finite number")
            object.__setattr__(self, f.name, float(value))
            if f.name != "arm_swing_gain" and value < 0.0:
                raise ParameterError(f"[walk] {f.name}", value, "must be >= 0")


def read_walk_table(robot: str, table: Mapping[str, Any] | None) -> RobotWalkSettings:
    """The settings of a ``[walk]`` table (None: no table, every default).

    Raises:
        ParameterError: For an unknown key or a bad value, naming the robot's file.
    """
    table = dict(table or {})
    known = {f.name for f in fields(RobotWalkSettings)}
    unknown = sorted(set(table) - known)
    if unknown:
        raise ParameterError(f"robots/{robot}/robot.toml [walk]", unknown,
                             "keys among " + ", ".join(sorted(known)))
    try:
        return RobotWalkSettings(**table)
    except ParameterError as error:
        raise ParameterError(f"robots/{robot}/robot.toml {error.name}", error.value,
                             error.allowed) from None
