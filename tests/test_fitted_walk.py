"""Walks fitted to the robot: parameters from robot.toml, the leg check before the IK, the summary."""

from __future__ import annotations

import json
import tomllib

import numpy as np
import pinocchio as pin
import pytest

from mpcwalk.body.fitted_walk import robot_feasibility_limits, robot_walking_parameters
from mpcwalk.body.reach import LegReachError, check_leg_kinematics
from mpcwalk.body.robots import half_sitting_configuration, load_model, robot_description
from mpcwalk.body.walk_table import RobotWalkSettings
from mpcwalk.cli import main
from mpcwalk.com.pipeline import DEFAULT_STEPS, default_steps, generate, plan_from_steps, straight_steps
from mpcwalk.errors import ParameterError
from mpcwalk.params import WalkingParameters
from mpcwalk.steps.reference import zmp_reference

ROBOTS = ("hrp2like", "talos", "g1")


@pytest.mark.parametrize("name", ROBOTS)
def test_walk_parameters_and_limits_come_from_the_robot_toml(name):
    description = robot_description(name)
    with open(description.folder / "robot.toml", "rb") as stream:
        data = tomllib.load(stream)  # read independently of mpcwalk's parser
    feet, walk = data["feet"], data["walk"]
    params = robot_walking_parameters(description, WalkingParameters(single_support_time=0.7))
    model = load_model(description)
    com = pin.centerOfMass(model, model.createData(), half_sitting_configuration(description, model))
    assert params.single_support_time == 0.7  # the timing is the caller's
    assert (params.feet_spacing, params.foot_length, params.foot_width) == (
        feet["spacing"], feet["length"], feet["width"])
    assert params.step_height == walk["step_height"]
    assert params.com_height == pytest.approx(com[2], abs=1e-12) and com[2] > 0.5
    limits = robot_feasibility_limits(description)
    for key in ("max_forward", "max_backward", "min_width", "max_width", "max_rotation"):
        assert getattr(limits, key) == walk[key], key
    assert description.walk.arm_swing_gain == walk["arm_swing_gain"]
    # What the user gives is kept.
    mine = robot_walking_parameters(description, WalkingParameters(com_height=0.6, step_height=0.03),
                                    given=["com_height", "step_height"])
    assert (mine.com_height, mine.step_height) == (0.6, 0.03)
    assert mine.feet_spacing == feet["spacing"]


def test_walk_table_rejects_bad_keys_and_values():
    from mpcwalk.body.walk_table import read_walk_table

    assert read_walk_table("x", None) == RobotWalkSettings()
    with pytest.raises(ParameterError, match="step_hieght"):
        read_walk_table("x", {"step_hieght": 0.1})
    with pytest.raises(ParameterError, match="robots/x/robot.toml"):
        read_walk_table("x", {"max_forward": -0.1})
    with pytest.raises(ParameterError):
        robot_walking_parameters(robot_description("hrp2like"), given=["spacing"])


def test_default_and_straight_steps_scale_with_the_feet_spacing():
    assert default_steps(0.19) == DEFAULT_STEPS
    plan = plan_from_steps(default_steps(0.237), WalkingParameters(feet_spacing=0.237))
    np.testing.assert_allclose(plan.left_start.position, [0.0, 0.1185])
    np.testing.assert_allclose(plan.right_start.position, [0.0, -0.1185])
    for step, previous in zip(plan.supports[1:], plan.supports, strict=False):
        _, dy, _ = step.in_frame_of(previous)
        assert abs(dy) == pytest.approx(0.237)
    straight = plan_from_steps(straight_steps(7, 0.2, 0.17))
    assert straight.step_count == 15
    assert straight.supports[-1].x == pytest.approx(2.8)  # 14 steps of 0.2 m; feet together
    left, right = straight.final_feet()
    np.testing.assert_allclose(left.position - right.position, [0.0, 0.17], atol=1e-12)


def _walk(name, **changes):
    description = robot_description(name)
    params = robot_walking_parameters(description)
    params = WalkingParameters(**{**params.__dict__, **changes})
    plan = plan_from_steps(default_steps(params.feet_spacing), params)
    return description, params, generate(zmp_reference(plan, params), params)


@pytest.mark.parametrize("name", ROBOTS)
def test_fitted_default_walks_pass_the_leg_check(name):
    description, _, trajectory = _walk(name)
    margins = check_leg_kinematics(description, load_model(description), trajectory)
    assert set(margins) == {"left", "right"} and min(margins.values()) > 0.05


@pytest.mark.parametrize(("name", "changes", "words"), [
    ("g1", {"step_height": 0.12}, ("ankle_pitch_joint", "past its limits", "--step-height")),
    ("hrp2like", {"com_height": 0.9}, ("out of reach", "t = 0.000 s")),
])
def test_legs_that_cannot_make_the_walk_are_caught_before_the_ik(name, changes, words, monkeypatch):
    from mpcwalk.body.wholebody import WholeBodyGenerator

    description, params, trajectory = _walk(name, **changes)
    with pytest.raises(LegReachError) as info:
        check_leg_kinematics(description, load_model(description), trajectory)
    for word in words:
        assert word in str(info.value), str(info.value)
    assert info.value.robot == name and isinstance(info.value, ValueError)

    def no_ik(*args, **kwargs):
        raise AssertionError("the IK ran")

    # The library refuses it too, in WholeBodyGenerator.solve before its first IK solve.
    with pytest.raises(LegReachError):
        WholeBodyGenerator(description).solve(trajectory)
    monkeypatch.setattr(WholeBodyGenerator, "solve", no_ik)
    flags = ["--step-height", "0.12"] if name == "g1" else ["--com-height", "0.9"]
    assert main(["walk", "--whole-body", "--robot", name, *flags]) == 2


@pytest.mark.parametrize("name", ROBOTS)
def test_fitted_default_walk_meets_the_targets(name, tmp_path, capsys):
    """Second-stage multibody ZMP error <= 1 cm on both axes, the robot's arm swing lowers peak
    |L_z|, and the joint speed fraction of the summary agrees with the saved q."""
    out, summary_path = tmp_path / "walk.npz", tmp_path / "summary.json"
    assert main(["walk", "--whole-body", "--two-stage", "--arm-swing", "--robot", name,
                 "--out", str(out), "--summary-json", str(summary_path)]) == 0
    summary = json.loads(summary_path.read_text())
    description = robot_description(name)
    assert summary["walk_parameters"]["feet_spacing"] == description.feet_spacing
    assert summary["walk_parameters"]["step_height"] == description.walk.step_height
    after = summary["zmp_multibody_error_max"]["after"]
    assert max(after) <= 0.01, after
    lz = summary["angular_momentum_z_peak"]
    assert lz["arm_swing_gain"] == description.walk.arm_swing_gain
    assert lz["with_arm_swing"] < lz["without_arm_swing"] and lz["lowered"]
    # Joint speeds, recomputed from the saved joint angles and the URDF limits.
    data = np.load(out)
    model = load_model(description)
    speed = np.abs(np.diff(data["q"][:, 7:], axis=0)) / 0.005
    fraction = (speed / model.velocityLimit[6:]).max()
    report = summary["joint_speed"]
    assert report["max_fraction_of_limit"] == pytest.approx(fraction, rel=1e-9)
    assert report["within_limits"] == (fraction <= 1.0)
    assert "fastest joint" in capsys.readouterr().out


def test_a_joint_faster_than_its_limit_is_a_warning():
    from mpcwalk.cli.wholebody import joint_speed_warning

    report = {"max_fraction_of_limit": 1.2, "joint": "left_knee", "speed_rad_s": 4.8,
              "limit_rad_s": 4.0, "time_s": 3.5, "within_limits": False}
    message = joint_speed_warning(report)
    assert "left_knee reaches 1.20 x its URDF velocity limit at t = 3.500 s" in message
    assert joint_speed_warning({**report, "max_fraction_of_limit": 0.97, "within_limits": True}) is None
