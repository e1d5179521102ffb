"""Two-stage multibody ZMP correction: the correction itself, and the seed's acceptance walk.

Reference computations here are independent of the code under test: pinocchio's forward
kinematics for the feet and CoM, the floating-base wrench of RNEA (with the base placement taken
from ``q`` itself) for the ZMP, Kajita's closed-form leg IK for the leg joints.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin  # noqa: E402
import placo  # noqa: E402,F401
import pytest

from mpcwalk.body.fitted_walk import robot_feasibility_limits, robot_walking_parameters  # noqa: E402
from mpcwalk.body.leg_ik import whole_legs_ik  # noqa: E402
from mpcwalk.body.multibody import finite_difference_motion  # noqa: E402
from mpcwalk.body.reach import check_leg_kinematics  # noqa: E402
from mpcwalk.body.robots import robot_description  # noqa: E402
from mpcwalk.body.two_stage import (  # noqa: E402
    com_correction,
    corrected_trajectory,
    two_stage_correction,
)
from mpcwalk.body.wholebody import WholeBodyGenerator, WholeBodyParameters  # noqa: E402
from mpcwalk.com.cart_table import CartTable  # noqa: E402
from mpcwalk.com.pipeline import plan_from_steps, straight_steps  # noqa: E402
from mpcwalk.com.preview import PreviewController, compute_gains  # noqa: E402
from mpcwalk.params import WalkingParameters  # noqa: E402
from mpcwalk.steps.reference import zmp_reference  # noqa: E402

from .cases import straight_plan  # noqa: E402

#: The seed's walk: single support 0.78 s, double support 0.02 s (the defaults).
PARAMS = WalkingParameters(single_support_time=0.78, double_support_time=0.02)
GRAVITY = PARAMS.gravity


def seed_walk(params=PARAMS, steps=14):
    """A first half step, seven pairs of 0.2 m steps, the feet brought together."""
    reference = zmp_reference(straight_plan(steps, 0.2), params)
    return PreviewController(compute_gains(params.com_height)).run(reference)


def zmp_by_rnea(model, q, v, a):
    """ZMP from the floating-base wrench of RNEA; base placement read from q."""
    data = model.createData()
    saved = model.gravity.copy()
    model.gravity = pin.Motion(np.array([0.0, 0.0, -GRAVITY]), np.zeros(3))
    try:
        out = []
        for qk, vk, ak in zip(q, v, a):
            wrench = pin.Force(pin.rnea(model, data, qk, vk, ak)[:6].copy())
            world = pin.XYZQUATToSE3(qk[:7]).act(wrench)  # at the world origin
            out.append([-world.angular[1] / world.linear[2], world.angular[0] / world.linear[2]])
    finally:
        model.gravity = saved
    return np.array(out)


def tracking(model, description, q, trajectory, com_target):
    data = model.createData()
    frames = [model.getFrameId(description.foot_frame(s)) for s in ("left", "right")]
    foot = com = orientation = 0.0
    for k, qk in enumerate(q):
        pin.framesForwardKinematics(model, data, qk)
        for frame, row in zip(frames, (trajectory.left_foot[k], trajectory.right_foot[k])):
            placement = data.oMf[frame]
            foot = max(foot, np.linalg.norm(placement.translation - row[:3]))
            target = pin.rpy.rpyToMatrix(*row[3:6])
            orientation = max(orientation, np.linalg.norm(pin.log3(target.T @ placement.rotation)))
        com = max(com, np.linalg.norm(pin.centerOfMass(model, data, qk) - com_target[k]))
    return foot, orientation, com


def test_correction_is_a_cart_table_following_minus_the_error():
    params = PARAMS
    gains = compute_gains()
    count = 1200
    t = np.arange(count) * params.sampling_period
    error = np.column_stack([0.01 * np.sin(2.0 * t), 0.004 * np.sin(3.0 * t + 1.0)])
    error *= np.clip(t - 0.5, 0.0, 1.0)[:, None]  # starts at zero
    states = com_correction(gains, error)
    np.testing.assert_array_equal(states[0], np.zeros((3, 2)))  # from rest at the origin
    model = CartTable(params.sampling_period, params.com_height, params.gravity)
    a, b = model.state_matrix, model.input_matrix
    jerks = (states[1:, 2] - states[:-1, 2]) / params.sampling_period  # c'' is linear in u
    np.testing.assert_allclose(states[1:], a @ states[:-1] + b[None, :, None] * jerks[:, None],
                               atol=1e-12)
    zmp = states[:, 0] - params.zmp_to_com_ratio * states[:, 2]
    window = gains.preview_samples
    assert np.abs(zmp + error)[window:1000].max() < 2e-4  # the cart-table ZMP follows -e
    # Without a fade-in the controller, at rest, first moves its ZMP away from the future -e.
    faded = com_correction(gains, error, fade_in_samples=window)
    faded_zmp = faded[:, 0] - params.zmp_to_com_ratio * faded[:, 2]
    assert np.abs(faded_zmp + error)[window:1000].max() < 2e-4
    assert np.abs(faded_zmp + error)[:window].max() < 0.7 * np.abs(zmp + error)[:window].max()


def test_corrected_trajectory_adds_the_correction_linearly():
    trajectory = seed_walk(steps=2)
    states = np.zeros((trajectory.sample_count, 3, 2))
    states[:, 0, 0] = 0.01
    states[:, 2, 1] = np.linspace(0.0, 0.1, trajectory.sample_count)
    corrected = corrected_trajectory(trajectory, states)
    np.testing.assert_allclose(corrected.com_position[:, 0], trajectory.com_position[:, 0] + 0.01)
    np.testing.assert_allclose(corrected.com_position[:, 2], trajectory.com_position[:, 2])
    delta = states[:, 0] - PARAMS.zmp_to_com_ratio * states[:, 2]
    np.testing.assert_allclose(corrected.zmp, trajectory.zmp + delta, atol=1e-12)
    np.testing.assert_array_equal(corrected.left_foot, trajectory.left_foot)


def test_seed_walk_acceptance_on_hrp2like():
    """Feet, CoM, limits, multibody ZMP vs RNEA, the second stage, and the analytic leg IK."""
    description = robot_description("hrp2like")
    generator = WholeBodyGenerator(description, WholeBodyParameters())
    model = generator.model
    trajectory = seed_walk()
    result = two_stage_correction(generator, trajectory)
    assert result.first.joints.sample_count == trajectory.sample_count == 3124

    for stage in (result.first, result.second):
        q = stage.joints.q
        foot, orientation, com = tracking(model, description, q, stage.trajectory,
                                          stage.joints.com_target)
        assert foot < 1e-3 and orientation < 1e-3 and com < 2e-3
        assert np.all(q[:, 7:] >= model.lowerPositionLimit[7:] - 1e-9)
        assert np.all(q[:, 7:] <= model.upperPositionLimit[7:] + 1e-9)
        v, a = finite_difference_motion(model, q, PARAMS.sampling_period)
        np.testing.assert_allclose(stage.analysis.zmp, zmp_by_rnea(model, q, v, a), atol=1e-6)
        assert np.all(np.abs(v[:, 6:]) <= model.velocityLimit[6:] + 1e-9)

    # The second stage brings the multibody ZMP onto the cart-table ZMP (seed: 1.2 cm, 0.4 cm).
    before = np.abs(result.first.analysis.zmp - trajectory.zmp).max(axis=0)
    after = np.abs(result.second.analysis.zmp - trajectory.zmp).max(axis=0)
    assert after[0] <= 0.012 and after[1] <= 0.004
    assert np.all(after < 0.5 * before)
    np.testing.assert_allclose(result.zmp_error_max(2), after)

    # placo's legs agree with the closed-form leg IK for placo's own base pose.
    q = result.second.joints.q
    legs = [pin.Model.getJointId(model, n) for n in description.left_leg_joints +
            description.right_leg_joints]
    index = [model.joints[j].idx_q for j in legs]
    worst = 0.0
    for k in range(0, len(q), 25):
        base = pin.XYZQUATToSE3(q[k, :7])
        left = pin.SE3(pin.rpy.rpyToMatrix(*trajectory.left_foot[k, 3:]), trajectory.left_foot[k, :3])
        right = pin.SE3(pin.rpy.rpyToMatrix(*trajectory.right_foot[k, 3:]),
                        trajectory.right_foot[k, :3])
        analytic = whole_legs_ik(model, description, base, left, right, q_upper=q[k])
        worst = max(worst, np.abs(analytic[index] - q[k, index]).max())
    assert worst < 1e-4


@pytest.mark.parametrize("name", ["talos", "g1"])
def test_seed_straight_walk_fitted_to_the_robot(name):
    """The seed's straight walk with the robot's own feet spacing, sole, CoM height and step
    height (robot.toml): the second stage brings the multibody ZMP error to 1 cm or less on both
    axes. (G1 with HRP-2's 0.12 m step height is refused before the IK: test_fitted_walk.py.)"""
    description = robot_description(name)
    generator = WholeBodyGenerator(description)
    params = robot_walking_parameters(description, PARAMS, model=generator.model)
    plan = plan_from_steps(straight_steps(7, 0.2, params.feet_spacing), params,
                           robot_feasibility_limits(description))
    trajectory = PreviewController(compute_gains(params.com_height)).run(zmp_reference(plan, params))
    check_leg_kinematics(description, generator.model, trajectory)
    result = two_stage_correction(generator, trajectory)
    joints = result.second.joints
    before, after = result.zmp_error_max(1), result.zmp_error_max(2)
    assert np.all(after < 0.5 * before) and np.all(after <= 0.01), (before, after)
    model = generator.model
    foot, orientation, com = tracking(model, description, joints.q, trajectory,
                                      joints.com_target)  # the feet are the walk's in both stages
    assert foot < 1e-3 and orientation < 1e-3 and com < 2e-3
    q = joints.q
    assert np.all(q[:, 7:] >= model.lowerPositionLimit[7:] - 1e-9)
    assert np.all(q[:, 7:] <= model.upperPositionLimit[7:] + 1e-9)
