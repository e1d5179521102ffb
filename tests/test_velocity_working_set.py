"""DAQP on a working subset of the velocity QP's rows (mpcwalk.com.velocity.working_set).

The references are independent solves of the same QP on all its rows: DAQP (``solve_daqp``, the
numpy path's back end, whitened by numpy), its active rows' KKT system solved here (refined in
extended precision) and proxsuite; feasibility is recomputed here from the physical rows, and the
unconstrained shortcut from ``numpy.linalg.solve``.

The Hessian's condition number reaches 1e7 (footsteps moved with the ZMP cost only ``beta``):
DAQP on all the rows is up to 3e-9 (relative to the largest jerk) off the refined KKT solution,
the working set 3e-10 (measured on these walks), so the tight comparison is with the KKT system.
"""

import numpy as np
import pytest

from mpcwalk.com.velocity import VelocityWalker
from mpcwalk.com.velocity.solvers import solve_daqp, solve_daqp_working, solve_proxsuite
from mpcwalk.com.velocity.working_set import UNCONSTRAINED, WorkingSet
from mpcwalk.errors import NoSolutionFound

from .test_velocity_kernels import COMMANDS, walk


def kkt_solution(problem, x):
    """Minimiser with the rows within 1e-9 of a bound at ``x`` as equalities, refined.

    The KKT system ``[H A^T; A 0] (z, nu) = (-g, b)`` solved by numpy, then four steps of
    iterative refinement with the residual computed in extended precision.
    """
    values = problem.C @ x
    upper, lower = np.abs(values - problem.u) < 1e-9, np.abs(values - problem.l) < 1e-9
    active = np.flatnonzero(upper | lower)
    bounds = np.where(upper[active], problem.u[active], problem.l[active])
    rows, count = problem.C[active], len(active)
    matrix = np.block([[problem.H, rows.T], [rows, np.zeros((count, count))]])
    rhs = np.concatenate([-problem.g, bounds])
    solution = np.linalg.solve(matrix, rhs)
    wide_matrix, wide_rhs = matrix.astype(np.longdouble), rhs.astype(np.longdouble)
    for _ in range(4):
        residual = (wide_rhs - wide_matrix @ solution.astype(np.longdouble)).astype(float)
        solution = solution + np.linalg.solve(matrix, residual)
    return solution[: len(x)]


def working_solve(walker, problem, cycle, working=None):
    return solve_daqp_working(problem, cycle, working or walker.working.copy(), walker.qp,
                              walker.m, walker.n)


def gap(a, b, n=None):
    """Jerks' largest gap relative to the largest jerk, footsteps' in metres (``n`` jerks an axis)."""
    n = len(a) // 2 if n is None else n
    jerks = float(np.abs(a[:2 * n] - b[:2 * n]).max() / max(1e-3, np.abs(b[:2 * n]).max()))
    return max(jerks, float(np.abs(a[2 * n:] - b[2 * n:]).max(initial=0.0)))


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_working_set_equals_daqp_on_all_rows_every_cycle(name):
    """Every cycle of a walk and its stop, both samplings: warm, cold and wrongly warm subsets.

    Each gives the minimiser of the KKT system of the active rows of DAQP's solution on all the
    rows to 1e-9 (jerks relative to the largest, footsteps in metres), DAQP's own to 5e-9 (its
    conditioning error, module docstring), every physical row holds to 1e-9 and the active rows
    are as many; proxsuite on every tenth cycle agrees to 1e-6.
    """
    counts = {"cycles": 0, "constrained": 0, "stopping": 0, "fine": 0}
    wrong = {}

    def compare(walker):
        for fine in (False, True):
            try:
                _, cycle = walker.describe(fine)
                problem = walker.builder.build(cycle)
                reference = solve_daqp(problem, walker.qp, compiled=False)
            except NoSolutionFound:
                continue
            exact = kkt_solution(problem, reference.x)
            warm = working_solve(walker, problem, cycle)
            cold = working_solve(walker, problem, cycle, WorkingSet())
            misled = WorkingSet()
            if "keys" in wrong:  # the active rows of a cycle 20 cycles back
                misled.active_keys, misled.active_signs = wrong["keys"]
            stale = working_solve(walker, problem, cycle, misled)
            for solution in (warm, cold, stale):
                assert gap(solution.x, exact, walker.n) < 1e-9
                assert gap(solution.x, reference.x, walker.n) < 5e-9
                assert (problem.C @ solution.x - problem.u).max() < 1e-9
                assert (problem.l - problem.C @ solution.x).max() < 1e-9
                assert solution.active_rows == reference.active_rows
                assert solution.row_count == len(problem.u)
            if counts["cycles"] % 10 == 0:
                proxsuite = solve_proxsuite(problem, walker.qp)
                assert gap(proxsuite.x, warm.x, walker.n) < 1e-6
            counts["cycles"] += 1
            counts["constrained"] += warm.status != UNCONSTRAINED
            counts["stopping"] += cycle.stopping
            counts["fine"] += fine
        if walker.sample % (20 * walker.m) == 0:
            wrong["keys"] = (walker.working.active_keys, walker.working.active_signs)

    walk(COMMANDS[name], compiled=True, on_cycle=compare)
    assert counts["constrained"] > counts["cycles"] / 3 and counts["stopping"] > 10
    assert counts["fine"] > 50


def test_unconstrained_cycle_is_the_hessian_solve():
    """A standing cycle: no row violated at ``-H^{-1} g``, DAQP not called."""
    walker = VelocityWalker()
    _, cycle = walker.describe()
    problem = walker.builder.build(cycle)
    solution = working_solve(walker, problem, cycle)
    assert solution.status == UNCONSTRAINED and solution.iterations == 0
    expected = np.linalg.solve(problem.H, -problem.g)
    assert gap(solution.x, expected, walker.n) < 1e-9
    assert (problem.C @ solution.x - problem.u).max() < 0 and (problem.l - problem.C @ solution.x).max() < 0


def constrained_cycle():
    walker = VelocityWalker()
    walker.set_velocity(0.25, 0.0, 0.0)
    walker.advance_to(2.0)
    _, cycle = walker.describe()
    problem = walker.builder.build(cycle)
    assert working_solve(walker, problem, cycle).status == "DAQP_SOLVED"
    return walker, cycle, problem


def test_subset_failure_falls_back_to_all_rows(monkeypatch):
    """A subset solve that fails (injected) or returns a wrong point: all rows are solved."""
    import daqp

    walker, cycle, problem = constrained_cycle()
    reference = solve_daqp(problem, walker.qp)
    calls, original = [], daqp.solve

    def failing(*args, **kwargs):
        calls.append(len(args[2]))
        if len(calls) == 1:  # the subset: reports a cycle; later: the full problem
            x, fval, _, info = original(*args, **kwargs)
            return x, fval, -3, info
        return original(*args, **kwargs)

    monkeypatch.setattr(daqp, "solve", failing)
    solution = working_solve(walker, problem, cycle)
    assert calls[0] < len(problem.u) == calls[-1] and gap(solution.x, reference.x, walker.n) < 1e-12

    monkeypatch.undo()
    first = []

    def perturbed(*args, **kwargs):  # the subset's primal point is not -C_W^T lambda
        x, fval, flag, info = original(*args, **kwargs)
        if not first:
            first.append(len(args[2]))
            return np.asarray(x) + 1e-3, fval, flag, info
        return x, fval, flag, info

    monkeypatch.setattr(daqp, "solve", perturbed)
    solution = working_solve(walker, problem, cycle)
    assert first[0] < len(problem.u) and gap(solution.x, reference.x, walker.n) < 1e-12


def test_infeasible_qp_names_both_statuses():
    """Two contradictory rows: the subset is infeasible, so is the whole QP; both statuses named."""
    walker, cycle, problem = constrained_cycle()
    problem.u[0] = -1.0  # row 0: n . p <= -1 - free ...
    problem.l[0] = -np.inf
    rows = problem.C
    rows[1] = -rows[0]  # ... and -n . p <= -1: no point satisfies both
    problem.u[1] = -1.0
    with pytest.raises(NoSolutionFound) as error:
        working_solve(walker, problem, cycle)
    assert error.value.status == "DAQP_INFEASIBLE"
    message = str(error.value)
    assert "working subset of the rows: DAQP_INFEASIBLE" in message
    assert f"then on all {len(problem.u)} rows: QP has no solution (status DAQP_INFEASIBLE)" in message


def test_not_convex_reported():
    walker, cycle, problem = constrained_cycle()
    problem.H[0, 0] = -1.0
    with pytest.raises(NoSolutionFound, match="NOT_CONVEX"):
        working_solve(walker, problem, cycle)


def test_every_back_end_still_walks_the_walk():
    """proxsuite (a whole walk and its stop) and casadi (its first 12 cycles) as the walker's back
    end give the default's footsteps and jerks; each records its own statuses."""
    from mpcwalk.com.velocity.params import VelocityQpParameters

    def run(solver, cycles=None):
        walker = VelocityWalker(qp=VelocityQpParameters(solver=solver))
        walker.set_velocity(0.2, 0.05, 0.1)
        while walker.sample < 1300 and (cycles is None or len(walker._cycles) < cycles):
            if walker.sample >= 800 and not walker.command.is_zero:
                walker.set_velocity(0.0, 0.0, 0.0)
            walker.advance()
        return walker

    default = run("daqp")
    assert default.final is not None
    for solver, cycles, statuses in (("proxsuite", None, {"PROXQP_SOLVED"}), ("casadi", 12, None)):
        other = run(solver, cycles)
        count = len(other._cycles)
        jerks, reference = np.concatenate(other._jerks), np.concatenate(default._jerks[:count])
        assert np.abs(jerks - reference).max() < 1e-6 * np.abs(reference).max()
        assert len(other.supports) <= len(default.supports)
        for a, b in zip(other.supports, default.supports):
            assert abs(a.x - b.x) < 1e-6 and abs(a.y - b.y) < 1e-6 and a.side is b.side
        recorded = {c["status"] for c in other._cycles}
        assert recorded == statuses if statuses else all(s.startswith("CASADI_") for s in recorded)
    assert {c["status"] for c in default._cycles} == {UNCONSTRAINED, "DAQP_SOLVED"}
