"""Joint servo gains of a robot, per joint group, from the ``[servo]`` table of its ``robot.toml``.

Schema (gains per group; the first group whose patterns match a joint name wins)::

    [[servo.group]]
    name = "legs"
    joints = ["left_hip_*", "left_knee", "right_*_pitch"]   # fnmatch patterns of joint names
    kp = 3000.0          # position gain [N m/rad]
    kv = 60.0            # velocity gain [N m s/rad]
    effort = 300.0       # optional: torque limit [N m] (default: the URDF's <limit effort>)
    armature = 0.0       # optional: rotor inertia added to the joint [kg m^2]

Every joint must be matched by some group (end the list with ``joints = ["*"]``).
"""

from __future__ import annotations

import fnmatch
import math
import tomllib
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..body.robots import RobotDescription
from ..errors import ParameterError


@dataclass(frozen=True)
class ServoGroup:
    """Gains of a group of joints.

    Attributes:
        name: Group name.
        joints: fnmatch patterns of the joint names in the group.
        kp: Position gain [N m/rad].
        kv: Velocity gain [N m s/rad].
        effort: Torque limit [N m], or None for the URDF's.
        armature: Rotor inertia added to each joint [kg m^2].
    """

    name: str
    joints: tuple[str, ...]
    kp: float
    kv: float
    effort: float | None = None
    armature: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "joints", tuple(self.joints))
        for key in ("kp", "kv", "armature"):
            value = getattr(self, key)
            if not math.isfinite(value) or value < 0.0:
                raise ParameterError(f"[servo] group {self.name!r} {key}", value, "a finite number >= 0")
        if self.kp <= 0.0:
            raise ParameterError(f"[servo] group {self.name!r} kp", self.kp, "> 0 N m/rad")
        if self.effort is not None and not self.effort > 0.0:
            raise ParameterError(f"[servo] group {self.name!r} effort", self.effort, "> 0 N m")

    def matches(self, joint: str) -> bool:
        """Whether a joint name matches one of the group's patterns."""
        return any(fnmatch.fnmatchcase(joint, pattern) for pattern in self.joints)


@dataclass(frozen=True)
class JointServos:
    """Per-joint servo gains, in the order of ``joint_names``.

    Attributes:
        joint_names: Joint names.
        kp: ``(n,)`` position gains [N m/rad].
        kv: ``(n,)`` velocity gains [N m s/rad].
        effort: ``(n,)`` torque limits [N m] (inf: none given).
        armature: ``(n,)`` rotor inertias [kg m^2].
        groups: Group name of every joint.
    """

    joint_names: tuple[str, ...]
    kp: np.ndarray
    kv: np.ndarray
    effort: np.ndarray
    armature: np.ndarray
    groups: tuple[str, ...]


def servo_groups(description: RobotDescription) -> tuple[ServoGroup, ...]:
    """The ``[servo]`` groups of a robot's ``robot.toml``.

    Raises:
        ParameterError: If the table is missing or malformed.
    """
    path = description.folder / "robot.toml"
    with open(path, "rb") as stream:
        data: dict[str, Any] = tomllib.load(stream)
    groups = data.get("servo", {}).get("group")
    if not groups:
        raise ParameterError(f"{path} [servo]", None, "[[servo.group]] tables (see mpcwalk/sim/servo.py)")
    try:
        return tuple(ServoGroup(name=str(g.get("name", f"group {i}")), joints=tuple(g["joints"]),
                                kp=float(g["kp"]), kv=float(g["kv"]),
                                effort=None if g.get("effort") is None else float(g["effort"]),
                                armature=float(g.get("armature", 0.0)))
                     for i, g in enumerate(groups))
    except KeyError as error:
        raise ParameterError(f"{path} [[servo.group]]", f"missing key {error.args[0]!r}",
                             "joints, kp and kv in every group") from error


def joint_servos(description: RobotDescription, joint_names: Sequence[str],
                 urdf_effort: Sequence[float]) -> JointServos:
    """Gains of every joint from the robot's servo groups.

    Args:
        description: Robot description.
        joint_names: Joint names, in the order wanted.
        urdf_effort: The URDF's torque limit of every joint [N m] (0 or less: none).

    Raises:
        ParameterError: If a joint matches no group.
    """
    groups = servo_groups(description)
    chosen = []
    for name in joint_names:
        group = next((g for g in groups if g.matches(name)), None)
        if group is None:
            raise ParameterError("joint", name, "a joint matched by a [[servo.group]] of "
                                 f"robots/{description.name}/robot.toml")
        chosen.append(group)
    effort = np.array([g.effort if g.effort is not None else (e if e > 0.0 else np.inf)
                       for g, e in zip(chosen, urdf_effort, strict=True)], dtype=float)
    return JointServos(tuple(joint_names), np.array([g.kp for g in chosen]),
                       np.array([g.kv for g in chosen]), effort,
                       np.array([g.armature for g in chosen]), tuple(g.name for g in chosen))
