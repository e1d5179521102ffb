"""Condensed prediction and costs of the QP, against explicit computations."""

import numpy as np
import pytest

from mpcwalk.com.cart_table import CartTable, rollout
from mpcwalk.com.preview import augmented_system, compute_gains
from mpcwalk.com.qp.params import QpParameters
from mpcwalk.com.qp.problem import CycleData, herdt_cost, prediction, preview_cost
from mpcwalk.errors import ParameterError
from mpcwalk.params import PreviewWeights, WalkingParameters

T, ZC, G = 0.005, 0.814, 9.81


def _cycle(rng, n, state=None, previous=None):
    return CycleData(
        sample=0,
        com_state=rng.normal(size=(3, 2)) * [[0.1], [0.2], [0.5]] if state is None else state,
        previous_jerk=rng.normal(size=2) if previous is None else previous,
        zmp_reference=rng.normal(size=(n + 1, 2)) * 0.1,
        constraint_steps=np.zeros(0, dtype=int), normals=np.zeros((0, 4, 2)),
        offsets=np.zeros((0, 4)), terminal_normals=np.zeros((4, 2)),
        terminal_offsets=np.zeros(4),
    )


@pytest.mark.parametrize("m, n", [(1, 7), (4, 5), (20, 16)])
def test_prediction_matches_explicit_rollout(m, n):
    rng = np.random.default_rng(m + n)
    pred = prediction(T, m, n, ZC, G)
    state = rng.normal(size=(3, 2))
    jerks = rng.normal(size=(n, 2))
    fine_jerks = np.repeat(jerks, m, axis=0)  # piecewise constant over each MPC period
    expected = rollout(CartTable(T, ZC, G), state, fine_jerks)[1:]
    np.testing.assert_allclose(pred.predict_states(state, jerks), expected, rtol=1e-12, atol=1e-12)
    zmp = expected[:, 0] - ZC / G * expected[:, 2]
    predicted_zmp = pred.zmp_from_state @ state + pred.zmp_from_input @ jerks
    np.testing.assert_allclose(predicted_zmp, zmp, atol=1e-12)
    # MPC samples are the exact cart-table at period m T (closed form).
    coarse = rollout(CartTable(m * T, ZC, G), state, jerks)[1:]
    np.testing.assert_allclose(expected[pred.mpc_steps - 1], coarse, atol=1e-12)


def test_prediction_is_built_once():
    assert prediction(T, 20, 16, ZC, G) is prediction(T, 20, 16, ZC, G)


def test_preview_cost_value_matches_direct_sum():
    rng = np.random.default_rng(1)
    m, n = 2, 6
    pred = prediction(T, m, n, ZC, G)
    weights = PreviewWeights(state_increment_weight=(0.3, 0.2, 0.1))
    riccati = compute_gains(ZC, m * T, n * m * T, G, weights).riccati
    cost = preview_cost(pred, weights, riccati)
    cycle = _cycle(rng, n)
    jerks = rng.normal(size=(n, 2))
    variables = cost.variables(jerks, cycle.previous_jerk)
    np.testing.assert_allclose(cost.jerks(variables, cycle.previous_jerk), jerks, atol=1e-10)
    model = CartTable(m * T, ZC, G)
    total = 0.0
    for axis in range(2):
        x = rollout(model, cycle.com_state[:, axis], jerks[:, axis])
        e = x @ model.output_matrix - cycle.zmp_reference[:, axis]
        dx = np.diff(x, axis=0)
        du = np.diff(np.concatenate([[cycle.previous_jerk[axis]], jerks[:, axis]]))
        stage = weights.zmp_error_weight * e[1:n] ** 2 + np.einsum(
            "ia,ab,ib->i", dx[: n - 1], weights.state_increment_matrix, dx[: n - 1])
        end = np.concatenate([[e[n]], dx[n - 1]])
        total += stage.sum() + weights.input_increment_weight * (du**2).sum() + end @ riccati @ end
    assert cost.value(variables, cycle) == pytest.approx(total, rel=1e-9)
    np.testing.assert_allclose(cost.hessian, np.eye(n), atol=1e-9)  # whitened


def test_herdt_cost_value_matches_direct_sum():
    rng = np.random.default_rng(2)
    m, n = 5, 4
    q = QpParameters(period=m * T, horizon_time=n * m * T, cost="herdt", jerk_weight=0.3,
                     zmp_centering_weight=2.0, com_velocity_weight=0.7,
                     com_velocity_reference=(0.2, -0.1))
    pred = prediction(T, m, n, ZC, G)
    cost = herdt_cost(pred, q)
    cycle = _cycle(rng, n)
    jerks = rng.normal(size=(n, 2))
    model = CartTable(m * T, ZC, G)
    total = 0.0
    for axis in range(2):
        x = rollout(model, cycle.com_state[:, axis], jerks[:, axis])
        total += 0.3 / 2 * (jerks[:, axis] ** 2).sum()
        total += 2.0 / 2 * ((x[1:] @ model.output_matrix - cycle.zmp_reference[1:, axis]) ** 2).sum()
        total += 0.7 / 2 * ((x[1:, 1] - q.com_velocity_reference[axis]) ** 2).sum()
    assert cost.value(cost.variables(jerks, cycle.previous_jerk), cycle) == pytest.approx(total)


@pytest.mark.parametrize("n", [10, 320])
def test_unconstrained_first_increment_is_the_preview_law(n):
    """First increment of the QP = -K X(k) + sum_j F_j dp_ref(k+j) (Katayama's law)."""
    rng = np.random.default_rng(n)
    weights = PreviewWeights()
    gains = compute_gains(ZC, T, n * T, G, weights)
    pred = prediction(T, 1, n, ZC, G)
    cost = preview_cost(pred, weights, gains.riccati)
    x_now = rng.normal(size=(3, 2)) * 0.05
    u_prev = rng.normal(size=2)
    cycle = _cycle(rng, n, x_now, u_prev)
    variables = -cost.gradient(cycle)  # H = I
    jerks = cost.jerks(variables, u_prev)
    model = CartTable(T, ZC, G)
    x_prev = np.linalg.solve(model.state_matrix, x_now - np.outer(model.input_matrix, u_prev))
    k_gain = np.concatenate([[gains.ks], gains.kx])
    for axis in range(2):
        error = model.output_matrix @ x_now[:, axis] - cycle.zmp_reference[0, axis]
        augmented = np.concatenate([[error], x_now[:, axis] - x_prev[:, axis]])
        law = -k_gain @ augmented + gains.f @ np.diff(cycle.zmp_reference[:, axis])
        du = jerks[0, axis] - u_prev[axis]
        assert du == pytest.approx(law, rel=1e-8, abs=1e-8 * max(1.0, abs(law)))


def test_augmented_system_is_the_incremental_model():
    a_aug, b_aug = augmented_system(CartTable(T, ZC, G))
    assert a_aug.shape == (4, 4) and b_aug.shape == (4,)


def test_parameters_are_validated():
    with pytest.raises(ParameterError, match="period"):
        QpParameters(period=0.0123).samples_per_period(WalkingParameters().sampling_period)
    with pytest.raises(ParameterError, match="horizon_time"):
        QpParameters(period=0.1, horizon_time=1.65)
    with pytest.raises(ParameterError, match="cost"):
        QpParameters(cost="lqr")
    with pytest.raises(ParameterError, match="terminal"):
        QpParameters(terminal="somewhere")
    with pytest.raises(ParameterError, match="zmp_margin"):
        QpParameters(zmp_margin=-0.01)
    assert QpParameters().samples_per_period(0.005) == 20
    assert QpParameters().period_count == 16
