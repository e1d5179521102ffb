"""Walks fitted to a robot: walking parameters, step limits and arm swing from its ``robot.toml``.

The seed's defaults are HRP-2's (feet 0.19 m apart, a 0.23 x 0.14 m sole, the CoM at 0.814 m,
0.12 m steps high). Another robot walks with its own values unless the caller gives them:

=====================  ===========================================================
walking parameter      from
=====================  ===========================================================
``feet_spacing``       ``[feet] spacing``
``foot_length/width``  ``[feet] length``, ``[feet] width``
``com_height``         the CoM height of the half-sitting posture (pinocchio)
``step_height``        ``[walk] step_height``
step limits            ``[walk] max_forward ... max_rotation`` (:class:`FeasibilityLimits`)
arm swing              ``[walk] arm_swing_gain``, ``arm_swing_weight``
=====================  ===========================================================

The CoM generators (:mod:`mpcwalk.com`) know nothing of robots: these functions turn a
:class:`~mpcwalk.body.robots.RobotDescription` into the plain parameter values they take.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import replace
from typing import Any

from .. import optional as _optional
from ..errors import ParameterError
from ..params import FeasibilityLimits, WalkingParameters
from .robots import RobotDescription, half_sitting_configuration, load_model

#: The walking parameters :func:`robot_walking_parameters` takes from the robot.
FITTED_FIELDS = ("feet_spacing", "foot_length", "foot_width", "com_height", "step_height")


def half_sitting_com_height(description: RobotDescription, model: Any | None = None) -> float:
    """Height [m] of the CoM above the soles in half-sitting (the cart-table ``z_c``)."""
    pin = _optional.pinocchio()
    model = load_model(description) if model is None else model
    q = half_sitting_configuration(description, model)
    return float(pin.centerOfMass(model, model.createData(), q)[2])


def robot_walking_parameters(description: RobotDescription,
                             params: WalkingParameters | None = None,
                             given: Iterable[str] = (), model: Any | None = None) -> WalkingParameters:
    """``params`` with the robot's feet spacing, sole size, CoM height and step height.

    Args:
        description: The robot.
        params: Walking parameters to start from (the seed's defaults if None); their timing,
            model and every field not in :data:`FITTED_FIELDS` are kept.
        given: Names of the fields the user set, which keep the value of ``params``.
        model: The robot's pinocchio model, if already loaded (for the CoM height).

    Raises:
        ParameterError: If ``given`` names an unknown field, or the robot's values are not
            valid walking parameters (for example a sole wider than the feet spacing).
    """
    params = params or WalkingParameters()
    given = set(given)
    unknown = given - set(WalkingParameters.__dataclass_fields__)
    if unknown:
        raise ParameterError("given", sorted(unknown), "names of WalkingParameters fields")
    values: dict[str, float] = {"feet_spacing": description.feet_spacing,
                                "foot_length": description.foot_length,
                                "foot_width": description.foot_width,
                                "step_height": description.walk.step_height}
    if "com_height" not in given:
        values["com_height"] = half_sitting_com_height(description, model)
    return replace(params, **{k: v for k, v in values.items() if k not in given})


def robot_feasibility_limits(description: RobotDescription,
                             limits: FeasibilityLimits | None = None) -> FeasibilityLimits:
    """``limits`` (the defaults if None) with the robot's step limits of its ``[walk]`` table."""
    walk = description.walk
    return replace(limits or FeasibilityLimits(), max_forward=walk.max_forward,
                   max_backward=walk.max_backward, min_width=walk.min_width,
                   max_width=walk.max_width, max_rotation=walk.max_rotation)
