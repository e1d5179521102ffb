"""The softened QP (mpcwalk.com.qp.soft) against independent solutions of the hard problem."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linprog, minimize

from mpcwalk.com.mpc import QpParameters, QpWalkingMpc, example_violating_plan
from mpcwalk.com.qp.soft import soft_cycle_jerks, solve_soft
from mpcwalk.errors import ParameterError
from mpcwalk.steps.reference import zmp_reference


def cycle(offset_y: float, velocity_y: float = 0.0, sample: int = 200):
    plan, params = example_violating_plan()
    reference = zmp_reference(plan, params)
    mpc = QpWalkingMpc(params, QpParameters(period=0.02, horizon_time=0.8))
    trajectory = mpc.run(reference)
    state = mpc.initial_state(trajectory.com_position[sample, :2])
    com = np.array([trajectory.com_position[sample, :2], trajectory.com_velocity[sample, :2],
                    trajectory.com_acceleration[sample, :2]])
    com[0, 1] += offset_y
    com[1, 1] += velocity_y
    state = type(state)(com, np.zeros(2), sample, sample // mpc.cycle_samples)
    data = mpc.cycle_data(state, reference)
    return mpc, state, reference, data, mpc.condensed.build(data)


def hard_solution(problem):
    """The hard QP by scipy's SLSQP (an independent solver), from zero."""
    rows = np.isfinite(problem.u)
    C, u = problem.C[rows], problem.u[rows]
    low = np.isfinite(problem.l)
    D, lo = problem.C[low], problem.l[low]
    constraints = [{"type": "ineq", "fun": lambda z: u - C @ z, "jac": lambda z: -C},
                   {"type": "ineq", "fun": lambda z: D @ z - lo, "jac": lambda z: D}]
    if len(problem.b):
        constraints.append({"type": "eq", "fun": lambda z: problem.A @ z - problem.b})
    return minimize(lambda z: 0.5 * z @ problem.H @ z + problem.g @ z, np.zeros(len(problem.g)),
                    jac=lambda z: problem.H @ z + problem.g, method="SLSQP", constraints=constraints,
                    options={"maxiter": 500, "ftol": 1e-14})


def test_feasible_cycle_gives_the_hard_solution():
    _, _, _, _, problem = cycle(0.0)
    soft = solve_soft(problem)
    assert soft.violation < 1e-7
    hard = hard_solution(problem)
    assert hard.success, hard.message
    cost = lambda z: 0.5 * z @ problem.H @ z + problem.g @ z  # noqa: E731
    assert cost(soft.x) == pytest.approx(cost(hard.x), rel=1e-6, abs=1e-9)
    np.testing.assert_allclose(soft.x, hard.x, atol=1e-4 * max(1.0, np.abs(hard.x).max()))


def penalised(problem, z, penalty):
    """``1/2 z'Hz + g'z + penalty * (total violation of the inequality rows by z)``."""
    cz = problem.C @ z
    violation = np.where(np.isfinite(problem.u), np.maximum(cz - problem.u, 0.0), 0.0).sum() + \
        np.where(np.isfinite(problem.l), np.maximum(problem.l - cz, 0.0), 0.0).sum()
    return 0.5 * z @ problem.H @ z + problem.g @ z + penalty * violation, violation


def test_infeasible_cycle_gives_the_penalised_optimum():
    """A CoM 3 cm and 0.6 m/s off sideways: no jerk keeps the ZMP in the polygons. The soft QP's
    answer minimises cost + penalty x violation (the same problem by clarabel, an interior-point
    solver), and its violation is within cost / penalty of the least one (an LP by HiGHS)."""
    import qpsolvers

    from mpcwalk.com.qp.soft import DEFAULT_PENALTY

    mpc, state, reference, data, problem = cycle(0.03, 0.6)
    rows = np.flatnonzero(np.isfinite(problem.u))
    assert np.isfinite(problem.u[np.isfinite(problem.l)]).all()  # l only on rows with a u
    n, m = len(problem.g), len(rows)
    two_sided = np.flatnonzero(np.isfinite(problem.l))
    # Epigraph form for both solvers: C z - s <= u, -C z - s <= -l (rows with a finite l), s >= 0.
    G = np.vstack([np.hstack([problem.C[rows], -np.eye(m)]),
                   np.hstack([-problem.C[two_sided], -np.eye(m)[np.searchsorted(rows, two_sided)]]),
                   np.hstack([np.zeros((m, n)), -np.eye(m)])])
    h = np.concatenate([problem.u[rows], -problem.l[two_sided], np.zeros(m)])
    least = linprog(np.concatenate([np.zeros(n), np.ones(m)]), A_ub=G, b_ub=h,
                    bounds=[(None, None)] * (n + m), method="highs")
    assert least.status == 0
    assert least.fun > 1e-3  # infeasible: the hard QP has no solution
    soft = solve_soft(problem)
    objective, violation = penalised(problem, soft.x, DEFAULT_PENALTY)
    assert violation == pytest.approx(soft.violation, rel=1e-6, abs=1e-9)
    P = np.zeros((n + m, n + m))
    P[:n, :n] = problem.H
    q = np.concatenate([problem.g, np.full(m, DEFAULT_PENALTY)])
    other = qpsolvers.solve_qp(P, q, G, h, solver="clarabel")
    reference_objective, _ = penalised(problem, other[:n], DEFAULT_PENALTY)
    assert objective <= reference_objective + 1e-6 * abs(reference_objective)
    lp_objective, lp_violation = penalised(problem, least.x[:n], DEFAULT_PENALTY)
    cost = lambda z: 0.5 * z @ problem.H @ z + problem.g @ z  # noqa: E731
    assert violation <= lp_violation + (cost(least.x[:n]) - cost(soft.x)) / DEFAULT_PENALTY + 1e-7
    assert violation < 1.1 * lp_violation
    jerks, _ = soft_cycle_jerks(mpc, state, reference, norm="l1")
    np.testing.assert_allclose(jerks, mpc.condensed.jerks(soft.x, data), atol=1e-9)


def test_linf_softening_gives_the_hard_solution_or_the_least_largest_violation():
    """One slack for every row: the hard solution when feasible, otherwise the penalised optimum
    (clarabel) with the largest violation within cost / penalty of the least (HiGHS LP)."""
    import qpsolvers

    from mpcwalk.com.qp.soft import DEFAULT_PENALTY

    _, _, _, _, feasible = cycle(0.0)
    hard = hard_solution(feasible)
    soft = solve_soft(feasible, norm="linf")
    assert soft.violation < 1e-9 and soft.slacks.shape == (1,)
    np.testing.assert_allclose(soft.x, hard.x, atol=1e-4 * max(1.0, np.abs(hard.x).max()))
    _, _, _, _, problem = cycle(0.03, 0.6)
    upper, lower = np.isfinite(problem.u), np.isfinite(problem.l)
    n = len(problem.g)
    G = np.vstack([np.hstack([problem.C[upper], -np.ones((upper.sum(), 1))]),
                   np.hstack([-problem.C[lower], -np.ones((lower.sum(), 1))]),
                   np.concatenate([np.zeros(n), [-1.0]])[None, :]])
    h = np.concatenate([problem.u[upper], -problem.l[lower], [0.0]])
    least = linprog(np.concatenate([np.zeros(n), [1.0]]), A_ub=G, b_ub=h,
                    bounds=[(None, None)] * (n + 1), method="highs")
    assert least.status == 0 and least.fun > 1e-3
    soft = solve_soft(problem, norm="linf")
    largest = max(float(np.max(problem.C[upper] @ soft.x - problem.u[upper])),
                  float(np.max(problem.l[lower] - problem.C[lower] @ soft.x)) if lower.any() else 0.0)
    assert largest == pytest.approx(soft.violation, rel=1e-6)
    P = np.zeros((n + 1, n + 1))
    P[:n, :n] = problem.H
    other = qpsolvers.solve_qp(P, np.concatenate([problem.g, [DEFAULT_PENALTY]]), G, h, solver="clarabel")
    cost = lambda z: 0.5 * z @ problem.H @ z + problem.g @ z  # noqa: E731
    objective = cost(soft.x) + DEFAULT_PENALTY * soft.violation
    assert objective <= cost(other[:n]) + DEFAULT_PENALTY * other[n] + 1e-6 * abs(objective)
    assert soft.violation <= least.fun + (cost(least.x[:n]) - cost(soft.x)) / DEFAULT_PENALTY + 1e-7


def test_penalty_must_be_positive():
    _, _, _, _, problem = cycle(0.0)
    with pytest.raises(ParameterError):
        solve_soft(problem, penalty=0.0)
    with pytest.raises(ParameterError):
        solve_soft(problem, norm="l2")
