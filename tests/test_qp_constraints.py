"""Support-polygon rows, key samples and terminal conditions, against explicit rollouts."""

from dataclasses import replace

import numpy as np
import pytest

from mpcwalk.com.cart_table import CartTable, rollout
from mpcwalk.com.mpc import QpParameters, QpState, QpWalkingMpc, example_plan
from mpcwalk.com.qp.constraints import PolygonTable
from mpcwalk.errors import NoSolutionFound
from mpcwalk.geometry import halfplanes, signed_distance_inside
from mpcwalk.params import WalkingParameters
from mpcwalk.steps.reference import zmp_reference

PARAMS = WalkingParameters(single_support_time=0.7, double_support_time=0.1, final_phase_time=1.0)


def _reference(turn=0.3):
    return zmp_reference(example_plan(3, 0.2, turn, params=PARAMS), PARAMS)


def _rollout_fine(controller, state, jerks):
    fine = np.repeat(jerks, controller.cycle_samples, axis=0)
    return rollout(CartTable(PARAMS.sampling_period, PARAMS.com_height), state, fine)


def test_polygon_table_matches_halfplanes():
    reference = _reference()
    table = PolygonTable.from_reference(reference)
    for index, phase in enumerate(reference.schedule.phases):
        normals, offsets = halfplanes(phase.polygon)
        count = len(offsets)
        np.testing.assert_allclose(table.normals[index, :count], normals)
        np.testing.assert_allclose(table.offsets[index, :count], offsets)
        assert np.all(np.isinf(table.offsets[index, count:]))


def test_degenerate_polygon_raises_no_solution():
    reference = _reference()
    phases = list(reference.schedule.phases)
    phases[3] = replace(phases[3], polygon=np.array([[0.0, 0.0], [0.1, 0.0], [0.2, 0.0]]))
    broken = replace(reference, schedule=replace(reference.schedule, phases=tuple(phases)))
    with pytest.raises(NoSolutionFound) as caught:
        QpWalkingMpc(PARAMS, QpParameters()).run(broken)
    assert caught.value.status == "DEGENERATE_POLYGON"
    assert caught.value.problem is not None


@pytest.mark.parametrize("sampling", ["key_samples", "every_sample", "mpc_samples"])
@pytest.mark.parametrize("cost", ["preview", "herdt"])
def test_zmp_rows_match_rollout(sampling, cost):
    rng = np.random.default_rng(0)
    reference = _reference()
    controller = QpWalkingMpc(PARAMS, QpParameters(constraint_sampling=sampling, cost=cost,
                                                   zmp_margin=0.01))
    state = QpState(rng.normal(size=(3, 2)) * 0.05, rng.normal(size=2), sample=300)
    cycle = controller.cycle_data(state, reference)
    problem = controller.condensed.build(cycle)
    jerks = rng.normal(size=(controller.period_count, 2))
    z = controller.condensed.cost.variables(jerks, state.previous_jerk).T.reshape(-1)
    np.testing.assert_allclose(controller.condensed.jerks(z, cycle), jerks, atol=1e-9)
    states = _rollout_fine(controller, state.com_state, jerks)
    zmp = states[:, 0] - PARAMS.zmp_to_com_ratio * states[:, 2]
    edges = cycle.normals.shape[1]
    rows = problem.C @ z - problem.u
    zmp_part = rows[: len(cycle.constraint_steps) * edges].reshape(-1, edges)
    expected = np.einsum("sed,sd->se", cycle.normals, zmp[cycle.constraint_steps]) - cycle.offsets
    valid = np.isfinite(cycle.offsets)
    np.testing.assert_allclose(zmp_part[valid], expected[valid], atol=1e-9)
    # Offsets are the polygons' shrunk by at least the margin.
    samples = state.sample + cycle.constraint_steps[valid.any(axis=1)]
    assert np.all(np.diff(cycle.constraint_steps[valid.any(axis=1)]) > 0)
    for sample, normals, offsets in zip(samples, cycle.normals[valid.any(axis=1)],
                                        cycle.offsets[valid.any(axis=1)]):
        polygon_normals, polygon_offsets = halfplanes(reference.polygon(sample))
        count = len(polygon_offsets)
        np.testing.assert_allclose(normals[:count], polygon_normals)
        assert np.all(offsets[:count] <= polygon_offsets - 0.01 + 1e-12)
    if controller.sampler.bounds_acceleration:  # two-sided rows on c'' at the MPC samples
        n = controller.period_count
        start = len(cycle.constraint_steps) * edges
        values = problem.C[start: start + 2 * n] @ z
        acc = states[controller.prediction.mpc_steps, 2, :].T.reshape(-1)
        upper = problem.u[start: start + 2 * n]
        np.testing.assert_allclose(values - upper, acc - cycle.acceleration_limit, atol=1e-9)


def test_key_samples_cover_phase_ends_and_mpc_samples():
    reference = _reference()
    controller = QpWalkingMpc(PARAMS, QpParameters())
    starts = np.array([p.start_sample for p in reference.schedule.phases])
    for sample in range(0, reference.sample_count, 20):
        steps = controller.sampler.steps(sample, starts)
        assert set(controller.prediction.mpc_steps) <= set(steps)
        for start in starts[(starts > sample) & (starts <= sample + 320)]:
            assert start - sample in steps
            if start - sample - 1 >= 1:
                assert start - sample - 1 in steps
        # Between two consecutive key samples with samples in between, the phase is constant.
        last = reference.sample_count - 1
        for a, b in zip(steps[:-1], steps[1:]):
            if b - a >= 2:
                span = reference.phase_index[np.minimum(np.arange(sample + a, sample + b + 1), last)]
                assert np.all(span == span[0])
    # The shrink is (|n_x| + |n_y|) a_max dt^2 / 8 with dt = 0.05 s for the defaults.
    coefficients = controller.sampler.margin_coefficients(np.arange(10, 330, 10))
    np.testing.assert_allclose(coefficients, 0.01**2 / 8 * 25)


def test_chord_bound_between_key_samples():
    """The ZMP between two key samples deviates from the chord by at most a_max dt^2 / 8."""
    rng = np.random.default_rng(3)
    model = CartTable(PARAMS.sampling_period, PARAMS.com_height)
    for _ in range(20):
        state = rng.normal(size=3) * [0.0, 0.3, 2.0]
        jerk = rng.normal() * 30
        states = rollout(model, state, np.full(10, jerk))
        zmp = states[:, 0] - PARAMS.zmp_to_com_ratio * states[:, 2]
        chord = np.linspace(zmp[0], zmp[-1], 11)
        bound = np.abs(states[:, 2]).max() * (10 * PARAMS.sampling_period) ** 2 / 8
        assert np.all(np.abs(zmp - chord) <= bound + 1e-12)


@pytest.mark.parametrize("terminal", ["capture_point", "stop"])
def test_terminal_rows_match_rollout(terminal):
    rng = np.random.default_rng(4)
    reference = _reference()
    controller = QpWalkingMpc(PARAMS, QpParameters(terminal=terminal))
    state = QpState(rng.normal(size=(3, 2)) * 0.05, rng.normal(size=2), sample=200)
    cycle = controller.cycle_data(state, reference)
    problem = controller.condensed.build(cycle)
    jerks = rng.normal(size=(controller.period_count, 2))
    z = controller.condensed.cost.variables(jerks, state.previous_jerk).T.reshape(-1)
    end = _rollout_fine(controller, state.com_state, jerks)[-1]
    if terminal == "stop":
        np.testing.assert_allclose(problem.A @ z - problem.b, end[1:3].T.reshape(-1), atol=1e-9)
    else:
        omega = np.sqrt(PARAMS.gravity / PARAMS.com_height)
        dcm = end[0] + end[1] / omega
        rows = problem.C[-cycle.terminal_normals.shape[0]:] @ z - problem.u[-len(cycle.terminal_offsets):]
        valid = np.isfinite(cycle.terminal_offsets)
        np.testing.assert_allclose(rows[valid], (cycle.terminal_normals @ dcm
                                                 - cycle.terminal_offsets)[valid], atol=1e-9)
        last = reference.polygon(min(200 + 320, reference.sample_count - 1))
        inside = signed_distance_inside(dcm, last) >= 0
        assert inside == bool(np.all(rows[valid] <= 0))
