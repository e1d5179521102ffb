"""A robot's kinematic region for the velocity walk, read from its ``robot.toml``."""

from __future__ import annotations

from ..com.velocity.params import KinematicRegion
from .robots import robot_description


def robot_kinematic_region(name: str) -> KinematicRegion:
    """The ``[kinematic_region]`` table of robot ``name`` (the default region if it has none).

    Raises:
        RobotNotFound: If the robot is unknown.
        ParameterError: If the table is malformed.
    """
    return KinematicRegion.from_toml(robot_description(name).folder / "robot.toml")
