"""Closed-form leg IK checked against pinocchio's forward kinematics of hrp2like."""

from __future__ import annotations

import numpy as np
import pinocchio as pin  # noqa: E402
import pytest

from mpcwalk.body import robots
from mpcwalk.body.leg_ik import (
    LegGeometry,
    LegPoseUnreachable,
    leg_inverse_kinematics,
    whole_legs_ik,
)
from mpcwalk.errors import MpcwalkError


def random_base(rng) -> pin.SE3:
    rotation = pin.exp3(rng.uniform(-0.6, 0.6, 3))
    return pin.SE3(rotation, rng.uniform(-0.5, 0.5, 3) + [0.0, 0.0, 0.7])


def random_leg_angles(rng, model, joints, geometry) -> np.ndarray:
    """Angles within the limits, knee bent > 0.1 rad, hip above the ankle (IK's branch)."""
    index = [robots.joint_q_index(model, name) for name in joints]
    lower, upper = model.lowerPositionLimit[index], model.upperPositionLimit[index]
    a, b = geometry.thigh_length, geometry.shank_length
    while True:
        angles = rng.uniform(lower, upper)
        knee, ankle_pitch = angles[3], angles[4]
        if knee < 0.1:
            continue
        if a * np.cos(knee + ankle_pitch) + b * np.cos(ankle_pitch) < 0.05:
            continue
        return angles


def set_leg(model, q, joints, angles) -> None:
    for name, angle in zip(joints, angles, strict=True):
        q[robots.joint_q_index(model, name)] = angle


@pytest.mark.parametrize("side", ["left", "right"])
def test_ik_inverts_pinocchio_forward_kinematics(hrp2like, side):
    description, model, data = hrp2like
    geometry = description.leg_geometry(side)
    joints = description.leg_joints(side)
    sole_id = model.getFrameId(description.foot_frame(side))
    rng = np.random.default_rng(7 if side == "left" else 8)
    half_sitting = robots.half_sitting_configuration(description, model)
    for _ in range(300):
        base = random_base(rng)
        angles = random_leg_angles(rng, model, joints, geometry)
        q = half_sitting.copy()
        q[:3] = base.translation
        q[3:7] = pin.Quaternion(base.rotation).coeffs()
        set_leg(model, q, joints, angles)
        pin.framesForwardKinematics(model, data, q)
        sole = data.oMf[sole_id].copy()

        solution = leg_inverse_kinematics(base, sole, geometry, side)
        np.testing.assert_allclose(solution, angles, atol=1e-9)

        set_leg(model, q, joints, solution)
        pin.framesForwardKinematics(model, data, q)
        np.testing.assert_allclose(data.oMf[sole_id].homogeneous, sole.homogeneous, atol=1e-9)


def test_ik_accepts_matrices_and_half_sitting(hrp2like):
    description, model, data = hrp2like
    q = robots.half_sitting_configuration(description, model)
    pin.framesForwardKinematics(model, data, q)
    base = data.oMi[1].homogeneous
    sole = data.oMf[model.getFrameId("left_foot")].homogeneous
    angles = leg_inverse_kinematics(base, sole, description.leg_geometry("left"))
    expected = [description.half_sitting.get(name, 0.0) for name in description.leg_joints("left")]
    np.testing.assert_allclose(angles, expected, atol=1e-10)


def forward_kinematics(geometry: LegGeometry, angles) -> np.ndarray:
    """Sole pose in the waist frame, written from the chain definition (no pinocchio)."""
    q1, q2, q3, q4, q5, q6 = angles

    def rotation(axis, angle):
        return pin.exp3(np.array(axis, dtype=float) * angle)

    hip = rotation([0, 0, 1], q1) @ rotation([1, 0, 0], q2) @ rotation([0, 1, 0], q3)
    knee = np.array(geometry.hip_offset_in_waist) + hip @ [0.0, geometry.knee_offset,
                                                              -geometry.thigh_length]
    shank = hip @ rotation([0, 1, 0], q4)
    ankle = knee + shank @ [0.0, 0.0, -geometry.shank_length]
    foot = shank @ rotation([0, 1, 0], q5) @ rotation([1, 0, 0], q6)
    pose = np.eye(4)
    pose[:3, :3] = foot
    pose[:3, 3] = ankle + foot @ np.array(geometry.sole_offset_in_ankle)
    return pose


@pytest.mark.parametrize("knee_offset", [0.0, 0.035, -0.05])
def test_ik_on_other_geometries(knee_offset):
    # D = 0 is Kajita's robot; the other offsets check the seed's lateral-offset correction.
    geometry = LegGeometry((0.01, 0.08, -0.05), knee_offset, 0.35, 0.28, (0.02, 0.0, -0.09))
    rng = np.random.default_rng(3)
    count = 0
    while count < 200:
        angles = rng.uniform([-0.7, -0.5, -1.8, 0.1, -1.0, -0.5], [0.7, 0.5, 0.6, 2.3, 0.7, 0.5])
        if 0.35 * np.cos(angles[3] + angles[4]) + 0.28 * np.cos(angles[4]) < 0.05:
            continue
        count += 1
        target = forward_kinematics(geometry, angles)
        solution = leg_inverse_kinematics(np.eye(4), target, geometry)
        np.testing.assert_allclose(solution, angles, atol=1e-9)


def test_stretched_leg_is_reachable():
    geometry = LegGeometry((0.0, 0.06, 0.0), 0.035, 0.3, 0.3, (0.0, 0.0, -0.105))
    target = forward_kinematics(geometry, np.zeros(6))
    np.testing.assert_allclose(leg_inverse_kinematics(np.eye(4), target, geometry), 0.0,
                               atol=1e-7)


def test_unreachable_pose():
    geometry = LegGeometry((0.0, 0.06, 0.0), 0.035, 0.3, 0.3, (0.0, 0.0, -0.105))
    target = np.eye(4)
    target[:3, 3] = [0.0, 0.095, -0.80]  # ankle 0.695 m below the hip: beyond 0.6 m
    with pytest.raises(LegPoseUnreachable) as error:
        leg_inverse_kinematics(np.eye(4), target, geometry, "left")
    assert error.value.distance == pytest.approx(0.695)
    assert error.value.limit == pytest.approx(0.6)
    assert error.value.side == "left"
    assert isinstance(error.value, ValueError) and isinstance(error.value, MpcwalkError)
    assert "0.695" in str(error.value) and "0.600" in str(error.value)


def test_mirrored_geometry():
    left = LegGeometry((0.0, 0.06, 0.0), 0.035, 0.3, 0.3, (0.01, 0.02, -0.105))
    right = left.mirrored()
    assert right.hip_offset_in_waist == (0.0, -0.06, 0.0)
    assert right.knee_offset == -0.035
    assert right.sole_offset_in_ankle == (0.01, -0.02, -0.105)
    assert right.mirrored() == left


def test_whole_legs_ik(hrp2like):
    description, model, data = hrp2like
    base = pin.SE3(pin.rpy.rpyToMatrix(0.02, -0.05, 0.3), np.array([0.1, 0.05, 0.62]))
    yaw = pin.rpy.rpyToMatrix(0.0, 0.0, 0.3)
    left = pin.SE3(yaw, np.array([0.15, 0.13, 0.0]))
    right = pin.SE3(yaw, np.array([0.02, -0.04, 0.05]))
    q_upper = pin.neutral(model)
    arm = robots.joint_q_index(model, "left_elbow")
    q_upper[arm] = -1.0
    q = whole_legs_ik(model, description, base, left, right, q_upper)
    pin.framesForwardKinematics(model, data, q)
    np.testing.assert_allclose(data.oMf[model.getFrameId("left_foot")].homogeneous,
                               left.homogeneous, atol=1e-9)
    np.testing.assert_allclose(data.oMf[model.getFrameId("right_foot")].homogeneous,
                               right.homogeneous, atol=1e-9)
    np.testing.assert_allclose(data.oMi[1].homogeneous, base.homogeneous, atol=1e-12)
    assert q[arm] == -1.0
    # a mapping is applied over the half-sitting posture; None gives the half-sitting arms
    q = whole_legs_ik(model, description, base, left, right, {"left_elbow": -0.2})
    assert q[arm] == -0.2
    q = whole_legs_ik(model, description, base.homogeneous, left, right)
    assert q[arm] == description.half_sitting["left_elbow"]
