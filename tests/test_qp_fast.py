"""The exact unconstrained shortcut, the numba kernels, the default daqp back end and its chain."""

from dataclasses import replace

import daqp
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import mpcwalk.com.qp.active_set as active_set
from mpcwalk.bench.walks import constrained_walks, run_walk
from mpcwalk.com.mpc import QpParameters, QpState, QpWalkingMpc, compare_generators, example_plan
from mpcwalk.com.qp.affine import CycleBuffers, evaluate_numpy
from mpcwalk.params import WalkingParameters
from mpcwalk.steps.reference import zmp_reference

ALIGNED = WalkingParameters(single_support_time=0.7, double_support_time=0.1, final_phase_time=1.0)
REFERENCE = zmp_reference(example_plan(3, 0.2, 0.2, params=ALIGNED), ALIGNED)
SETTINGS = {
    "default": QpParameters(),
    "herdt capture point": QpParameters(cost="herdt", jerk_weight=1e-3, zmp_margin=0.02,
                                        terminal="capture_point"),
}
CONTROLLERS = {key: {shortcut: QpWalkingMpc(ALIGNED, replace(value, unconstrained_shortcut=shortcut))
                     for shortcut in (True, False)} for key, value in SETTINGS.items()}


def _random_state(data, reference):
    sample = data.draw(st.integers(0, reference.sample_count - 1))
    position = reference.zmp[sample] + np.array(data.draw(st.tuples(*[st.floats(-0.04, 0.04)] * 2)))
    velocity = np.array(data.draw(st.tuples(*[st.floats(-0.3, 0.3)] * 2)))
    acceleration = np.array(data.draw(st.tuples(*[st.floats(-1.5, 1.5)] * 2)))
    jerk = np.array(data.draw(st.tuples(*[st.floats(-5.0, 5.0)] * 2)))
    return QpState(np.stack([position, velocity, acceleration]), jerk, sample)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data(), key=st.sampled_from(sorted(SETTINGS)),
       step=st.floats(0.05, 0.3), turn=st.floats(-0.3, 0.3))
def test_shortcut_on_and_off_agree_and_the_shortcut_satisfies_every_row(data, key, step, turn):
    reference = zmp_reference(example_plan(2, step, turn, params=ALIGNED), ALIGNED)
    state = _random_state(data, reference)
    on, off = CONTROLLERS[key][True], CONTROLLERS[key][False]
    on.reset(), off.reset()
    try:
        with_shortcut = on.solve(state, reference)
    except Exception as error:  # an infeasible random state: both must say so
        with pytest.raises(type(error)):
            off.solve(state, reference)
        return
    without = off.solve(state, reference)
    assert without.status != "unconstrained"
    scale = max(1.0, float(np.abs(without.jerks).max()))
    assert np.abs(with_shortcut.jerks - without.jerks).max() <= 1e-9 * scale
    # The independent builder's rows (mpcwalk.com.qp.condensed) hold at the returned solution.
    problem = on.condensed.build(on.cycle_data(state, reference))
    if with_shortcut.status == "unconstrained":
        assert problem.primal_residual(with_shortcut.x) <= 1e-9
        # ... and it is the unconstrained minimiser, from a dense solve of the cost alone.
        expected = on.condensed.unconstrained_jerks(on.cycle_data(state, reference))
        assert np.abs(with_shortcut.jerks - expected).max() <= 1e-9 * scale
    else:
        assert problem.primal_residual(with_shortcut.x) <= 1e-7


@pytest.mark.parametrize("key", sorted(SETTINGS))
def test_numba_kernels_agree_with_the_numpy_reference(key):
    controller = CONTROLLERS[key][True]
    trajectory = QpWalkingMpc(ALIGNED, SETTINGS[key]).run(REFERENCE)
    controller.solve(QpState(np.zeros((3, 2)), np.zeros(2), 0), REFERENCE)  # sizes the buffers
    rng = np.random.default_rng(3)
    mpc = QpWalkingMpc(ALIGNED, replace(SETTINGS[key], kernel="numpy"))
    mpc.solve(QpState(np.zeros((3, 2)), np.zeros(2), 0), REFERENCE)
    for sample in range(0, REFERENCE.sample_count, 37):
        state = np.stack([trajectory.com_position[sample, :2], trajectory.com_velocity[sample, :2],
                          trajectory.com_acceleration[sample, :2]]) + rng.normal(0, 0.05, (3, 2))
        jerk = rng.normal(0, 1.0, 2)
        d = rng.normal(0, 1.0, 2 * controller.fast.affine.period_count)
        results = []
        for controller_ in (controller, mpc):
            smallest = controller_.fast.evaluate(sample, state, jerk, REFERENCE.zmp,
                                                 controller_.polygon_table(REFERENCE),
                                                 *_layout_arrays(controller_, REFERENCE))
            buffers = controller_.fast.buffers
            count = int(buffers.scalars[0])
            fast = controller_.fast
            total = fast.fill_rows(sample, controller_.polygon_table(REFERENCE).normals)
            rows = fast.rows
            values = np.zeros(total)
            if controller_ is mpc:  # the numpy reference writes every row
                matrix, values = rows.rows[:total].copy(), rows.rows[:total] @ d
            else:  # the compiled path never forms C: its subset and C d must be the same
                matrix = np.zeros((total, len(d)))
                fast.subset(np.arange(total), matrix)
                fast.values(d, values)
            results.append((smallest, buffers, count, total, matrix, values,
                            rows.upper[:total].copy(), rows.lower[:total].copy(),
                            rows.keys[:total].copy()))
        (a, ba, ca, ta, *ra), (b, bb, cb, tb, *rb) = results
        assert ca == cb and ta == tb
        assert a == pytest.approx(b, abs=1e-12)
        np.testing.assert_array_equal(ba.steps[:ca], bb.steps[:cb])
        for name in ("variables", "jerks", "fine", "acceleration_slack", "capture_slack"):
            np.testing.assert_allclose(getattr(ba, name), getattr(bb, name), rtol=0, atol=1e-12)
        np.testing.assert_allclose(ba.slack[:ca], bb.slack[:cb], rtol=0, atol=1e-12)
        for x, y in zip(ra, rb):
            np.testing.assert_allclose(x, y, rtol=0, atol=1e-12)


def _layout_arrays(controller, reference):
    starts = np.array([phase.start_sample for phase in reference.schedule.phases])
    table = controller.polygon_table(reference)
    return starts, np.abs(table.normals).sum(axis=2)


def test_numpy_evaluation_matches_an_explicit_rollout():
    """The affine maps against the prediction matrices: jerks, then the exact integration."""
    controller = QpWalkingMpc(ALIGNED, QpParameters(kernel="numpy"))
    state = QpState(np.array([[0.01, 0.0], [0.1, -0.05], [0.2, 0.1]]), np.array([0.3, -0.2]), 100)
    solution = controller.solve(state, REFERENCE)
    edges = controller.polygon_table(REFERENCE).edge_count
    affine, buffers = controller.fast.affine, CycleBuffers.allocate(controller.fast.affine, 64, edges)
    evaluate_numpy(affine, 100, state.com_state, state.previous_jerk, REFERENCE.zmp,
                   controller.polygon_table(REFERENCE), *_layout_arrays(controller, REFERENCE), buffers)
    predicted = controller.prediction.predict_states(state.com_state, solution.jerks)
    count = int(buffers.scalars[0])
    steps = buffers.steps[:count]
    zmp = predicted[steps - 1, 0] - ALIGNED.zmp_to_com_ratio * predicted[steps - 1, 2]
    np.testing.assert_allclose(buffers.zmp[:count], zmp, atol=1e-10)
    np.testing.assert_allclose(buffers.fine, predicted[: controller.cycle_samples], atol=1e-10)


def _constrained_cycles(walk, count=None):
    cycles = []

    def record(state, output):
        if output.status != "unconstrained":
            cycles.append((state, output))

    controller = QpWalkingMpc(walk.params, walk.qp_params)
    run_walk(controller, walk, record)
    return controller, cycles[:count] if count else cycles


def _qpoases_on_the_condensed_qp(controller, cycles, reference):
    """casadi's qpOASES (dense) on every cycle's condensed QP, one solver padded to the most rows.

    The condensed QP (:mod:`mpcwalk.com.qp.condensed`: ``H``, ``g``, ``C`` formed explicitly) is
    not what the default back end solves (the compiled affine maps and the deviation QP).
    """
    import casadi

    problems = [controller.condensed.build(controller.cycle_data(state, reference))
                for state, _ in cycles]
    n, rows = problems[0].H.shape[0], max(len(problem.u) for problem in problems)
    assert all(len(problem.b) == 0 for problem in problems)
    solver = casadi.conic("check", "qpoases", {"h": casadi.Sparsity.dense(n, n),
                                               "a": casadi.Sparsity.dense(rows, n)},
                          {"printLevel": "none", "sparse": False, "terminationTolerance": 1e-12})
    for (state, _), problem in zip(cycles, problems):
        c, lower, upper = np.zeros((rows, n)), np.full(rows, -np.inf), np.full(rows, np.inf)
        c[: len(problem.u)], lower[: len(problem.l)], upper[: len(problem.u)] = (
            problem.C, problem.l, problem.u)
        result = solver(h=problem.H, g=problem.g, a=c, lba=lower, uba=upper)
        assert solver.stats()["success"], (state.cycle, solver.stats()["return_status"])
        yield controller.condensed.jerks(np.asarray(result["x"]).ravel(),
                                         controller.cycle_data(state, reference))


@pytest.mark.parametrize("walk", constrained_walks(), ids=lambda walk: walk.name)
def test_every_constrained_cycle_agrees_with_proxsuite_and_casadi(walk):
    """Every constrained cycle: proxsuite, and casadi's qpOASES on the condensed QP, to 1e-7.

    casadi's independent multiple-shooting formulation (:mod:`mpcwalk.com.qp.casadi_backend`)
    also solves every cycle of the small QPs' walk, and the cycle with the most active rows of
    the large QPs' one (it builds one sparse qpOASES solver per constraint layout: about 10 s a
    cycle at 160 variables).
    """
    controller, cycles = _constrained_cycles(walk)
    assert len(cycles) >= 5
    long_walk = controller.condensed.variable_count > 100
    # proxsuite at its default 1e-9 agrees to 6e-9 (relative) on the large QPs' cycles; at
    # 1e-10 it reaches its iteration limit there. On the small ones it is asked for 1e-11.
    proxsuite = {"eps_abs": 1e-9} if long_walk else {"eps_abs": 1e-11, "max_iter": 100_000}
    others = {name: QpWalkingMpc(walk.params, replace(walk.qp_params, solver=name,
                                                      unconstrained_shortcut=False,
                                                      fallback_solver="none", **extra))
              for name, extra in (("proxsuite", proxsuite),
                                  ("casadi", {"casadi_plugin": "qpoases"}))}
    shooting = range(len(cycles))
    if long_walk:  # casadi's qrqp fails on some of these cycles: its bundled qpOASES is used
        shooting = [max(range(len(cycles)), key=lambda index: cycles[index][1].active_rows)]
    condensed = _qpoases_on_the_condensed_qp(controller, cycles, walk.reference)
    for index, ((state, output), qpoases_jerks) in enumerate(zip(cycles, condensed)):
        expected = output.jerks[0]
        scale = max(1.0, float(np.abs(output.jerks).max()))
        assert np.abs(qpoases_jerks[0] - expected).max() <= 1e-7 * scale, ("qpoases", state.cycle)
        for name, other in others.items():
            if name == "casadi" and index not in shooting:
                continue
            other.reset()
            solution = other.solve(state, walk.reference)
            assert np.abs(solution.jerks[0] - expected).max() <= 1e-7 * scale, (name, state.cycle)


def test_numpy_reference_loop_agrees_with_the_compiled_one_on_the_pushed_walk():
    """kernel='numpy' (rows formed, numpy constraint generation) against the compiled loop."""
    walk = constrained_walks()[0]
    compiled, cycles = _constrained_cycles(walk)
    reference = QpWalkingMpc(walk.params, replace(walk.qp_params, kernel="numpy"))
    for state, output in cycles:
        reference.reset()
        solution = reference.solve(state, walk.reference)
        assert solution.status == "DAQP_SOLVED" and solution.attempts == ("daqp cold: DAQP_SOLVED",)
        scale = max(1.0, float(np.abs(output.jerks).max()))
        assert np.abs(solution.jerks[0] - output.jerks[0]).max() <= 1e-9 * scale, state.cycle
        assert solution.active_rows == output.active_rows, state.cycle


def test_fallback_chain_survives_a_wrong_warm_solve_and_a_false_infeasible_cold_one(monkeypatch):
    walk = constrained_walks()[0]
    expected = {state.cycle: output for state, output in _constrained_cycles(walk)[1]}
    real_solve, real_init = active_set.DeviationSolver.solve, active_set.DeviationSolver.__init__
    current, injected = {"warm": False, "attempt": 0, "failing": -1}, []

    def solve(self, buffers, total, warm, ops=None):
        current["warm"] = warm
        current["attempt"] += 1
        return real_solve(self, buffers, total, warm, ops)

    def init(self, *args, **kwargs):
        real_init(self, *args, **kwargs)

        def failing(h, f, a, upper, lower, sense, **settings):
            x, value, flag, info = daqp.solve(h, f, a, upper, lower, sense, **settings)
            attempt = current["attempt"]
            if current["warm"] and (not injected or attempt == current["failing"]):
                if not injected:  # the first warm solve: wrong multipliers, flagged solved
                    injected.append("warm")
                    current["failing"] = attempt
                return x, value, 1, {**info, "lam": np.asarray(info["lam"]) + 1.0}
            if injected[:1] == ["warm"] and attempt == current["failing"] + 1:
                if injected == ["warm"]:  # the cold solve of the same cycle: a false infeasible
                    injected.append("cold")
                return x, value, -1, info
            return x, value, flag, info

        self.solve_function = failing

    monkeypatch.setattr(active_set.DeviationSolver, "solve", solve)
    monkeypatch.setattr(active_set.DeviationSolver, "__init__", init)
    controller = QpWalkingMpc(walk.params, walk.qp_params)
    outputs = run_walk(controller, walk)
    assert injected == ["warm", "cold"]
    failed = [index for index, output in enumerate(outputs) if output.fell_back]
    assert len(failed) == 1
    output = outputs[failed[0]]
    assert output.attempts[0].startswith("daqp warm: DAQP_SOLVED (stationarity residual")
    assert output.attempts[1].startswith("daqp cold: DAQP_INFEASIBLE")
    assert output.attempts[2] == "proxsuite cold: PROXQP_SOLVED"
    assert len(output.attempts) == 3 and output.status == "PROXQP_SOLVED"
    reference = expected[failed[0]].jerks[0]
    assert np.abs(output.jerks[0] - reference).max() <= 1e-6 * max(1.0, np.abs(reference).max())
    assert controller.describe()["fallback_solvers"] == ["proxsuite"]


@pytest.mark.parametrize("solver", ["daqp", "proxsuite", "casadi", "daqp-direct", "qpsolvers:daqp",
                                    "quadprog", "osqp", "piqp", "clarabel", "proxqp"])
def test_every_back_end_matches_preview_control_on_the_unconstrained_walk(solver):
    """Period = sampling period (0.02 s), horizon = preview time, no rows, the solver called."""
    params = WalkingParameters(sampling_period=0.02, preview_time=0.8, final_phase_time=0.5)
    reference = zmp_reference(example_plan(3, 0.2, 0.3, params=params), params)
    qp_params = QpParameters(period=0.02, horizon_time=0.8, constrained=False, solver=solver,
                             unconstrained_shortcut=False, fallback_solver="none")
    metrics, (_, qp) = compare_generators(reference, qp_params, return_trajectories=True)
    assert metrics["com_max_difference"] <= 1e-9, solver
    assert "unconstrained" not in qp.diagnostics["statuses"]
