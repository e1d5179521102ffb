"""What a simulation walks: the robot's walking parameters, the footsteps and their reference."""

from __future__ import annotations

from dataclasses import replace

from .. import optional as _optional
from ..body.robots import RobotDescription, half_sitting_configuration, load_model, robot_description
from ..com.pipeline import DEFAULT_STEPS, plan_from_steps
from ..params import WalkingParameters
from ..steps.footsteps import FootstepPlan, standing_feet
from ..steps.reference import ZmpReference, zmp_reference


def standing_com_height(description: RobotDescription) -> float:
    """Height [m] of the CoM above the soles in half-sitting (pinocchio)."""
    pin = _optional.pinocchio()
    model = load_model(description)
    q = half_sitting_configuration(description, model)
    return float(pin.centerOfMass(model, model.createData(), q)[2])


def robot_walking_parameters(params: WalkingParameters | None,
                             robot: str | RobotDescription) -> WalkingParameters:
    """``params`` with the robot's CoM height (half-sitting), sole size and feet spacing.

    Args:
        params: Walking parameters (the seed's defaults if None).
        robot: Robot name or description.
    """
    description = robot_description(robot) if isinstance(robot, str) else robot
    return replace(params or WalkingParameters(), com_height=standing_com_height(description),
                   foot_length=description.foot_length, foot_width=description.foot_width,
                   feet_spacing=description.feet_spacing)


def default_plan(params: WalkingParameters) -> FootstepPlan:
    """The default walk (:data:`mpcwalk.com.pipeline.DEFAULT_STEPS`) with these parameters."""
    return plan_from_steps(DEFAULT_STEPS, params)


def standing_plan(params: WalkingParameters) -> FootstepPlan:
    """No step: both feet stay side by side around the origin (stand still)."""
    left, right = standing_feet(feet_spacing=params.feet_spacing)
    return FootstepPlan(left, right, (left,))


def simulation_reference(plan: FootstepPlan | None, params: WalkingParameters | None,
                         robot: str = "hrp2like") -> ZmpReference:
    """The ZMP reference :func:`~mpcwalk.sim.loop.simulate` walks for these arguments."""
    params = robot_walking_parameters(params, robot)
    return zmp_reference(plan if plan is not None else default_plan(params), params)
