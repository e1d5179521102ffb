"""Robot models: descriptions in ``robots/<name>/robot.toml``, pinocchio models, half-sitting.

A robot folder holds a ``robot.toml`` (schema below), a ``README.md`` and a ``LICENSE``; its URDF
is either in the folder (``hrp2like``) or inside an installed Python distribution (``talos`` and
``g1`` from ``example-robot-data``, located with :mod:`importlib.metadata`, never by an absolute
path). Folders are searched, first match winning, in the directories of the environment
variable ``MPCWALK_ROBOTS_PATH`` (``os.pathsep``-separated; a user's own robots), then in the
installed package data ``mpcwalk/robots_data`` (a regular install: the wheel ships the
repository's ``robots/`` folder there), then in the repository's ``robots/`` folder next to the
``mpcwalk`` package (a source checkout or an editable install).

``robot.toml`` schema (lengths in [m], angles in [rad])::

    name = "hrp2like"
    description = "free text"
    [model]
    urdf = "hrp2like.urdf"            # relative to the folder, or to the distribution root
    package = "example-robot-data"    # optional: installed distribution holding the URDF
    extra = "robots"                  # optional: mpcwalk extra that installs it
    [frames]                          # role -> frame name in the URDF
    left_foot, right_foot             # sole frames (origin at the sole centre, z up); created
                                      # by load_model at sole_offset if the URDF lacks them
    left_ankle, right_ankle           # bodies the soles are fixed to
    trunk, left_hand, right_hand      # required
    head                              # optional
    [feet]
    length, width                     # sole rectangle
    spacing                           # distance between the sole centres when standing
    sole_offset = [x, y, z]           # left sole origin in the left ankle frame (right: -y)
    [legs]
    left = [6 joint names], right = [6 joint names]
    [leg_geometry]                    # optional: the closed-form leg IK applies
    hip_offset = [x, y, z]            # left hip centre in the waist frame
    knee_offset, thigh_length, shank_length
    [half_sitting]
    joint_name = angle                # joints not listed are at 0
    [walk]                            # optional: step height, step limits, arm swing
                                      # (mpcwalk.body.walk_table)

pinocchio is imported only by the functions that need it, and its absence raises
:class:`~mpcwalk.errors.MissingDependency` naming the ``wholebody`` extra.
"""

from __future__ import annotations

import importlib.metadata
import os
import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .. import optional as _optional
from ..errors import FrameNotFound, MissingDependency, ParameterError, RobotNotFound
from ..steps.footsteps import Side
from .leg_geometry import LegGeometry
from .walk_table import RobotWalkSettings, read_walk_table

#: Environment variable listing extra folders that hold robot folders.
ROBOTS_PATH_ENV = "MPCWALK_ROBOTS_PATH"

#: The repository's robot folder (found next to the package, as with an editable install).
REPOSITORY_ROBOTS = Path(__file__).resolve().parents[2] / "robots"

#: Where a wheel install keeps the same folders (package data ``mpcwalk/robots_data``).
INSTALLED_ROBOTS = Path(__file__).resolve().parents[1] / "robots_data"

#: Name of the free-flyer root joint of the models built by :func:`load_model`.
ROOT_JOINT = "root_joint"

#: Frame names placo's ``HumanoidRobot`` requires (see :func:`placo_urdf`).
PLACO_FRAMES = ("left_foot", "right_foot", "trunk")


@dataclass(frozen=True)
class RobotDescription:
    """What mpcwalk needs to know about a robot, read from its ``robot.toml``.

    Attributes:
        name: Robot name (its folder name).
        urdf_path: Absolute path of the URDF file.
        folder: Folder holding ``robot.toml``.
        left_foot_frame: Frame of the left sole centre (z up).
        right_foot_frame: Frame of the right sole centre (z up).
        left_ankle_frame: Body frame the left sole is fixed to.
        right_ankle_frame: Body frame the right sole is fixed to.
        trunk_frame: Torso body frame.
        left_hand_frame: Left hand frame.
        right_hand_frame: Right hand frame.
        head_frame: Head frame, or None.
        foot_length: Sole length along the foot x axis [m].
        foot_width: Sole width along the foot y axis [m].
        feet_spacing: Distance between the two sole centres when standing [m].
        sole_offset_in_ankle: Left sole origin in the left ankle frame [m] (right: y mirrored).
        left_leg_joints: Left leg joint names, hip to ankle.
        right_leg_joints: Right leg joint names, hip to ankle.
        half_sitting: Joint name -> angle [rad] of the half-sitting posture (others at 0).
        left_leg_geometry: Left leg dimensions for the closed-form IK, or None.
        summary: Free-text description.
        walk: The ``[walk]`` table: step height, step limits, arm swing.
    """

    name: str
    urdf_path: Path
    folder: Path
    left_foot_frame: str
    right_foot_frame: str
    left_ankle_frame: str
    right_ankle_frame: str
    trunk_frame: str
    left_hand_frame: str
    right_hand_frame: str
    head_frame: str | None
    foot_length: float
    foot_width: float
    feet_spacing: float
    sole_offset_in_ankle: tuple[float, float, float]
    left_leg_joints: tuple[str, ...]
    right_leg_joints: tuple[str, ...]
    half_sitting: dict[str, float] = field(default_factory=dict)
    left_leg_geometry: LegGeometry | None = None
    summary: str = ""
    walk: RobotWalkSettings = field(default_factory=RobotWalkSettings)

    @property
    def frames(self) -> dict[str, str]:
        """Role -> frame name (``left_foot``, ``right_foot``, ``trunk``, ... ``head``)."""
        frames = {
            "left_foot": self.left_foot_frame, "right_foot": self.right_foot_frame,
            "left_ankle": self.left_ankle_frame, "right_ankle": self.right_ankle_frame,
            "trunk": self.trunk_frame, "left_hand": self.left_hand_frame,
            "right_hand": self.right_hand_frame,
        }
        if self.head_frame is not None:
            frames["head"] = self.head_frame
        return frames

    def foot_frame(self, side: Side | str) -> str:
        """Sole frame of a side."""
        return self.left_foot_frame if Side(side) is Side.LEFT else self.right_foot_frame

    def ankle_frame(self, side: Side | str) -> str:
        """Ankle body frame of a side."""
        return self.left_ankle_frame if Side(side) is Side.LEFT else self.right_ankle_frame

    def leg_joints(self, side: Side | str) -> tuple[str, ...]:
        """Leg joint names of a side, hip to ankle."""
        return self.left_leg_joints if Side(side) is Side.LEFT else self.right_leg_joints

    def sole_offset(self, side: Side | str) -> np.ndarray:
        """Sole origin in the ankle frame of a side [m]."""
        offset = np.array(self.sole_offset_in_ankle, dtype=float)
        offset[1] *= Side(side).sign
        return offset

    def leg_geometry(self, side: Side | str) -> LegGeometry:
        """Leg dimensions of a side for :func:`mpcwalk.body.leg_ik.leg_inverse_kinematics`.

        Raises:
            ParameterError: If the robot has no ``[leg_geometry]`` (closed form not applicable).
        """
        if self.left_leg_geometry is None:
            raise ParameterError("leg_geometry", None, f"robot {self.name!r} has no "
                                 "[leg_geometry] table: the closed-form leg IK does not apply")
        return self.left_leg_geometry if Side(side) is Side.LEFT else \
            self.left_leg_geometry.mirrored()


def _search_folders() -> list[Path]:
    folders = [Path(p) for p in os.environ.get(ROBOTS_PATH_ENV, "").split(os.pathsep) if p]
    return [*folders, INSTALLED_ROBOTS, REPOSITORY_ROBOTS]


def _robot_folders() -> dict[str, Path]:
    found: dict[str, Path] = {}
    for folder in _search_folders():
        if not folder.is_dir():
            continue
        for child in sorted(folder.iterdir()):
            if (child / "robot.toml").is_file():
                found.setdefault(child.name, child)
    return found


def _locate_urdf(name: str, model: Mapping[str, Any], folder: Path) -> Path:
    urdf = model.get("urdf")
    if not isinstance(urdf, str):
        raise ParameterError(f"robots/{name}/robot.toml [model] urdf", urdf, "a path string")
    package = model.get("package")
    if package is None:
        path = folder / urdf
    else:
        try:
            distribution = importlib.metadata.distribution(package)
        except importlib.metadata.PackageNotFoundError as error:
            raise MissingDependency(package, model.get("extra", "robots")) from error
        path = Path(str(distribution.locate_file(urdf)))
    if not path.is_file():
        raise RobotNotFound(f"robot {name!r}: URDF file {path} does not exist")
    return path


def _floats(name: str, key: str, value: Any, count: int) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in value)
    except TypeError as error:
        raise ParameterError(f"robots/{name}/robot.toml {key}", value,
                             f"a list of {count} numbers") from error
    if len(values) != count:
        raise ParameterError(f"robots/{name}/robot.toml {key}", value, f"{count} numbers")
    return values


def _parse(name: str, folder: Path) -> RobotDescription:
    with open(folder / "robot.toml", "rb") as stream:
        data = tomllib.load(stream)
    try:
        model, frames, feet, legs = data["model"], data["frames"], data["feet"], data["legs"]
        urdf_path = _locate_urdf(name, model, folder)
        geometry = data.get("leg_geometry")
        sole_offset = _floats(name, "[feet] sole_offset", feet["sole_offset"], 3)
        left_leg_geometry = None
        if geometry is not None:
            left_leg_geometry = LegGeometry(
                hip_offset_in_waist=_floats(name, "[leg_geometry] hip_offset",
                                            geometry["hip_offset"], 3),
                knee_offset=float(geometry.get("knee_offset", 0.0)),
                thigh_length=float(geometry["thigh_length"]),
                shank_length=float(geometry["shank_length"]),
                sole_offset_in_ankle=sole_offset,
            )
        description = RobotDescription(
            name=data.get("name", name),
            urdf_path=urdf_path,
            folder=folder,
            left_foot_frame=frames["left_foot"],
            right_foot_frame=frames["right_foot"],
            left_ankle_frame=frames["left_ankle"],
            right_ankle_frame=frames["right_ankle"],
            trunk_frame=frames["trunk"],
            left_hand_frame=frames["left_hand"],
            right_hand_frame=frames["right_hand"],
            head_frame=frames.get("head"),
            foot_length=float(feet["length"]),
            foot_width=float(feet["width"]),
            feet_spacing=float(feet["spacing"]),
            sole_offset_in_ankle=sole_offset,  # type: ignore[arg-type]
            left_leg_joints=tuple(legs["left"]),
            right_leg_joints=tuple(legs["right"]),
            half_sitting={str(k): float(v) for k, v in data.get("half_sitting", {}).items()},
            left_leg_geometry=left_leg_geometry,
            summary=data.get("description", ""),
            walk=read_walk_table(name, data.get("walk")),
        )
    except KeyError as error:
        raise ParameterError(f"robots/{name}/robot.toml", f"missing key {error.args[0]!r}",
                             "see the schema in mpcwalk/robots.py") from error
    for key in ("foot_length", "foot_width", "feet_spacing"):
        if getattr(description, key) <= 0.0:
            raise ParameterError(key, getattr(description, key), "must be > 0 m")
    return description


def available_robots() -> list[str]:
    """Names of the robots whose description and model files are present, sorted."""
    names = []
    for name, folder in _robot_folders().items():
        try:
            _parse(name, folder)
        except (RobotNotFound, MissingDependency):
            continue
        names.append(name)
    return sorted(names)


def robot_description(name: str) -> RobotDescription:
    """Description of a robot, read from ``robots/<name>/robot.toml``.

    Args:
        name: Robot name: ``hrp2like``, ``talos``, ``g1`` or a folder of ``MPCWALK_ROBOTS_PATH``.

    Raises:
        RobotNotFound: If no folder has that name or the URDF file is missing.
        MissingDependency: If the URDF is in a distribution that is not installed
            (``example-robot-data``: ``pip install 'mpcwalk[robots]'``).
        ParameterError: If ``robot.toml`` misses a key or has a bad value.
    """
    folders = _robot_folders()
    if name not in folders:
        known = ", ".join(sorted(folders)) or "none"
        searched = ", ".join(str(folder) for folder in _search_folders() if folder.is_dir()) or "none"
        raise RobotNotFound(f"unknown robot {name!r}; known robots: {known} (folders searched: "
                            f"{searched}; add yours with {ROBOTS_PATH_ENV})")
    return _parse(name, folders[name])


def check_frames(model: Any, names: Iterable[str]) -> None:
    """Check that every frame exists in a pinocchio model.

    Raises:
        FrameNotFound: For the first missing frame, listing the frames the model has.
    """
    for name in names:
        if not model.existFrame(name):
            raise FrameNotFound(name, [frame.name for frame in model.frames])


def load_model(description: RobotDescription) -> Any:
    """Pinocchio model with a free-flyer root joint; no mesh is read.

    Sole frames named in ``[frames]`` but missing from the URDF are added as operational frames
    on the ankle body, at :meth:`RobotDescription.sole_offset` with the ankle's axes.

    Returns:
        The :class:`pinocchio.Model`.

    Raises:
        MissingDependency: If pinocchio is not installed.
        FrameNotFound: If a frame of ``[frames]`` is missing.
    """
    pin = _optional.pinocchio()
    model = pin.buildModelFromUrdf(str(description.urdf_path), pin.JointModelFreeFlyer())
    for side in Side:
        sole = description.foot_frame(side)
        if model.existFrame(sole):
            continue
        ankle = description.ankle_frame(side)
        check_frames(model, [ankle])
        ankle_id = model.getFrameId(ankle)
        parent = model.frames[ankle_id]
        placement = parent.placement * pin.SE3(np.eye(3), description.sole_offset(side))
        model.addFrame(pin.Frame(sole, parent.parentJoint, ankle_id, placement,
                                 pin.FrameType.OP_FRAME))
    check_frames(model, description.frames.values())
    return model


def joint_q_index(model: Any, joint_name: str) -> int:
    """Index in ``q`` of a one-dimensional joint.

    Raises:
        ParameterError: If the model has no such joint or it is not one-dimensional.
    """
    joint_id = model.getJointId(joint_name)
    if joint_id >= model.njoints:
        raise ParameterError("joint", joint_name, "a joint of the model: " +
                             ", ".join(list(model.names)[2:]))
    joint = model.joints[joint_id]
    if joint.nq != 1:
        raise ParameterError("joint", joint_name, "a one-dimensional (revolute) joint")
    return int(joint.idx_q)


def half_sitting_configuration(
    description: RobotDescription, model: Any, posture: Mapping[str, float] | None = None
) -> np.ndarray:
    """Half-sitting configuration with both soles flat on the ground, feet centred.

    The joints take the angles of ``description.half_sitting`` (updated by ``posture``); the
    floating base is then placed so that the mean of the two sole frames is the world origin
    with identity orientation: for a symmetric posture both soles lie flat on ``z = 0``, their
    midpoint at ``x = y = 0``, toes along ``+x``.

    Args:
        description: Robot description.
        model: Model from :func:`load_model`.
        posture: Joint name -> angle [rad] overriding the half-sitting angles.

    Returns:
        ``(nq,)`` configuration (base position, quaternion x y z w, joint angles).

    Raises:
        ParameterError: If a joint is unknown or an angle is outside the joint limits.
    """
    pin = _optional.pinocchio()
    q = pin.neutral(model)
    angles = dict(description.half_sitting)
    angles.update(posture or {})
    for name, angle in angles.items():
        index = joint_q_index(model, name)
        lower, upper = model.lowerPositionLimit[index], model.upperPositionLimit[index]
        if not lower - 1e-9 <= angle <= upper + 1e-9:
            raise ParameterError(name, angle, f"a joint angle within [{lower:.4f}, {upper:.4f}] "
                                 "rad")
        q[index] = angle
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)  # base at the origin: placements in base frame
    left = data.oMf[model.getFrameId(description.left_foot_frame)]
    right = data.oMf[model.getFrameId(description.right_foot_frame)]
    mean_rotation = left.rotation @ pin.exp3(0.5 * pin.log3(left.rotation.T @ right.rotation))
    mean_position = 0.5 * (left.translation + right.translation)
    base = pin.SE3(mean_rotation, mean_position).inverse()
    q[:3] = base.translation
    q[3:7] = pin.Quaternion(base.rotation).normalized().coeffs()
    return q
