"""N-step capturability bound of a push (mpcwalk.sim.capturability) against hand computations."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from mpcwalk.com.velocity.params import KinematicRegion
from mpcwalk.params import WalkingParameters
from mpcwalk.sim.capturability import CaptureStage, NewFoot, capturability_limit, walk_capturability_limit
from mpcwalk.sim.capture import capture_point_limit
from mpcwalk.sim.push_setting import planned_walk, push_setting, study_steps

MASS, OMEGA = 58.4, math.sqrt(9.81 / 0.814)
LENGTH, WIDTH = 0.23, 0.14
SOLE = np.array([[LENGTH / 2, WIDTH / 2], [-LENGTH / 2, WIDTH / 2], [-LENGTH / 2, -WIDTH / 2],
                 [LENGTH / 2, -WIDTH / 2]])
#: A region whose lateral extent keeps the new sole over y = 0: the forward reach alone binds.
FORWARD = 0.3
NARROW = KinematicRegion(left_step=((-0.2, 0.001), (FORWARD, 0.001), (FORWARD, 0.05), (-0.2, 0.05)))


@pytest.mark.parametrize("direction", [(1.0, 0.0), (0.0, 1.0), (0.6, -0.8)])
def test_no_step_is_the_fixed_stance_limit_from_the_capture_point(direction):
    dcm = np.array([0.03, -0.01])
    stages = [CaptureStage(0.4, SOLE)]
    limit = capturability_limit(MASS, OMEGA, dcm, direction, stages, [], SOLE, NARROW, (LENGTH, WIDTH))
    expected, _ = capture_point_limit(MASS, OMEGA, dcm, np.asarray(direction), SOLE)
    assert limit == pytest.approx(expected, rel=1e-7)


def lipm_capture_point(xi0: float, zmp: float, duration: float) -> float:
    """The capture point after ``duration`` with the ZMP held, by integrating the CoM's LIPM (scipy)."""
    # A CoM at rest at the capture point minus nothing: c = xi0, c' = 0 has xi = xi0.
    solution = solve_ivp(lambda t, s: [s[1], OMEGA**2 * (s[0] - zmp)], (0.0, duration), [xi0, 0.0],
                         rtol=1e-11, atol=1e-12)
    c, v = solution.y[:, -1]
    return c + v / OMEGA


@pytest.mark.parametrize("duration", [0.3, 0.78])
def test_one_forward_step_catches_what_the_toe_and_the_longest_step_allow(duration):
    # By hand: the ZMP on the toe L/2 until touchdown, the foot at the region's front x = a:
    # L/2 + (xi0 - L/2) e^(omega T) <= a + L/2, so xi0 <= L/2 + a e^(-omega T).
    stages = [CaptureStage(duration, SOLE)]
    feet = [NewFoot("left", 0.0, (0.0, 0.0, 0.0))]
    limit = capturability_limit(MASS, OMEGA, np.zeros(2), (1.0, 0.0), stages, feet, None, NARROW,
                                (LENGTH, WIDTH))
    xi_max = LENGTH / 2 + FORWARD * math.exp(-OMEGA * duration)
    assert limit == pytest.approx(MASS * OMEGA * xi_max, rel=1e-7)
    # The rollout of that strategy lands the capture point on the new sole's front edge.
    assert lipm_capture_point(xi_max, LENGTH / 2, duration) == pytest.approx(FORWARD + LENGTH / 2, abs=1e-6)
    no_step = capturability_limit(MASS, OMEGA, np.zeros(2), (1.0, 0.0), stages, [], SOLE, NARROW,
                                  (LENGTH, WIDTH))
    assert limit > no_step == pytest.approx(MASS * OMEGA * LENGTH / 2)


def test_a_capture_point_out_of_reach_gives_zero():
    stages = [CaptureStage(0.78, SOLE)]
    feet = [NewFoot("left", 0.0, (0.0, 0.0, 0.0))]
    far = np.array([LENGTH / 2 + FORWARD * math.exp(-OMEGA * 0.78) + 0.01, 0.0])
    limit = capturability_limit(MASS, OMEGA, far, (1.0, 0.0), stages, feet, None, NARROW, (LENGTH, WIDTH))
    assert limit == 0.0


def test_walk_limits_start_at_the_fixed_stance_limit_and_a_forward_step_adds():
    params = WalkingParameters(foot_length=LENGTH, foot_width=WIDTH, feet_spacing=0.19, com_height=0.814)
    reference, planned = planned_walk(study_steps(0.19), params)
    from mpcwalk.body.kinematic_region import robot_kinematic_region

    region = robot_kinematic_region("hrp2like")
    omega = math.sqrt(params.gravity / params.com_height)
    for phase in ("single_start", "single_middle", "double"):
        for direction in ("forward", "lateral"):
            setting = push_setting(reference, planned, phase, direction)
            dcm = setting.com_position + setting.com_velocity / omega
            if setting.stance != "double":
                standing = walk_capturability_limit(reference, setting.sample, MASS, omega, dcm,
                                                    setting.direction, region, 0)
                assert standing == pytest.approx(setting.limits(MASS)["capture_point_limit_dcm"], rel=1e-6)
    # Forward in mid single support, the step adds (the swing foot lands up to 0.3 m ahead).
    setting = push_setting(reference, planned, "single_middle", "forward")
    dcm = setting.com_position + setting.com_velocity / omega
    one = walk_capturability_limit(reference, setting.sample, MASS, omega, dcm, setting.direction, region, 1)
    assert one > 1.5 * setting.limits(MASS)["capture_point_limit_dcm"]


def test_landing_the_next_foot_on_time_bounds_an_outward_lateral_push_below_standing():
    # Outwards of the stance foot the swing foot cannot step (the region keeps the feet apart):
    # a loop that lands it on time catches less than one that stays on the stance foot.
    params = WalkingParameters(foot_length=LENGTH, foot_width=WIDTH, feet_spacing=0.19, com_height=0.814)
    reference, planned = planned_walk(study_steps(0.19), params)
    from mpcwalk.body.kinematic_region import robot_kinematic_region

    region = robot_kinematic_region("hrp2like")
    omega = math.sqrt(params.gravity / params.com_height)
    setting = push_setting(reference, planned, "single_middle", "lateral")
    dcm = setting.com_position + setting.com_velocity / omega
    on_time = walk_capturability_limit(reference, setting.sample, MASS, omega, dcm, setting.direction, region,
                                       1, stop_early=False)
    staying = walk_capturability_limit(reference, setting.sample, MASS, omega, dcm, setting.direction,
                                       region, 0)
    assert 0.0 < on_time < staying
