"""mpcwalk.sim: the MuJoCo model against pinocchio, the measurements against hand statics, closed loops.

The closed-loop runs are slow (seconds each): each is made once per module and shared.
"""

import pickle
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("mujoco")

from mpcwalk.body import robots  # noqa: E402
from mpcwalk.errors import ParameterError  # noqa: E402
from mpcwalk.geometry import convex_hull, signed_distance_inside  # noqa: E402
from mpcwalk.sim import (  # noqa: E402
    SUMMARY_KEYS,
    Disturbances,
    Push,
    SimulationParameters,
    robot_walking_parameters,
    simulate,
    standing_plan,
)
from mpcwalk.sim.measurement import measure  # noqa: E402
from mpcwalk.sim.model import build_model, mujoco_module  # noqa: E402
from mpcwalk.sim.tracking import InverseDynamics  # noqa: E402
from mpcwalk.steps.footsteps import Side  # noqa: E402


def test_push_parsing_and_errors():
    push = Push.parse("1.5 0 100 0.1")
    assert (push.time, push.force_x, push.force_y, push.duration) == (1.5, 0.0, 100.0, 0.1)
    assert push.impulse == pytest.approx(10.0)
    assert push.active(1.5) and push.active(1.59) and not push.active(1.6)
    for text in ("1 2 3", "a b c d", "1 0 0 0", "-1 0 0 0.1"):
        with pytest.raises(ParameterError):
            Push.parse(text)
    with pytest.raises(ParameterError):
        Disturbances(trunk_mass_scale=0.0)
    with pytest.raises(ParameterError):
        SimulationParameters(timestep=0.0007).substeps(0.005)


def test_inputs_pickle():
    values = (Push(1.0, 2.0, 3.0, 0.1), Disturbances(pushes=(Push(1.0, 2.0, 3.0, 0.1),)),
              SimulationParameters(friction=0.8))
    assert pickle.loads(pickle.dumps(values)) == values


@pytest.mark.parametrize("name", ["hrp2like", "talos", "g1"])
def test_model_matches_pinocchio(name):
    """The MuJoCo model's mass, CoM and sole frames are pinocchio's, in half-sitting."""
    import pinocchio as pin

    mujoco = mujoco_module()
    description = robots.robot_description(name)
    model = robots.load_model(description)
    sim = build_model(description, tuple(model.names)[2:])
    q = robots.half_sitting_configuration(description, model)
    data = mujoco.MjData(sim.model)
    data.qpos[:] = sim.qpos_from_configuration(q)
    mujoco.mj_forward(sim.model, data)
    pin_data = model.createData()
    assert sim.total_mass == pytest.approx(pin.computeTotalMass(model), rel=1e-9)
    np.testing.assert_allclose(data.subtree_com[sim.root_body], pin.centerOfMass(model, pin_data, q),
                               atol=1e-9)
    pin.framesForwardKinematics(model, pin_data, q)
    for side, site in zip(Side, sim.sole_sites, strict=True):
        frame = model.getFrameId(description.foot_frame(side))
        np.testing.assert_allclose(data.site_xpos[site], pin_data.oMf[frame].translation, atol=1e-9)
    np.testing.assert_allclose(sim.configuration_from_qpos(data.qpos), q, atol=1e-12)


def test_heavier_trunk_moves_the_com():
    """Scale and offset of the trunk: the CoM moves by the hand-computed amount."""
    mujoco = mujoco_module()
    description = robots.robot_description("hrp2like")
    model = robots.load_model(description)
    names = tuple(model.names)[2:]
    q = robots.half_sitting_configuration(description, model)
    coms, masses = [], []
    for disturbances in (Disturbances(), Disturbances(trunk_mass_scale=1.1, trunk_com_offset=(0.02, 0, 0))):
        sim = build_model(description, names, disturbances=disturbances)
        data = mujoco.MjData(sim.model)
        data.qpos[:] = sim.qpos_from_configuration(q)
        mujoco.mj_forward(sim.model, data)
        coms.append(data.subtree_com[sim.root_body].copy())
        masses.append(sim.total_mass)
    nominal = build_model(description, names)
    data = mujoco.MjData(nominal.model)
    data.qpos[:] = nominal.qpos_from_configuration(q)
    mujoco.mj_forward(nominal.model, data)
    trunk_mass = nominal.model.body_mass[nominal.trunk_body]
    trunk_com = data.xipos[nominal.trunk_body]
    rotation = data.xmat[nominal.trunk_body].reshape(3, 3)
    moved = trunk_com + rotation @ np.array([0.02, 0.0, 0.0])
    expected = (masses[0] * coms[0] - trunk_mass * trunk_com + 1.1 * trunk_mass * moved) / masses[1]
    assert masses[1] == pytest.approx(masses[0] + 0.1 * trunk_mass)
    np.testing.assert_allclose(coms[1], expected, atol=1e-9)


def test_standing_contact_forces_carry_the_weight():
    """At rest the contact forces sum to m g and their CoP is under the CoM (statics)."""
    mujoco = mujoco_module()
    description = robots.robot_description("hrp2like")
    model = robots.load_model(description)
    sim = build_model(description, tuple(model.names)[2:])
    q = robots.half_sitting_configuration(description, model)
    data = mujoco.MjData(sim.model)
    data.qpos[:] = sim.qpos_from_configuration(q)
    zero = np.zeros(model.nv)
    feedforward = InverseDynamics(model, (description.left_foot_frame, description.right_foot_frame))
    data.ctrl[sim.actuator_index] = q[7:] + feedforward(q, zero, zero, (0.5, 0.5)) / sim.servos.kp
    for _ in range(2000):  # 1 s of holding half-sitting with the servos and the static torques
        mujoco.mj_step(sim.model, data)
    reading = measure(sim, data)
    weight = sim.total_mass * 9.81
    total = reading.force_left_in_world + reading.force_right_in_world
    assert total[2] == pytest.approx(weight, rel=2e-3)
    assert np.linalg.norm(total[:2]) < 1e-3 * weight
    assert np.linalg.norm(reading.com_velocity_in_world) < 1e-3
    np.testing.assert_allclose(reading.cop_in_world, reading.com_in_world[:2], atol=2e-3)
    # Per-foot CoPs combine into the total one.
    combined = (reading.force_left_in_world[2] * reading.cop_left_in_world
                + reading.force_right_in_world[2] * reading.cop_right_in_world) / total[2]
    np.testing.assert_allclose(combined, reading.cop_in_world, atol=1e-9)


@pytest.fixture(scope="module")
def standing():
    params = robot_walking_parameters(None, "hrp2like")
    return simulate(standing_plan(params), params, sim=SimulationParameters(settle_time=1.5))


def test_standing_five_seconds(standing):
    summary = standing.summary
    assert set(SUMMARY_KEYS) <= set(summary)
    assert standing.time[-1] >= 5.0
    assert summary["upright"]
    drift = np.linalg.norm(standing.com_measured[:, :2] - standing.com_measured[0, :2], axis=1)
    assert drift.max() < 5e-3
    assert pickle.loads(pickle.dumps(standing)).summary == summary


def test_cop_inside_the_feet_while_standing(standing):
    """Independent check: the CoP of the recorded per-foot forces lies in the hull of the soles."""
    description = robots.robot_description("hrp2like")
    feet = standing.left_foot[0], standing.right_foot[0]
    corners = []
    for foot in feet:
        for sx in (-0.5, 0.5):
            for sy in (-0.5, 0.5):
                corners.append(foot[:2] + [sx * description.foot_length, sy * description.foot_width])
    hull = convex_hull(np.array(corners))
    left, right = standing.force_left[10:, 2, None], standing.force_right[10:, 2, None]
    cop = (left * standing.cop_left[10:] + right * standing.cop_right[10:]) / (left + right)
    assert signed_distance_inside(cop, hull).min() > 0.02


def test_cli_rejects_a_bad_push():
    result = subprocess.run([sys.executable, "-m", "mpcwalk.cli", "sim", "--push", "1 2 3"],
                            capture_output=True, text=True)
    assert result.returncode == 2
    assert "push" in result.stderr and len(result.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("flag, value, name", [("--contact-time-constant", "0.0001", "contact_time_constant"),
                                              ("--settle-time", "-1", "settle_time"),
                                              ("--trunk-mass-scale", "0", "trunk_mass_scale")])
def test_cli_names_the_rejected_simulation_flag(flag, value, name):
    """A bad physics or disturbance value is reported under its flag, before any simulation."""
    result = subprocess.run([sys.executable, "-m", "mpcwalk.cli", "sim", flag, value],
                            capture_output=True, text=True)
    assert result.returncode == 2
    errors = [line for line in result.stderr.splitlines() if "error:" in line]
    assert len(errors) == 1 and f"{flag} " in errors[0] and f"({name})" in errors[0], result.stderr


def test_cli_step_adjustment_and_contact_flags():
    """Step adjustment on by default (``--no-step-adjustment`` turns it off), the contact time constant
    from ``--contact-time-constant`` (default: the library's 10 ms)."""
    from mpcwalk.cli import build_parser

    parser = build_parser()
    default = parser.parse_args(["sim"])
    assert default.step_adjustment is True and default.contact_time_constant is None
    assert SimulationParameters().contact_time_constant == 0.01
    assert parser.parse_args(["sim", "--step-adjustment"]).step_adjustment is True
    changed = parser.parse_args(["sim", "--no-step-adjustment", "--contact-time-constant", "0.02"])
    assert changed.step_adjustment is False and changed.contact_time_constant == 0.02


def _corners(foot, length, width):
    c, s = np.cos(foot[5]), np.sin(foot[5])
    return [foot[:2] + np.array([c * dx - s * dy, s * dx + c * dy])
            for dx in (-length / 2, length / 2) for dy in (-width / 2, width / 2)]


def _cop_margins_from_forces(result, length, width):
    """CoP recomputed from the per-foot forces; polygon: hull of the loaded feet at their planned poses."""
    margins = []
    for k in range(10, result.sample_count):
        left, right = result.force_left[k, 2], result.force_right[k, 2]
        corners = []
        cop = np.zeros(2)
        if left > 5.0:
            corners += _corners(result.left_foot[k], length, width)
            cop += left * result.cop_left[k]
        if right > 5.0:
            corners += _corners(result.right_foot[k], length, width)
            cop += right * result.cop_right[k]
        if not corners:
            continue
        cop /= (left if left > 5.0 else 0.0) + (right if right > 5.0 else 0.0)
        margins.append(signed_distance_inside(cop, convex_hull(np.array(corners))))
    return np.array(margins)


@pytest.fixture(scope="module")
def default_walks():
    return {generator: simulate(generator=generator) for generator in ("qp", "preview")}


@pytest.mark.parametrize("generator", ["qp", "preview"])
def test_default_walk_closed_loop(default_walks, generator):
    result = default_walks[generator]
    summary = result.summary
    assert summary["generator"] == generator
    assert summary["upright"], summary
    final = np.linalg.norm(result.com_measured[-1, :2] - result.com_planned[-1, :2])
    assert final < 0.01
    assert final == pytest.approx(summary["com_error_final"])


def test_cop_inside_the_planned_support_polygon(default_walks):
    """Independent check on the QP run: the CoP from the recorded contact forces lies in the hull of the
    soles in contact (at their planned poses) at every sample."""
    result = default_walks["qp"]
    description = robots.robot_description("hrp2like")
    margins = _cop_margins_from_forces(result, description.foot_length, description.foot_width)
    assert len(margins) > 0.9 * result.sample_count
    assert margins.min() > 0.0
    assert margins.min() == pytest.approx(np.nanmin(result.cop_margin[10:]), abs=1e-3)


def test_heavier_trunk_straight_walk_ends_on_the_plan():
    from mpcwalk.com.pipeline import plan_from_steps, straight_steps

    params = robot_walking_parameters(None, "hrp2like")
    plan = plan_from_steps(straight_steps(feet_spacing=params.feet_spacing), params)
    result = simulate(plan, params, disturbances=Disturbances(trunk_mass_scale=1.1,
                                                              trunk_com_offset=(0.02, 0.0, 0.0)))
    assert result.summary["upright"]
    assert np.linalg.norm(result.com_measured[-1, :2] - result.com_planned[-1, :2]) < 0.01


@pytest.mark.parametrize("robot", ["talos", "g1"])
def test_other_robots_stand(robot):
    params = robot_walking_parameters(None, robot)
    standing = simulate(standing_plan(params), params, robot=robot, generator="preview",
                        sim=SimulationParameters(settle_time=1.5))
    assert standing.summary["upright"]
    assert standing.time[-1] >= 5.0
    drift = np.linalg.norm(standing.com_measured[:, :2] - standing.com_measured[0, :2], axis=1)
    assert drift.max() < 5e-3


def _error_to_moved_plan(result, plan):
    """Final CoM error to the moved plan's end, recomputed from the recorded feet: the offline plan's
    final CoM shifted by the move of the final feet's midpoint (the LIPM is invariant by translation)."""
    final_left, final_right = plan.final_feet()
    shift = 0.5 * (result.left_foot[-1, :2] + result.right_foot[-1, :2]
                   - final_left.position - final_right.position)
    return float(np.linalg.norm(result.com_measured[-1, :2] - result.com_planned[-1, :2] - shift))


def test_talos_walks_the_default_walk():
    walk = simulate(robot="talos", generator="qp")
    assert walk.summary["upright"], walk.summary
    # 0.2 mm on the default 10 ms contact with step adjustment (4.1 mm on 20 ms without; 39.7 mm
    # there before the drift integral was clipped)
    assert walk.summary["com_error_final"] < 0.01


def test_lateral_push_mid_single_support_survived_by_the_qp():
    """100 N for 0.1 s, to the left, in the middle of the second single support (right foot): the
    default QP loop survives it by moving its landings; with the plan's footsteps it falls. Throughout
    the surviving run the CoP recomputed from the contact forces is in the hull of the loaded soles
    where the simulated robot has them (pinocchio FK of the recorded configuration; to the moved
    plan's soles it is up to 23 mm outside, a foot landing 2 cm off its moved place: README); the CoM
    ends within 1 cm of the moved plan's end."""
    from mpcwalk.sim import simulation_reference
    from mpcwalk.sim.params import ControlParameters
    from mpcwalk.sim.setup import default_plan

    from .sim_checks import cop_margins, simulated_sole_poses

    reference = simulation_reference(None, None)
    single = [phase for phase in reference.schedule.phases if phase.kind.value == "single"][1]
    middle = (single.start_sample + single.sample_count / 2) * reference.params.sampling_period
    pushes = Disturbances(pushes=(Push(middle, 0.0, 100.0, 0.1),))
    result = simulate(disturbances=pushes)
    assert result.summary["impulse"] == pytest.approx(10.0)
    applied = result.applied_force[:, 1] > 0.0
    assert applied.sum() == pytest.approx(0.1 / reference.params.sampling_period, abs=1)
    assert result.time[applied][0] == pytest.approx(middle, abs=0.005)
    assert result.summary["upright"], result.summary
    assert result.summary["step_adjustments"]
    assert _error_to_moved_plan(result, default_plan(reference.params)) < 0.01

    description = robots.robot_description("hrp2like")
    size = (description.foot_length, description.foot_width)
    left = simulated_sole_poses(result, description.left_foot_frame)
    right = simulated_sole_poses(result, description.right_foot_frame)
    samples, margins, _ = cop_margins(result, left, right, *size)
    assert len(samples) > 0.9 * result.sample_count
    assert margins.min() > -1e-3  # on the sole's edge at worst (a sole rolling)

    fixed = simulate(disturbances=pushes, control=ControlParameters(step_adjustment=False))
    assert not fixed.summary["upright"]  # falls at 6.07 s on the default 10 ms contact


def test_innovation_notch_is_scipys_filter_and_removes_its_band():
    """Stepped cycle by cycle, the notch equals scipy's lfilter on the whole signal; a sinusoid at
    its centre dies out, a constant passes; bad settings are refused."""
    from scipy.signal import iirnotch, lfilter

    from mpcwalk.sim.observer import InnovationNotch

    period, frequency, quality = 0.005, 1.0, 0.3
    rng = np.random.default_rng(3)
    signal = rng.normal(size=(600, 2, 2))
    notch = InnovationNotch(frequency, quality, period)
    stepped = np.array([notch(sample) for sample in signal])
    b, a = iirnotch(frequency, quality, fs=1.0 / period)
    np.testing.assert_allclose(stepped, lfilter(b, a, signal, axis=0), atol=1e-12)
    t = np.arange(4000) * period
    for value, expected in ((np.sin(2 * np.pi * frequency * t), 0.0), (np.ones_like(t), 1.0)):
        notch = InnovationNotch(frequency, quality, period, shape=())
        out = np.array([notch(v) for v in value])
        assert np.abs(out[-400:] - expected * value[-400:]).max() < 0.01
    with pytest.raises(ParameterError, match="innovation_notch_frequency"):
        InnovationNotch(100.0, quality, period)  # the Nyquist frequency at 5 ms
    with pytest.raises(ParameterError, match="innovation_notch_quality"):
        InnovationNotch(frequency, 0.0, period)
    from mpcwalk.sim.params import ControlParameters

    with pytest.raises(ParameterError, match="innovation_notch_quality"):
        ControlParameters(innovation_notch_quality=-1.0)


def test_measured_replanning_with_the_notch_survives_the_push_it_falls_on_without():
    """Replanning from the measured state (gains 1) falls after the 100 N acceptance push; with the
    innovation notch (1 Hz, Q 0.3) it survives it."""
    from mpcwalk.sim import simulation_reference
    from mpcwalk.sim.params import ControlParameters

    reference = simulation_reference(None, None)
    single = [phase for phase in reference.schedule.phases if phase.kind.value == "single"][1]
    middle = (single.start_sample + single.sample_count / 2) * reference.params.sampling_period
    pushes = Disturbances(pushes=(Push(middle, 0.0, 100.0, 0.1),))
    notched = simulate(disturbances=pushes, control=ControlParameters.measured(
        innovation_notch_frequency=1.0, innovation_notch_quality=0.3))
    assert notched.summary["upright"], notched.summary
    raw = simulate(disturbances=pushes, control=ControlParameters.measured())
    assert not raw.summary["upright"]  # falls at 4.57 s


def test_tracking_lag_step_response():
    """The Smith predictor's lag model against the closed form of a first-order lag."""
    from mpcwalk.sim.observer import TrackingLag

    tau, period = 0.025, 0.005
    lag = TrackingLag(tau, period, np.zeros(2))
    for n in range(1, 30):
        position, velocity = lag.expected(np.array([1.0, -2.0]), np.zeros(2))
        np.testing.assert_allclose(position, np.array([1.0, -2.0]) * (1.0 - np.exp(-n * period / tau)),
                                   rtol=1e-12)
        np.testing.assert_allclose(velocity, (np.array([1.0, -2.0]) - position) / tau, rtol=1e-12)
    none = TrackingLag(0.0, period, np.zeros(2))
    np.testing.assert_array_equal(none.expected(np.array([0.3, 0.1]), np.array([1.0, 2.0])),
                                  [[0.3, 0.1], [1.0, 2.0]])
    with pytest.raises(ParameterError, match="tracking_lag"):
        TrackingLag(-1.0, period, np.zeros(2))


def test_drift_integral_clips_each_error():
    """Hand computed: T / tau = 0.005 / 2 = 0.0025; errors (0.004, -0.03) m clipped to 1 cm."""
    from mpcwalk.sim.observer import drift_step
    from mpcwalk.sim.params import ControlParameters

    drift = drift_step(np.array([0.001, 0.0]), np.array([0.004, -0.03]), 0.005, 2.0, 0.01)
    np.testing.assert_allclose(drift, [0.001 + 0.0025 * 0.004, -0.0025 * 0.01], rtol=1e-12)
    free = drift_step(np.zeros(2), np.array([0.004, -0.03]), 0.005, 2.0, None)
    np.testing.assert_allclose(free, [0.0025 * 0.004, -0.0025 * 0.03], rtol=1e-12)
    assert ControlParameters().com_drift_limit == 0.01
    with pytest.raises(ParameterError, match="com_drift_limit"):
        ControlParameters(com_drift_limit=0.0)


@pytest.mark.parametrize("generator", ["qp", "preview"])
def test_loop_generator_is_not_fooled_by_a_steady_measurement_offset(generator):
    """Gain 1 on a measurement offset from the command by a constant: the law brings the observed
    CoM onto the offline plan and its own model (the command) ends the offset away from it; the old
    form, which reset the model to the observed state, integrated the offset every cycle."""
    from dataclasses import replace

    from mpcwalk.com.pipeline import automatic_qp_parameters, make_generator
    from mpcwalk.sim.loop import DEFAULT_QP_SOLVER, LoopGenerator
    from mpcwalk.sim.setup import default_plan
    from mpcwalk.steps.reference import zmp_reference

    params = robot_walking_parameters(None, "hrp2like")
    reference = zmp_reference(default_plan(params), params)
    qp = replace(automatic_qp_parameters(params)[0], solver=DEFAULT_QP_SOLVER) if generator == "qp" else None
    planned = make_generator(generator, params, qp).run(reference)
    loop = LoopGenerator(generator, params, qp)
    state = loop.start(reference.zmp[0])
    offset = np.array([0.003, -0.002])
    for _ in range(reference.sample_count - 1):
        observed = state.com_state.copy()
        observed[0] += offset
        state, _ = loop.cycle(state, observed, reference)
    final = planned.com_position[-1, :2]
    assert np.linalg.norm(state.com_state[0] + offset - final) < 1e-3
    assert np.linalg.norm(state.com_state[0] - (final - offset)) < 1e-3
    assert not loop.failures


def test_default_walk_replanned_from_the_measured_state():
    """The QP replanning at gain 1 from the measured CoM position and velocity walks the default walk."""
    from mpcwalk.sim.params import ControlParameters

    result = simulate(generator="qp", control=ControlParameters.measured())
    assert result.summary["upright"], result.summary
    assert np.linalg.norm(result.com_measured[-1, :2] - result.com_planned[-1, :2]) < 0.01
    assert result.summary["generator_failures"] == 0


def test_infeasible_observed_state_gets_the_softened_qp_jerk():
    """An observed CoM 0.6 m/s off sideways leaves the QP without a solution: the loop applies the
    first jerk of the softened QP (L-infinity: its penalised optimum, checked against clarabel in
    tests/test_qp_soft.py), held for the MPC period; without the fallback it holds the last jerk."""
    from dataclasses import replace

    from mpcwalk.com.pipeline import automatic_qp_parameters
    from mpcwalk.com.qp.soft import solve_soft
    from mpcwalk.sim.loop import DEFAULT_QP_SOLVER, LoopGenerator
    from mpcwalk.sim.setup import default_plan
    from mpcwalk.steps.reference import zmp_reference

    params = robot_walking_parameters(None, "hrp2like")
    reference = zmp_reference(default_plan(params), params)
    qp = replace(automatic_qp_parameters(params)[0], solver=DEFAULT_QP_SOLVER)
    answers = []
    for soften in (True, False):
        loop = LoopGenerator("qp", params, qp, soften=soften)
        state = loop.start(reference.zmp[0])
        for _ in range(400):  # into the walk, on the plan
            state, _ = loop.cycle(state, state.com_state.copy(), reference)
        while loop.held:
            state, _ = loop.cycle(state, state.com_state.copy(), reference)
        observed = state.com_state.copy()
        observed[1, 1] += 0.6
        query = type(state)(observed, state.previous_jerk, state.sample, state.cycle)
        data = loop.streaming.cycle_data(query, reference)
        problem = loop.streaming.condensed.build(data)
        assert problem.primal_residual(solve_soft(problem).x) > 1e-3  # no jerk meets every row
        following, _ = loop.cycle(state, observed, reference)
        answers.append((loop, state, following, data, problem))
    (soft_loop, state, following, data, problem), (hard_loop, held_state, held, _, _) = answers
    expected = soft_loop.streaming.condensed.jerks(solve_soft(problem, norm="linf").x, data)[0]
    np.testing.assert_allclose(following.previous_jerk, expected, atol=1e-9)
    assert soft_loop.softened == 1 and len(soft_loop.failures) == 1
    assert soft_loop.held == soft_loop.solve_every - 1
    np.testing.assert_allclose(held.previous_jerk, held_state.previous_jerk)
    assert hard_loop.softened == 0 and len(hard_loop.failures) == 1


@pytest.mark.parametrize("generator", ["qp", "preview"])
def test_g1_walks_the_default_walk(generator):
    """On the default 10 ms contact G1's 5 cm soles roll less than gravity tips it (README, "Why G1
    falls"), and step adjustment leaves its ankle 1.25 cm of lateral reach by the sole rule
    (:meth:`ControlParameters.step_margins`; a 3 cm margin left none, and preview control fell at
    5.95 s): the default loop walks the default walk with both generators (preview control at the
    edge: it falls on nearby fractions of the rule and under 0.1 mm measurement noise in 6 of 8
    seeds, README "Step adjustment"). Its sway moves landings, so the CoM is checked against the
    moved plan's end (within 1 cm; to the offline plan it ends 13.5 mm off with preview control,
    12.5 mm with the QP: README). Throughout, the CoP recomputed
    from the contact forces is in the hull of the loaded soles where the simulated robot has them
    (pinocchio FK of the recorded configuration), to 1 mm (a sole rolling on its edge)."""
    from mpcwalk.sim.setup import default_plan

    from .sim_checks import cop_margins, simulated_sole_poses

    result = simulate(robot="g1", generator=generator)
    assert result.summary["upright"], result.summary
    error = _error_to_moved_plan(result, default_plan(robot_walking_parameters(None, "g1")))
    assert error < 0.01
    summary = result.summary
    assert error == pytest.approx(summary.get("com_error_final_moved", summary["com_error_final"]))
    description = robots.robot_description("g1")
    left = simulated_sole_poses(result, description.left_foot_frame)
    right = simulated_sole_poses(result, description.right_foot_frame)
    samples, margins, _ = cop_margins(result, left, right, description.foot_length, description.foot_width)
    assert len(samples) > 0.9 * result.sample_count
    assert margins.min() > -1e-3


def test_sim_walks_the_footsteps_a_velocity_walk_chose(tmp_path):
    """``mpcwalk sim --velocity``: MuJoCo walks the footsteps the velocity QP chose, and stops on them.

    The footsteps are chosen again here through the library (the walker on the robot's fitted
    parameters and kinematic region); at the end of the simulation the measured CoM stands above
    the middle of the last two, and the CoP of the contact forces lies inside their soles' hull.
    """
    import json

    from mpcwalk.body.kinematic_region import robot_kinematic_region
    from mpcwalk.cli.velocity import walk_schedule
    from mpcwalk.com.velocity import VelocitySchedule, VelocityWalker, velocity_walking_parameters
    from mpcwalk.com.velocity.params import VelocityCommand
    from mpcwalk.sim import robot_walking_parameters

    record, summary = tmp_path / "v.npz", tmp_path / "v.json"
    result = subprocess.run([sys.executable, "-m", "mpcwalk.cli", "sim", "--velocity", "0.2 0 0.1",
                             "--duration", "4", "--out", str(record), "--summary-json", str(summary),
                             "--no-progress"], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert json.loads(summary.read_text())["upright"]
    params = robot_walking_parameters(velocity_walking_parameters(), "hrp2like")
    walker = walk_schedule(VelocityWalker(params, None, robot_kinematic_region("hrp2like")),
                           VelocitySchedule.constant(VelocityCommand(0.2, 0.0, 0.1)), 4.0, settle=True)
    last = walker.plan.supports[-2:]
    assert {step.side for step in last} == {Side.LEFT, Side.RIGHT} and walker.plan.step_count >= 3
    data = np.load(record)
    middle = np.mean([[step.x, step.y] for step in last], axis=0)
    assert np.linalg.norm(data["com_measured"][-1, :2] - middle) < 0.01
    description = robots.robot_description("hrp2like")
    corners = [_corners(np.array([s.x, s.y, 0.0, 0.0, 0.0, s.yaw]), description.foot_length,
                        description.foot_width) for s in last]
    hull = convex_hull(np.array([c for foot in corners for c in foot]))
    left, right = data["force_left"][-1, 2], data["force_right"][-1, 2]
    cop = (left * data["cop_left"][-1] + right * data["cop_right"][-1]) / (left + right)
    assert signed_distance_inside(cop, hull) > 0.01


def test_sim_refuses_footsteps_with_a_velocity_walk():
    result = subprocess.run([sys.executable, "-m", "mpcwalk.cli", "sim", "--velocity", "0.2 0 0",
                             "--steps", "0 0.095 0 0.2 -0.19 0"], capture_output=True, text=True)
    assert result.returncode == 2
    assert "--steps" in result.stderr and len(result.stderr.strip().splitlines()) == 1
