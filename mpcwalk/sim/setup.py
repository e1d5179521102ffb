"""What a simulation walks: the robot's walking parameters, the footsteps and their reference."""

from __future__ import annotations

from collections.abc import Iterable

from ..body import fitted_walk
from ..body.robots import RobotDescription, robot_description
from ..com.pipeline import default_steps, plan_from_steps
from ..params import WalkingParameters
from ..steps.footsteps import FootstepPlan, standing_feet
from ..steps.reference import ZmpReference, zmp_reference


def robot_walking_parameters(params: WalkingParameters | None, robot: str | RobotDescription,
                             given: Iterable[str] = ()) -> WalkingParameters:
    """``params`` fitted to the robot (:func:`mpcwalk.body.fitted_walk.robot_walking_parameters`).

    Args:
        params: Walking parameters (the seed's defaults if None).
        robot: Robot name or description.
        given: Fields the user set, which keep their value.
    """
    description = robot_description(robot) if isinstance(robot, str) else robot
    return fitted_walk.robot_walking_parameters(description, params, given)


def default_plan(params: WalkingParameters) -> FootstepPlan:
    """The default walk (:func:`mpcwalk.com.pipeline.default_steps`) with these parameters."""
    return plan_from_steps(default_steps(params.feet_spacing), params)


def standing_plan(params: WalkingParameters) -> FootstepPlan:
    """No step: both feet stay side by side around the origin (stand still)."""
    left, right = standing_feet(feet_spacing=params.feet_spacing)
    return FootstepPlan(left, right, (left,))


def simulation_reference(plan: FootstepPlan | None, params: WalkingParameters | None,
                         robot: str = "hrp2like") -> ZmpReference:
    """The ZMP reference :func:`~mpcwalk.sim.loop.simulate` walks for these arguments."""
    params = robot_walking_parameters(params, robot)
    return zmp_reference(plan if plan is not None else default_plan(params), params)
