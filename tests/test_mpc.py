"""QpWalkingMpc against preview control, explicit rollouts and the support polygons."""

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from mpcwalk.com.cart_table import CartTable, rollout
from mpcwalk.com.mpc import (
    QpParameters,
    QpWalkingMpc,
    compare_generators,
    example_plan,
    example_violating_plan,
    zmp_margin,
)
from mpcwalk.com.preview import PreviewController, compute_gains
from mpcwalk.com.qp.condensed import QpProblem
from mpcwalk.errors import FootstepError, NoSolutionFound, ParameterError
from mpcwalk.geometry import signed_distance_inside
from mpcwalk.params import WalkingParameters
from mpcwalk.steps.footsteps import Footstep, FootstepPlan, Side, check_feasibility
from mpcwalk.steps.reference import zmp_reference

# Phases that are whole numbers of 0.1 s MPC periods (Herdt 2010 timing).
ALIGNED = WalkingParameters(single_support_time=0.7, double_support_time=0.1, final_phase_time=1.0)
# Phases that start between MPC samples (0.15 s double support).
MISALIGNED = WalkingParameters(single_support_time=0.65, double_support_time=0.15,
                               final_phase_time=1.0)


def _states_of(trajectory):
    return np.stack([trajectory.com_position[:, :2], trajectory.com_velocity[:, :2],
                     trajectory.com_acceleration[:, :2]], axis=1)


def test_unconstrained_qp_equals_preview_control_on_a_turning_walk():
    params = WalkingParameters(final_phase_time=0.5)
    reference = zmp_reference(example_plan(3, 0.2, 0.3, params=params), params)
    qp_params = QpParameters(period=params.sampling_period, horizon_time=params.preview_time,
                             constrained=False)
    metrics, (preview, qp) = compare_generators(reference, qp_params, return_trajectories=True)
    assert metrics["com_max_difference"] <= 1e-9
    assert metrics["zmp_max_difference"] <= 1e-9
    # The streamed preview trajectory is PreviewController.run's.
    direct = PreviewController(compute_gains()).run(reference)
    np.testing.assert_allclose(preview.com_position, direct.com_position, atol=1e-12)
    assert qp.diagnostics["solver"] == "daqp"
    assert set(qp.diagnostics["statuses"]) == {"unconstrained"}  # the exact shortcut


def test_trajectory_is_the_exact_integration_of_its_jerks():
    reference = zmp_reference(example_plan(2, 0.2, 0.2, params=ALIGNED), ALIGNED)
    trajectory = QpWalkingMpc(ALIGNED, QpParameters()).run(reference)
    jerks = trajectory.jerk
    # Piecewise constant over each 0.1 s period ...
    blocks = jerks.reshape(-1, 20, 2)
    assert np.all(blocks == blocks[:, :1])
    # ... and integrated exactly at every 5 ms sample.
    states = rollout(CartTable(ALIGNED.sampling_period, ALIGNED.com_height),
                     _states_of(trajectory)[0], jerks[:-1])
    np.testing.assert_allclose(states, _states_of(trajectory), atol=1e-9)
    np.testing.assert_allclose(
        trajectory.zmp, states[:, 0] - ALIGNED.zmp_to_com_ratio * states[:, 2], atol=1e-9)


def test_qp_keeps_the_zmp_inside_where_preview_control_leaves_it():
    plan, params = example_violating_plan()
    check_feasibility(plan, params)
    reference = zmp_reference(plan, params)
    gains = compute_gains(params.com_height, params.sampling_period, params.preview_time)
    qp = QpWalkingMpc(params, QpParameters(period=0.02, horizon_time=0.8))
    metrics = compare_generators(reference, PreviewController(gains), qp)  # the CLI's call
    assert metrics["preview"]["zmp_margin_min"] < -0.01
    assert metrics["qp"]["zmp_margin_min"] >= -1e-6
    json.dumps(metrics)  # the CLI prints it
    for key in ("preview", "qp"):
        assert set(metrics[key]) == {"zmp_tracking_max", "zmp_margin_min", "cycle_time_median",
                                     "cycle_time_p99"}


def test_twenty_step_walk_every_cycle_solved_warm_equals_cold():
    reference = zmp_reference(example_plan(20, 0.25, 0.05, params=ALIGNED), ALIGNED)
    # A lazy Herdt cost and a margin, so that the constraints are active at every step.
    settings = {"cost": "herdt", "jerk_weight": 1e-3, "zmp_margin": 0.02}
    warm = QpWalkingMpc(ALIGNED, QpParameters(**settings)).run(reference)
    cold = QpWalkingMpc(ALIGNED, QpParameters(**settings, warm_start=False)).run(reference)
    diagnostics = warm.diagnostics
    cycles = len(diagnostics["cycle_times"])
    assert cycles == int(np.ceil(reference.sample_count / 20))
    assert len(diagnostics["statuses"]) == cycles
    assert set(diagnostics["statuses"]) == {"unconstrained", "DAQP_SOLVED"}
    fallbacks = diagnostics["fallbacks"]
    assert fallbacks["count"] == len(fallbacks["cycles"])
    assert all(0 <= c < cycles for c in fallbacks["cycles"])
    assert np.max(np.abs(warm.com_position - cold.com_position)) <= 1e-6
    assert np.max(np.abs(warm.zmp - cold.zmp)) <= 1e-6
    margins = zmp_margin(warm, reference)
    assert 0.02 - 1e-6 <= margins.min() <= 0.02 + 0.002  # active: only the key-sample shrink
    assert np.median(diagnostics["iterations"]) <= np.median(cold.diagnostics["iterations"])


def test_steps_too_long_for_the_horizon_raise_no_solution():
    half = ALIGNED.feet_spacing / 2
    left, right = Footstep(0, half, 0, Side.LEFT), Footstep(0, -half, 0, Side.RIGHT)
    qp_params = QpParameters(horizon_time=0.4, terminal="capture_point")

    def walk(step):
        plan = FootstepPlan(left, right, (right, Footstep(step, half, 0, Side.LEFT),
                                          Footstep(step, -half, 0, Side.RIGHT)))
        return QpWalkingMpc(ALIGNED, qp_params).run(zmp_reference(plan, ALIGNED))

    feasible = walk(0.3)  # a normal step is fine with the same settings
    assert set(feasible.diagnostics["statuses"]) <= {"unconstrained", "DAQP_SOLVED"}
    with pytest.raises(NoSolutionFound) as caught:
        walk(1.0)
    error = caught.value
    assert error.status == "DAQP_INFEASIBLE"
    # Every link of the chain failed, and says so: daqp cold, then proxsuite.
    assert [a.split(":")[0] for a in error.attempts] == ["daqp cold", "proxsuite cold"]
    assert "PROXQP_PRIMAL_INFEASIBLE" in error.attempts[1]
    assert isinstance(error.cycle, int) and error.cycle > 0
    assert isinstance(error.problem, QpProblem)
    assert "DAQP_INFEASIBLE" in str(error) and "PRIMAL_INFEASIBLE" in str(error)


def test_empty_shrunk_polygons_raise_no_solution():
    reference = zmp_reference(example_plan(2, params=ALIGNED), ALIGNED)
    margin = ALIGNED.foot_width / 2 + 0.01  # the single-support polygons are empty
    with pytest.raises(NoSolutionFound) as caught:
        QpWalkingMpc(ALIGNED, QpParameters(zmp_margin=margin)).run(reference)
    assert caught.value.status == "DAQP_INFEASIBLE"
    assert caught.value.problem.C.shape[1] == 32


def test_double_support_shorter_than_the_period_is_refused():
    params = WalkingParameters()  # 0.02 s double support
    reference = zmp_reference(example_plan(2, params=params), params)
    with pytest.raises(ParameterError, match="double_support_time"):
        QpWalkingMpc(params, QpParameters()).run(reference)
    with pytest.raises(ParameterError, match="com_height"):
        QpWalkingMpc(WalkingParameters(com_height=0.7),
                     QpParameters(period=0.005, horizon_time=0.1)).run(reference)
    # Unconstrained, or at the sampling period, it is fine.
    QpWalkingMpc(params, QpParameters(constrained=False)).run(reference)


def test_zmp_margin_is_the_signed_distance_to_each_sample_polygon():
    reference = zmp_reference(example_plan(2, 0.2, 0.3, params=ALIGNED), ALIGNED)
    trajectory = QpWalkingMpc(ALIGNED, QpParameters()).run(reference)
    margins = zmp_margin(trajectory, reference)
    for k in range(0, reference.sample_count, 37):
        assert margins[k] == pytest.approx(signed_distance_inside(trajectory.zmp[k],
                                                                  reference.polygon(k)))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    params=st.sampled_from([ALIGNED, MISALIGNED]),
    step_count=st.integers(1, 3),
    step_length=st.floats(-0.1, 0.3),
    step_width=st.floats(0.17, 0.3),
    turn=st.floats(-0.3, 0.3),
    margin=st.floats(0.0, 0.03),
    cost=st.sampled_from(["preview", "herdt"]),
)
def test_qp_zmp_stays_inside_every_polygon_at_every_sample(params, step_count, step_length,
                                                           step_width, turn, margin, cost):
    """Key samples + acceleration bound: inside the shrunk polygon at every 5 ms sample."""
    plan = example_plan(step_count, step_length, turn, step_width, params)
    try:
        check_feasibility(plan, params)
    except FootstepError:
        assume(False)
    reference = zmp_reference(plan, params)
    qp_params = QpParameters(cost=cost, jerk_weight=1e-3, zmp_margin=margin)
    trajectory = QpWalkingMpc(params, qp_params).run(reference)
    assert zmp_margin(trajectory, reference).min() >= margin - 1e-6
    assert set(trajectory.diagnostics["statuses"]) <= {"unconstrained", "DAQP_SOLVED"}
