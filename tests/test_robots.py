"""Robot descriptions and models: every available robot loads and stands in half-sitting."""

from __future__ import annotations

import importlib.metadata
import subprocess
import sys
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import numpy as np
import pinocchio as pin  # noqa: E402
import pytest

from mpcwalk.body import robots
from mpcwalk.body.placo_urdf import placo_urdf
from mpcwalk.errors import FrameNotFound, MissingDependency, ParameterError, RobotNotFound

REPOSITORY = Path(__file__).resolve().parent.parent
HRP2LIKE = REPOSITORY / "robots" / "hrp2like"

#: Expected total masses [kg] (published or upstream figures).
MASS_RANGES = {"hrp2like": (55.0, 61.0), "talos": (88.0, 100.0), "g1": (30.0, 40.0)}

AVAILABLE = robots.available_robots()


@pytest.fixture(scope="module")
def loaded() -> dict:
    result = {}
    for name in AVAILABLE:
        description = robots.robot_description(name)
        model = robots.load_model(description)
        result[name] = (description, model)
    return result


def urdf_mass(path: Path) -> float:
    """Sum of the link masses read from the URDF XML (independent of pinocchio)."""
    root = ElementTree.parse(path).getroot()
    return sum(float(mass.get("value")) for mass in root.findall("link/inertial/mass"))


def test_hrp2like_is_always_available():
    assert "hrp2like" in AVAILABLE


@pytest.mark.parametrize("name", AVAILABLE)
def test_mass_matches_urdf(loaded, name):
    description, model = loaded[name]
    mass = sum(inertia.mass for inertia in model.inertias)
    assert mass == pytest.approx(urdf_mass(description.urdf_path), rel=1e-9)
    low, high = MASS_RANGES.get(name, (1.0, 500.0))
    assert low <= mass <= high


@pytest.mark.parametrize("name", AVAILABLE)
def test_frames_and_joints_exist(loaded, name):
    description, model = loaded[name]
    robots.check_frames(model, description.frames.values())
    for side in ("left", "right"):
        joints = description.leg_joints(side)
        assert len(joints) == 6
        for joint in joints:
            robots.joint_q_index(model, joint)
    assert model.names[1] == robots.ROOT_JOINT
    assert model.joints[1].nq == 7


@pytest.mark.parametrize("name", AVAILABLE)
def test_sole_offset_matches_model(loaded, name):
    description, model = loaded[name]
    data = model.createData()
    q = robots.half_sitting_configuration(description, model)
    pin.framesForwardKinematics(model, data, q)
    for side in ("left", "right"):
        ankle = data.oMf[model.getFrameId(description.ankle_frame(side))]
        sole = data.oMf[model.getFrameId(description.foot_frame(side))]
        relative = ankle.inverse() * sole
        np.testing.assert_allclose(relative.translation, description.sole_offset(side), atol=1e-9)
        np.testing.assert_allclose(relative.rotation, np.eye(3), atol=1e-9)


@pytest.mark.parametrize("name", AVAILABLE)
def test_half_sitting_soles_flat_on_ground(loaded, name):
    description, model = loaded[name]
    data = model.createData()
    q = robots.half_sitting_configuration(description, model)
    assert q.shape == (model.nq,)
    pin.framesForwardKinematics(model, data, q)
    tolerance = 1e-9 if name == "hrp2like" else 1e-3
    left = data.oMf[model.getFrameId(description.left_foot_frame)]
    right = data.oMf[model.getFrameId(description.right_foot_frame)]
    for sole in (left, right):
        assert abs(sole.translation[2]) < tolerance
        # level and pointing forward: the rotation is the identity
        assert np.linalg.norm(pin.log3(sole.rotation)) < (1e-9 if name == "hrp2like" else 5e-3)
    np.testing.assert_allclose(0.5 * (left.translation + right.translation), 0.0, atol=1e-9)
    spacing = left.translation[1] - right.translation[1]
    assert spacing == pytest.approx(description.feet_spacing, abs=1e-3)
    assert abs(left.translation[0] - right.translation[0]) < tolerance
    # the CoM projects inside the support polygon
    com = pin.centerOfMass(model, data, q)
    assert abs(com[0]) < description.foot_length / 2
    assert abs(com[1]) < spacing / 2


def test_hrp2like_figures(loaded):
    description, model = loaded["hrp2like"]
    data = model.createData()
    q = robots.half_sitting_configuration(description, model)
    com = pin.centerOfMass(model, data, q)
    assert com[2] == pytest.approx(0.81, abs=0.02)
    assert sum(inertia.mass for inertia in model.inertias) == pytest.approx(58.0, abs=3.0)
    # leg dimensions from the joint placements
    placement = {model.names[j]: model.jointPlacements[j] for j in range(model.njoints)}
    np.testing.assert_allclose(placement["left_hip_yaw"].translation, [0.0, 0.06, 0.0])
    np.testing.assert_allclose(placement["right_hip_yaw"].translation, [0.0, -0.06, 0.0])
    np.testing.assert_allclose(placement["left_knee"].translation, [0.0, 0.035, -0.30])
    np.testing.assert_allclose(placement["left_ankle_pitch"].translation, [0.0, 0.0, -0.30])
    for joint in ("left_hip_roll", "left_hip_pitch", "left_ankle_roll"):
        np.testing.assert_allclose(placement[joint].translation, 0.0)  # axes intersect
    np.testing.assert_allclose(description.sole_offset("left"), [0.0, 0.0, -0.105])
    geometry = description.leg_geometry("left")
    assert (geometry.thigh_length, geometry.shank_length) == (0.30, 0.30)
    assert geometry.ankle_height == pytest.approx(0.105)
    # the waist of HRP-2 is 0.6487 m high in half-sitting
    assert q[2] == pytest.approx(0.6487, abs=1e-3)
    assert model.nv - 6 == 30


def test_hrp2like_inertias_are_physical(loaded):
    _, model = loaded["hrp2like"]
    for inertia in model.inertias[1:]:
        if inertia.mass == 0.0:
            continue
        assert inertia.mass > 0.0
        principal = np.linalg.eigvalsh(inertia.inertia)
        assert np.all(principal > 0.0)
        a, b, c = principal
        assert a + b >= c - 1e-12 and a + c >= b - 1e-12 and b + c >= a - 1e-12


def test_hrp2like_limits(loaded):
    description, model = loaded["hrp2like"]
    lower, upper = model.lowerPositionLimit[7:], model.upperPositionLimit[7:]
    assert np.all(lower < upper)
    assert np.all(model.velocityLimit[6:] > 0.0)
    assert np.all(model.effortLimit[6:] > 0.0)
    q = robots.half_sitting_configuration(description, model)
    assert np.all(lower <= q[7:]) and np.all(q[7:] <= upper)
    # mirrored sides
    for joint in ("hip_roll", "hip_yaw", "ankle_roll", "shoulder_roll"):
        left = robots.joint_q_index(model, f"left_{joint}")
        right = robots.joint_q_index(model, f"right_{joint}")
        assert model.lowerPositionLimit[left] == pytest.approx(-model.upperPositionLimit[right])


def test_hrp2like_urdf_is_regenerated_identically(tmp_path):
    output = tmp_path / "hrp2like.urdf"
    subprocess.run([sys.executable, str(HRP2LIKE / "generate.py"), "--output", str(output)],
                   check=True, capture_output=True)
    assert output.read_bytes() == (HRP2LIKE / "hrp2like.urdf").read_bytes()


@pytest.mark.parametrize("name", ["hrp2like", "talos", "g1"])
def test_robot_folders_are_documented(name):
    folder = REPOSITORY / "robots" / name
    assert (folder / "robot.toml").is_file()
    assert (folder / "README.md").is_file()
    if name == "hrp2like":
        assert "BSD 2-Clause" in (folder / "LICENSE").read_text()


def test_unknown_robot():
    with pytest.raises(RobotNotFound, match="known robots: .*hrp2like"):
        robots.robot_description("asimo")


def test_unknown_frame(loaded):
    _, model = loaded["hrp2like"]
    with pytest.raises(FrameNotFound) as error:
        robots.check_frames(model, ["left_foot", "left_toe"])
    assert error.value.frame == "left_toe"
    assert "left_foot" in error.value.available
    assert isinstance(error.value, ValueError)


def test_unknown_joint_and_out_of_limits_posture(loaded):
    description, model = loaded["hrp2like"]
    with pytest.raises(ParameterError, match="left_knee"):
        robots.half_sitting_configuration(description, model, posture={"left_knee": 3.0})
    with pytest.raises(ParameterError, match="knees"):
        robots.half_sitting_configuration(description, model, posture={"knees": 0.5})


def test_missing_package(monkeypatch):
    def missing(name):
        raise importlib.metadata.PackageNotFoundError(name)

    monkeypatch.setattr(robots.importlib.metadata, "distribution", missing)
    with pytest.raises(MissingDependency) as error:
        robots.robot_description("talos")
    assert error.value.package == "example-robot-data"
    assert error.value.extra == "robots"
    assert robots.available_robots() == ["hrp2like"]


def test_extra_robot_folder(tmp_path, monkeypatch):
    folder = tmp_path / "mybot"
    folder.mkdir()
    text = (HRP2LIKE / "robot.toml").read_text().replace(
        'urdf = "hrp2like.urdf"', f'urdf = "{(HRP2LIKE / "hrp2like.urdf").as_posix()}"')
    (folder / "robot.toml").write_text(text.replace('name = "hrp2like"', 'name = "mybot"'))
    monkeypatch.setenv(robots.ROBOTS_PATH_ENV, str(tmp_path))
    assert "mybot" in robots.available_robots()
    assert robots.robot_description("mybot").name == "mybot"


def test_malformed_description(tmp_path, monkeypatch):
    folder = tmp_path / "broken"
    folder.mkdir()
    (folder / "robot.toml").write_text('name = "broken"\n[model]\nurdf = "x.urdf"\n')
    monkeypatch.setenv(robots.ROBOTS_PATH_ENV, str(tmp_path))
    with pytest.raises((ParameterError, RobotNotFound)):
        robots.robot_description("broken")


def test_no_leg_geometry_for_external_robots(loaded):
    for name, (description, _) in loaded.items():
        if name != "hrp2like":
            with pytest.raises(ParameterError, match="leg_geometry"):
                description.leg_geometry("left")


@pytest.mark.parametrize("name", AVAILABLE)
def test_placo_loads_the_model(loaded, name):
    import placo
    description, model = loaded[name]
    robot = placo.HumanoidRobot("", placo.Flags.ignore_collisions, placo_urdf(description))
    assert robot.model.nq == model.nq
    q = robots.half_sitting_configuration(description, model)
    robot.state.q = q
    robot.update_kinematics()
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    expected = data.oMf[model.getFrameId(description.left_foot_frame)].homogeneous
    np.testing.assert_allclose(robot.get_T_world_left(), expected, atol=1e-9)
    trunk = data.oMf[model.getFrameId(description.trunk_frame)].homogeneous
    np.testing.assert_allclose(robot.get_T_world_trunk(), trunk, atol=1e-9)
