"""The QP loop's command following the measured state beyond a band (mpcwalk.sim.command_follow)."""

import math

import numpy as np
import pytest

from mpcwalk.errors import ParameterError
from mpcwalk.geometry import rotation_2d
from mpcwalk.sim.command_follow import CommandFollow, dcm_excess, follow_shift, support_heading

OMEGA = 3.5


def test_dcm_excess_by_hand():
    innovation = np.array([[0.03, -0.01], [0.1, 0.0]])  # position, velocity; x, y
    # capture points 0.03 + 0.1 / 3.5 = 0.058571..., -0.01; outside 2 cm: 0.038571..., 0
    np.testing.assert_allclose(dcm_excess(innovation, OMEGA, 0.02), [0.03 + 0.1 / 3.5 - 0.02, 0.0])
    np.testing.assert_allclose(dcm_excess(-innovation, OMEGA, 0.005), [-(0.03 + 0.1 / 3.5 - 0.005), 0.005])
    np.testing.assert_allclose(dcm_excess(innovation, OMEGA, 0.0), [0.03 + 0.1 / 3.5, -0.01])
    with pytest.raises(ParameterError, match="band"):
        dcm_excess(innovation, OMEGA, -0.01)


def test_follow_shift_moves_the_capture_point_by_the_rate_times_the_excess():
    innovation = np.array([[0.03, 0.02], [0.1, -0.35]])  # y: capture point 0.02 - 0.1 = -0.08
    shift = follow_shift(innovation, OMEGA, 0.02, 0.005, 0.05)
    excess = np.array([0.03 + 0.1 / 3.5 - 0.02, -0.08 + 0.02])
    np.testing.assert_allclose(shift[0] + shift[1] / OMEGA, 0.1 * excess, rtol=1e-12)
    # position and velocity in the proportion of the measured innovation's, no acceleration
    np.testing.assert_allclose(shift[0] * innovation[1], shift[1] * innovation[0], atol=1e-15)
    np.testing.assert_array_equal(shift[2], 0.0)
    inside = follow_shift(innovation, OMEGA, 0.2, 0.005, 0.05)  # inside the band: no move
    np.testing.assert_array_equal(inside, 0.0)
    whole = follow_shift(innovation, OMEGA, 0.0, 0.005, 0.001)  # the rate is capped at one cycle
    np.testing.assert_allclose(whole[:2], innovation, rtol=1e-12)
    with pytest.raises(ParameterError, match="command_follow_time"):
        follow_shift(innovation, OMEGA, 0.0, 0.005, 0.0)


def test_band_and_shift_in_the_stance_foot_frame_by_hand():
    """A 6 cm forward capture-point error (band 5 cm) moves the command 1 cm x T/tau forward,
    whichever way the stance foot faces; the lateral part is dropped in its frame."""
    follow = CommandFollow()  # band 5 cm, tau 0.05 s, sagittal
    forward_left = np.array([[0.06, 0.03], [0.0, 0.0]])  # foot frame: 6 cm forward, 3 cm left
    for yaw in (0.0, math.pi / 4, math.radians(-120)):
        world = forward_left @ rotation_2d(yaw).T  # rows: position, velocity in the world
        shift = follow.shift(world, OMEGA, 0.005, "left", yaw, 0.0)
        expected = np.array([math.cos(yaw), math.sin(yaw)]) * 0.01 * 0.1  # (6 - 5) cm x T / tau
        np.testing.assert_allclose(shift[0], expected, atol=1e-15)
        np.testing.assert_allclose(shift[1:], 0.0, atol=1e-15)
        # at 45 degrees the error is 4.2 cm on each world axis: a world-axis band would not move
        both = CommandFollow(axes="both").shift(world, OMEGA, 0.005, "right", 0.0, yaw)
        np.testing.assert_allclose(both[0], expected, atol=1e-15)  # lateral 3 cm: inside the band
    assert support_heading("left", 0.3, -0.2) == 0.3 and support_heading("right", 0.3, -0.2) == -0.2
    assert support_heading("double", 0.3, -0.1) == pytest.approx(0.1)
    assert abs(support_heading("double", math.radians(179), math.radians(-179))) == pytest.approx(math.pi)


def test_command_follow_settings():
    follow = CommandFollow()
    innovation = np.array([[0.1, 0.1], [0.0, 0.0]])
    shift = follow.shift(innovation, OMEGA, 0.005, "left", 0.0, 0.0)
    np.testing.assert_allclose(shift[0], [0.1 * 0.05, 0.0])  # (0.1 - 0.05) * 0.005 / 0.05, sagittal only
    both = CommandFollow(axes="both").shift(innovation, OMEGA, 0.005, "left", 0.0, 0.0)
    np.testing.assert_allclose(both[0], [0.005, 0.005])
    for changes, name in (({"time_constant": 0.0}, "time_constant"), ({"band": -1.0}, "band"),
                          ({"axes": "lateral"}, "axes")):
        with pytest.raises(ParameterError, match=name):
            CommandFollow(**changes)


def test_study_name_follow():
    from mpcwalk.sim.params import ControlParameters
    from mpcwalk.sim.study import StudyConfig, generator_control

    assert generator_control("qp-follow") == ("qp", ControlParameters(command_follow=CommandFollow()))
    assert "qp-follow" not in StudyConfig().compared_generators


def test_nominal_walk_never_follows():
    """hrp2like's default walk stays within the band: the run is the default loop's, sample for sample."""
    from mpcwalk.sim.loop import simulate
    from mpcwalk.sim.params import ControlParameters

    default = simulate()
    following = simulate(control=ControlParameters(command_follow=CommandFollow()))
    assert following.summary["command_followed"] == 0 and following.summary["upright"]
    np.testing.assert_array_equal(following.com_measured, default.com_measured)


def test_forward_push_mid_single_support_the_default_loop_falls_on():
    """20.6 N s forward in mid single support of the push study's walk: the default QP loop falls, the
    loop whose command follows the measured state survives it (README: the scans have the default
    falling at 202-208 N and ``qp-follow`` surviving every push of 192-238 N)."""
    from mpcwalk.com.pipeline import plan_from_steps
    from mpcwalk.sim.loop import simulate
    from mpcwalk.sim.params import ControlParameters, Disturbances, Push
    from mpcwalk.sim.push_setting import planned_walk, push_setting
    from mpcwalk.sim.study import StudyConfig, study_walk

    config = StudyConfig()
    params, steps = study_walk(config)
    reference, planned = planned_walk(steps, params)
    setting = push_setting(reference, planned, "single_middle", "forward", config.support_index)
    force = 206.0 * setting.direction
    pushes = Disturbances((Push(setting.time, force[0], force[1], 0.1),))
    runs = {name: simulate(plan_from_steps(steps, params), params, disturbances=pushes, control=control)
            for name, control in (("default", ControlParameters()),
                                  ("follow", ControlParameters(command_follow=CommandFollow())))}
    assert not runs["default"].summary["upright"]
    assert runs["follow"].summary["upright"] and runs["follow"].summary["command_followed"] > 0
