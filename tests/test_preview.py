"""Preview gains and controller against independent computations."""

import numpy as np
import pytest

from mpcwalk.com.cart_table import CartTable, rollout
from mpcwalk.com.gains_file import (
    gains_from_ini,
    gains_from_json,
    gains_to_ini,
    gains_to_json,
    load_gains,
    save_gains,
)
from mpcwalk.com.preview import PreviewController, compute_gains
from mpcwalk.errors import GainsFileError, ParameterError
from mpcwalk.params import PreviewWeights
from mpcwalk.steps.reference import zmp_reference

from .cases import seed_corrected_plan, straight_plan


def riccati_by_iteration(a, b, q, r, iterations=200000, tolerance=1e-13):
    """Iterate the Riccati difference equation to its fixed point (no scipy)."""
    p = q.copy()
    for _ in range(iterations):
        s = r + b @ p @ b
        k = (b @ p @ a) / s
        p_next = a.T @ p @ a - np.outer(a.T @ p @ b, k) + q
        if np.max(np.abs(p_next - p)) <= tolerance * np.max(np.abs(p_next)):
            return p_next
        p = p_next
    raise AssertionError("Riccati iteration did not converge")


def augmented(model):
    a, b, c = model.state_matrix, model.input_matrix, model.output_matrix
    a_aug = np.block([[np.ones((1, 1)), (c @ a)[None, :]], [np.zeros((3, 1)), a]])
    b_aug = np.concatenate([[c @ b], b])
    return a_aug, b_aug


def iterated_problem(period, height, r=1e-6):
    """Augmented matrices, stage weight and the Riccati solution by plain iteration."""
    a_aug, b_aug = augmented(CartTable(period, height))
    q = np.diag([1.0, 0.0, 0.0, 0.0])
    return a_aug, b_aug, q, r, riccati_by_iteration(a_aug, b_aug, q, r)


@pytest.mark.parametrize("period,height,preview", [(0.005, 0.814, 1.6), (0.01, 0.7, 1.0)])
def test_gains_equal_riccati_iteration(period, height, preview):
    gains = compute_gains(height, period, preview)
    a_aug, b_aug, q, r, p = iterated_problem(period, height)
    s = r + b_aug @ p @ b_aug
    k = (b_aug @ p @ a_aug) / s
    np.testing.assert_allclose(gains.riccati, p, rtol=1e-9, atol=0)
    np.testing.assert_allclose(gains.ks, k[0], rtol=1e-9)
    np.testing.assert_allclose(gains.kx, k[1:], rtol=1e-9)
    assert gains.f[0] == pytest.approx(gains.ks, rel=1e-12)  # F_1 = Ks (seed sign convention)
    assert gains.ks > 0


def test_preview_gains_equal_finite_horizon_problem():
    """F_j is the first increment of the N-step problem with the Riccati terminal cost.

    The problem is solved as one batch least-squares over the N increments, for a unit step of
    the reference increment at sample j (everything else zero): the optimal first increment is
    F_j. The Riccati matrix comes from the plain iteration, not from scipy.
    """
    period, height, preview = 0.01, 0.814, 0.8
    gains = compute_gains(height, period, preview)
    a_aug, b_aug, q, r, p = iterated_problem(period, height)
    n = gains.preview_samples
    # X(i) = sum_{m<i} A^(i-1-m) (B du(m) + w(m)), X(0) = 0; cost sum_{i=1}^{n-1} X'QX + X(n)'PX(n) + r du^2
    powers = [np.eye(4)]
    for _ in range(n):
        powers.append(a_aug @ powers[-1])
    # Map from du (n,) and w (n, 4 stacked) to X(1..n)
    gu = np.zeros((n, 4, n))
    gw = np.zeros((n, 4, 4 * n))
    for i in range(1, n + 1):
        for m in range(i):
            gu[i - 1, :, m] = powers[i - 1 - m] @ b_aug
            gw[i - 1, :, 4 * m : 4 * m + 4] = powers[i - 1 - m]
    weights = [q] * (n - 1) + [p]
    hessian = r * np.eye(n)
    cross = np.zeros((n, 4 * n))
    for i in range(n):
        hessian += gu[i].T @ weights[i] @ gu[i]
        cross += gu[i].T @ weights[i] @ gw[i]
    first_row = -np.linalg.solve(hessian, cross)[0]  # du(0) as a linear map of w
    # A unit reference increment at sample j enters as w(j-1) = -[1, 0, 0, 0].
    f_batch = np.array([-first_row[4 * (j - 1)] for j in range(1, n + 1)])
    np.testing.assert_allclose(gains.f, f_batch, rtol=1e-7, atol=1e-9 * abs(gains.f).max())


def test_gains_file_round_trip(tmp_path):
    gains = compute_gains()
    for suffix in (".ini", ".json"):
        path = tmp_path / f"gains{suffix}"
        save_gains(gains, path)
        loaded = load_gains(path, 0.814, 0.005, 1.6)
        np.testing.assert_array_equal(loaded.kx, gains.kx)
        np.testing.assert_array_equal(loaded.f, gains.f)
        assert loaded.ks == gains.ks
    assert gains_from_ini(gains_to_ini(gains)).preview_samples == 320
    assert gains_from_json(gains_to_json(gains)).preview_samples == 320


def test_gains_file_for_other_parameters_is_rejected(tmp_path):
    path = tmp_path / "gains.ini"
    save_gains(compute_gains(com_height=0.75), path)
    with pytest.raises(GainsFileError, match="com_height"):
        load_gains(path, 0.814, 0.005, 1.6)
    save_gains(compute_gains(preview_time=0.8), path)
    with pytest.raises(GainsFileError, match="preview_time"):
        load_gains(path, 0.814, 0.005, 1.6)


@pytest.mark.parametrize(
    "text,match",
    [
        ("0.814\n0.005\n", "expected 6"),
        ("0.814\n0.005\n1.6\n1 2\n3\n" + " 1" * 320, "Kx"),
        ("0.814\n0.005\n1.6\n1 2 3\n3\n" + " 1" * 319, "320"),
        ("0.814\n0.005\n1.6\n1 x 3\n3\n" + " 1" * 320, "numbers"),
    ],
)
def test_malformed_gains_files(text, match):
    with pytest.raises(GainsFileError, match=match):
        gains_from_ini(text)


def test_bad_gain_parameters():
    with pytest.raises(ParameterError, match="preview_time"):
        compute_gains(preview_time=1.6012)
    with pytest.raises(ParameterError, match="com_height"):
        compute_gains(com_height=float("nan"))


def test_rollout_reproduces_trajectory():
    reference = zmp_reference(seed_corrected_plan())
    trajectory = PreviewController(compute_gains()).run(reference)
    model = CartTable(0.005, 0.814)
    initial = np.stack([trajectory.com_position[0, :2], trajectory.com_velocity[0, :2],
                        trajectory.com_acceleration[0, :2]])
    states = rollout(model, initial, trajectory.jerk)
    np.testing.assert_allclose(states[:-1, 0, :], trajectory.com_position[:, :2], atol=1e-12)
    np.testing.assert_allclose(states[:-1, 1, :], trajectory.com_velocity[:, :2], atol=1e-12)
    np.testing.assert_allclose(states[:-1, 2, :], trajectory.com_acceleration[:, :2], atol=1e-12)


def test_streaming_equals_whole_trajectory():
    reference = zmp_reference(seed_corrected_plan())
    controller = PreviewController(compute_gains())
    whole = controller.run(reference)
    n = controller.preview_samples
    padded = reference.padded_zmp(n)
    state = controller.initial_state(reference.zmp[0])
    positions = []
    for k in range(reference.sample_count):
        positions.append(state.com_state[0].copy())
        state, _ = controller.step(state, padded[k : k + n + 1])
    np.testing.assert_allclose(np.array(positions), whole.com_position[:, :2], rtol=0, atol=1e-12)


def test_robot_at_rest_stays_at_rest_away_from_origin():
    """A plan far from the origin: the integral state absorbs the law's summation constant."""
    plan = straight_plan(steps=0, x=3.0, y=-2.0)
    reference = zmp_reference(plan)
    trajectory = PreviewController(compute_gains()).run(reference)
    np.testing.assert_allclose(trajectory.com_position[:, :2], reference.zmp, atol=1e-9)


def _tracking_errors(preview_time):
    reference = zmp_reference(straight_plan(steps=3))
    from dataclasses import replace

    params = replace(reference.params, preview_time=preview_time)
    reference = zmp_reference(reference.schedule.plan, params)
    trajectory = PreviewController(compute_gains(preview_time=preview_time)).run(reference)
    return np.abs(trajectory.zmp - trajectory.zmp_reference), trajectory


def test_longer_preview_tracks_better():
    """The seed's Figures 2.6 and 2.8: 0.8 s of preview undershoots in x and overshoots in y."""
    error_long, _ = _tracking_errors(1.6)
    error_short, short = _tracking_errors(0.8)
    rms_long = np.sqrt((error_long**2).mean(axis=0))
    rms_short = np.sqrt((error_short**2).mean(axis=0))
    assert np.all(rms_short > 1.5 * rms_long), (rms_short, rms_long)
    # Overshoot in y: the short preview's ZMP goes past the foot centre laterally.
    plan = short.params
    assert np.abs(short.zmp[:, 1]).max() > plan.feet_spacing / 2 + 0.005


def test_com_settles_at_the_end():
    reference = zmp_reference(seed_corrected_plan())
    trajectory = PreviewController(compute_gains()).run(reference)
    np.testing.assert_allclose(trajectory.com_position[-1, :2], reference.zmp[-1], atol=2e-3)
    assert np.linalg.norm(trajectory.com_velocity[-1]) < 0.01


def test_weights_are_validated():
    with pytest.raises(ParameterError, match="input_increment_weight"):
        PreviewWeights(input_increment_weight=0.0)
    with pytest.raises(ParameterError, match="state_increment_weight"):
        PreviewWeights(state_increment_weight=(1.0, -1.0, 0.0))
