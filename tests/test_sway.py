"""mpcwalk.sim.sway and observer.SwayKalman: the sway model against a continuous rollout, its fit, the
Kalman filter against the Riccati recursion and on a simulated linear system, the identification
against a single-sine measurement, and the closed loops that replan from the estimate."""

import math

import numpy as np
import pytest

from mpcwalk.errors import ParameterError
from mpcwalk.sim.observer import SwayKalman
from mpcwalk.sim.sway import SwayModel, excitation_lines, fit_sway

PERIOD = 0.005
MODEL = SwayModel(pole_frequency=2.15, pole_damping=0.16, zero_frequency=2.48, zero_damping=0.15, lag=0.004)


def _commands(count, seed=0):
    rng = np.random.default_rng(seed)
    return np.cumsum(rng.normal(0.0, 5e-4, count))


TWO_MODES = SwayModel(1.67, 0.13, 2.59, 0.21, 0.002, sections=((3.72, 0.15, 6.4, 0.05),))


@pytest.mark.parametrize("model", [MODEL, SwayModel(1.3, 0.08, 1.4, 0.08, 0.0), TWO_MODES])
def test_discrete_model_equals_a_continuous_rollout_of_the_ramped_command(model):
    """The discrete sway model's position and velocity equal scipy's lsim of G(s) driven by the
    command ramped over each period (lsim interpolates its input linearly between samples)."""
    from scipy.signal import lsim

    a, b, c, d = model.continuous()
    commands = _commands(200)
    # the ramp of period k goes from c_{k-1} to c_k; at rest on c_{-1} = 0
    times = PERIOD * np.arange(len(commands) + 1)
    inputs = np.r_[0.0, commands]
    _, y, x = lsim((a, b, c, d), inputs, times)
    slope = np.diff(inputs) / PERIOD
    velocity = (x[1:] @ a.T + np.outer(inputs[1:], b[:, 0])) @ c[0] + d[0, 0] * slope
    f, g, h, j = model.discrete(PERIOD)
    state = np.zeros(len(f))
    outputs = []
    for command in commands:
        outputs.append(h @ state + j * command)
        state = f @ state + g * command
    outputs = np.array(outputs)
    np.testing.assert_allclose(outputs[:, 0], y[1:], atol=1e-9)
    np.testing.assert_allclose(outputs[:, 1], velocity, atol=1e-7)


def test_discrete_response_has_unit_static_gain_and_the_resonance():
    response = MODEL.response(np.array([1e-4, 2.0, 2.5]), PERIOD)
    assert response[0, 0] == pytest.approx(1.0, abs=1e-3)
    # continuous G at 2 Hz (a 1.5-period shift of the sample-and-ramp aside)
    s = 2j * math.pi * 2.0
    wp, wz = 2 * math.pi * MODEL.pole_frequency, 2 * math.pi * MODEL.zero_frequency
    g = (wp / wz) ** 2 * (s**2 + 2 * MODEL.zero_damping * wz * s + wz**2) \
        / (s**2 + 2 * MODEL.pole_damping * wp * s + wp**2) / (MODEL.lag * s + 1)
    assert abs(response[1, 0]) == pytest.approx(abs(g), rel=1e-3)
    assert abs(response[1, 0]) > 1.2 and abs(response[2, 0]) < 0.8


def test_fit_recovers_the_model_from_its_response():
    lines = excitation_lines(1)
    fitted = fit_sway(lines, MODEL.response(lines, PERIOD)[:, 0], PERIOD)
    for name in ("pole_frequency", "pole_damping", "zero_frequency", "zero_damping", "lag"):
        assert getattr(fitted, name) == pytest.approx(getattr(MODEL, name), rel=1e-3, abs=1e-6)
    assert fitted.sections == ()


def test_fit_with_two_sections_matches_a_two_mode_response():
    """A response with a second mode (G1's lateral kind: 1.7 Hz and 3.7 Hz): the two-section fit
    matches it at every line to 1e-3 and divides the one-section fit's error."""
    truth = TWO_MODES
    lines = excitation_lines(1)
    response = truth.response(lines, PERIOD)[:, 0]
    one = fit_sway(lines, response, PERIOD)
    two = fit_sway(lines, response, PERIOD, sections=2)
    assert len(two.sections) == 1
    error_two = np.abs(two.response(lines, PERIOD)[:, 0] - response)
    error_one = np.abs(one.response(lines, PERIOD)[:, 0] - response)
    assert error_two.max() < 1e-3 < error_one.max()


def test_excitation_lines_interleave():
    x, y = excitation_lines(0), excitation_lines(1)
    assert not set(np.round(x, 6)) & set(np.round(y, 6))
    assert x.max() <= 4.0 and y.max() <= 4.0 and min(x.min(), y.min()) >= 0.2 - 1e-9


def _kalman(**changes):
    settings = dict(sway_excitation=2e-4, offset_acceleration=1e-3, position_noise=5e-4, velocity_noise=5e-3)
    settings.update(changes)
    return SwayKalman((MODEL, MODEL), PERIOD, np.zeros(2), **settings)


def test_kalman_gain_is_the_riccati_recursions_limit():
    """The steady-state gain equals the limit of Kalman's covariance recursion, iterated here; the
    filter's error dynamics are stable."""
    kalman = _kalman(offset_acceleration=0.05)
    a, c, gain, _ = kalman.filters[0]
    _, _, q = SwayKalman.model_matrices(MODEL, PERIOD, 2e-4, 0.05)
    r = np.diag([5e-4**2, 5e-3**2])
    p = np.eye(len(a)) * 1e-4
    for _ in range(20000):
        k = p @ c.T @ np.linalg.inv(c @ p @ c.T + r)
        p = a @ (p - k @ c @ p) @ a.T + q
    np.testing.assert_allclose(gain, p @ c.T @ np.linalg.inv(c @ p @ c.T + r), rtol=1e-6, atol=1e-10)
    error = (np.eye(len(a)) - gain @ c) @ a
    assert np.abs(np.linalg.eigvals(error)).max() < 1.0


def test_kalman_estimates_the_offset_of_a_simulated_linear_system():
    """Plant: the sway model driven by the commands, plus the same mode ringing freely from a kick,
    plus an offset of 1 cm drifting at 2 mm/s; the filter, told only the commands and the
    measurements, finds the offset and leaves out the commands' sway and the ringing."""
    kalman = _kalman()
    a, cmap, _, _ = kalman.filters[0]
    n = len(a) - 2
    phi, cmap = a[:n, :n], cmap[:, :n]
    f, g, h, j = MODEL.discrete(PERIOD)
    count = 6000
    commands = 0.01 * np.sin(2 * math.pi * 0.8 * PERIOD * np.arange(count))
    plant, output = np.zeros(len(f)), np.zeros(2)  # at rest on 0
    ring = np.zeros(n)
    ring[-1] = 1.0
    ring *= 3e-3 / abs(cmap[0] @ ring)  # the free mode 3 mm off at the start
    errors = []
    for k, command in enumerate(commands):
        offset = np.array([0.01 + 0.002 * k * PERIOD, 0.002])
        measured = output + cmap @ ring + offset
        estimate = kalman.offset(np.column_stack([measured, measured]))
        np.testing.assert_array_equal(estimate[:, 0], estimate[:, 1])
        errors.append(estimate[:, 0] - offset)
        kalman.command(np.array([command, command]))
        output = h @ plant + j * command
        plant = f @ plant + g * command
        ring = phi @ ring
    errors = np.array(errors)
    assert np.abs(errors[-1000:, 0]).max() < 1e-4  # the last 5 s: position within 0.1 mm
    assert np.abs(errors[-1000:, 1]).max() < 1e-4  # velocity within 0.1 mm/s
    assert np.abs(errors[:, 0]).max() < 0.011  # never worse than not knowing the offset


def test_kalman_refuses_bad_settings():
    with pytest.raises(ParameterError, match="kalman_position_noise"):
        _kalman(position_noise=0.0)
    with pytest.raises(ParameterError, match="kalman_offset_acceleration"):
        _kalman(offset_acceleration=-1.0)
    with pytest.raises(ParameterError, match="pole_damping"):
        SwayModel(2.0, 0.0, 2.5, 0.1, 0.0)


# --- in MuJoCo (seconds each) -------------------------------------------------------------------


def _acceptance_push():
    from mpcwalk.sim import Disturbances, Push, simulation_reference

    reference = simulation_reference(None, None)
    single = [phase for phase in reference.schedule.phases if phase.kind.value == "single"][1]
    middle = (single.start_sample + single.sample_count / 2) * reference.params.sampling_period
    return Disturbances(pushes=(Push(middle, 0.0, 100.0, 0.1),))


def test_identified_sway_matches_a_single_sine_measurement():
    """hrp2like standing on the default ground, a 3 mm lateral sinusoid at 2 Hz added to the command
    (the frequency of the peak, the lead's identification: 1.29, -36 degrees): the measured over the
    commanded phasor, computed here, is the identified model's response within 5 % and 6 degrees."""
    pytest.importorskip("mujoco")
    from mpcwalk.sim import SimulationParameters, robot_walking_parameters, simulate, standing_plan
    from mpcwalk.sim.loop import identify_sway
    from mpcwalk.sim.params import ControlParameters

    sim = SimulationParameters(settle_time=5.0)
    _, lateral = identify_sway("hrp2like", sim.timestep, sim.friction, sim.contact_time_constant)
    frequency, w = 2.0, 2 * math.pi * 2.0
    params = robot_walking_parameters(None, "hrp2like")
    result = simulate(standing_plan(params), robot="hrp2like", generator="preview", sim=sim,
                      control=ControlParameters(com_integral_time=0.0, com_drift_time=0.0,
                                                step_adjustment=False),
                      command_excitation=lambda t: np.array([0.0, 0.003 * min(1.0, t) * math.sin(w * t)]))
    keep = result.time[1:] > 2.0
    t = result.time[1:][keep]

    def phasor(x):
        return np.mean((x - x.mean()) * np.exp(-1j * w * t))

    measured = phasor(result.com_measured[1:, 1][keep]) / phasor(result.com_commanded[:-1, 1][keep])
    model = lateral.response(np.array([frequency]), PERIOD)[0, 0]
    assert abs(measured) > 1.2  # the resonance the cart-table model has not
    assert abs(model) == pytest.approx(abs(measured), rel=0.05)
    assert np.degrees(abs(np.angle(model / measured))) < 6.0


def test_qp_replanned_from_the_estimate_survives_the_push_with_the_cop_in_the_soles():
    """The acceptance push (100 N, 0.1 s, lateral, mid single support) on the QP loop replanning from
    the Kalman estimate: upright, the CoM within 1 cm of the moved plan's end, and the CoP recomputed
    from the contact forces in the hull of the loaded soles where the simulated robot has them; the
    raw measured loop (gains 1 on the raw innovation) falls on it."""
    pytest.importorskip("mujoco")
    from mpcwalk.body import robots
    from mpcwalk.sim import simulate
    from mpcwalk.sim.params import ControlParameters

    from .sim_checks import cop_margins, simulated_sole_poses

    pushes = _acceptance_push()
    result = simulate(disturbances=pushes, control=ControlParameters.estimated())
    summary = result.summary
    assert summary["upright"], summary
    assert summary["com_error_final_moved"] < 0.01
    description = robots.robot_description("hrp2like")
    left = simulated_sole_poses(result, description.left_foot_frame)
    right = simulated_sole_poses(result, description.right_foot_frame)
    samples, margins, _ = cop_margins(result, left, right, description.foot_length, description.foot_width)
    assert len(samples) > 0.9 * result.sample_count
    assert margins.min() > -1e-3  # on the sole's edge at worst (a sole rolling)
    raw = simulate(disturbances=pushes, control=ControlParameters.measured())
    assert not raw.summary["upright"]


def test_preview_replanned_from_the_estimate_walks_where_the_raw_measurement_falls():
    """Preview control at the seed's R = 1e-6 replanning from the Kalman estimate walks the default
    walk and ends within 1 cm of the plan; from the raw measured state it falls."""
    pytest.importorskip("mujoco")
    from mpcwalk.sim import simulate
    from mpcwalk.sim.params import ControlParameters

    estimated = simulate(generator="preview", control=ControlParameters.estimated())
    assert estimated.summary["upright"], estimated.summary
    final = np.linalg.norm(estimated.com_measured[-1, :2] - estimated.com_planned[-1, :2])
    assert final < 0.01
    raw = simulate(generator="preview", control=ControlParameters.measured())
    assert not raw.summary["upright"]


def test_estimated_loop_is_named_by_the_cli_and_the_push_study():
    """``--replan-from estimated`` and the study's ``qp-estimated`` / ``preview-estimated`` select the
    Kalman observer at gains 1 without the CoM corrections; the default loop keeps the lag observer."""
    from mpcwalk.cli import build_parser
    from mpcwalk.sim.params import ControlParameters
    from mpcwalk.sim.study import generator_control

    assert build_parser().parse_args(["sim", "--replan-from", "estimated"]).replan_from == "estimated"
    for name, generator in (("qp-estimated", "qp"), ("preview-estimated", "preview")):
        chosen, control = generator_control(name)
        assert chosen == generator and control == ControlParameters.estimated()
        assert control.observer == "kalman" and control.position_feedback == control.velocity_feedback == 1.0
        assert control.com_integral_time == control.com_drift_time == 0.0 and control.step_adjustment
    assert ControlParameters().observer == "lag"
    # The CLI's --replan-from goes through replanning_from: each source is the loop spelled out.
    fixed = {"step_adjustment": False}
    assert ControlParameters.replanning_from("plan", **fixed) == ControlParameters(step_adjustment=False)
    assert ControlParameters.replanning_from("measured", **fixed) == ControlParameters(
        position_feedback=1.0, velocity_feedback=1.0, com_integral_time=0.0, com_drift_time=0.0,
        step_adjustment=False)
    assert ControlParameters.replanning_from("estimated") == ControlParameters(
        position_feedback=1.0, velocity_feedback=1.0, com_integral_time=0.0, com_drift_time=0.0,
        observer="kalman")
    with pytest.raises(ParameterError, match="replan_from"):
        ControlParameters.replanning_from("odometry")
    with pytest.raises(ParameterError, match="observer"):
        ControlParameters(observer="luenberger")
