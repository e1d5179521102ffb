"""Back ends of the velocity QP, each checked: ``daqp.solve`` (default), proxsuite, casadi.

Both condensed back ends solve the problem in whitened variables
(:mod:`~mpcwalk.com.velocity.whitening`): the same minimiser, a Hessian equal to the identity, so
that proxsuite's absolute tolerances mean the same on footsteps and jerks.

- ``daqp``: by default the fused cycle (:meth:`~mpcwalk.com.velocity.fused.FusedCycle.solve`,
  then :func:`working_solution`); on the per-stage path (``walker.fused = False``, finer key
  samples), :func:`solve_daqp_working`. Both run constraint
  generation (:mod:`~mpcwalk.com.velocity.working_set`), DAQP's stateless ``daqp.solve`` on a
  working subset of the rows until no row is violated, its own KKT check
  (:func:`~mpcwalk.com.qp.active_set.kkt_rejection`), status ``unconstrained`` when the
  unconstrained minimiser satisfies every row; if that fails, :func:`solve_daqp` on all rows. With
  the numpy builder, :func:`solve_daqp`: ``daqp.solve`` (dual active set) on the whole whitened
  QP; exit flag 1 (``SOLVED``), then the primal and dual residuals checked.
- ``proxsuite``: a fresh ``proxsuite.proxqp.dense.QP`` on the whitened problem; status
  ``PROXQP_SOLVED``.
- ``casadi``: an independent formulation written from the cycle data alone (states at the MPC
  samples, jerks and footsteps as variables, the cart-table at the MPC period as equality
  constraints, the ZMP at each key sample from the state of its period), handed to
  ``casadi.qpsol``. It cross-checks the condensation, footstep variables included.

Every other solution passes :func:`mpcwalk.com.qp.solution.check_solution` (constraint violation,
dual residual where the multipliers are known); a failure raises
:class:`~mpcwalk.errors.NoSolutionFound` with the solver's status.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from ...errors import NoSolutionFound
from ..cart_table import CartTable
from ..qp.condensed import QpProblem
from ..qp.daqp_backend import daqp_status
from ..qp.problem import Prediction
from ..qp.solution import check_solution
from .kernels import check_compiled
from .params import VelocityQpParameters
from .problem import VelocityCycle
from .whitening import WhitenedQp, whiten
from .working_set import WorkingSet


@dataclass(frozen=True)
class VelocitySolution:
    """One solved cycle.

    Attributes:
        x: ``(2 N + 2 F,)`` decision variables ``(u_x, u_y, f_x, f_y)``.
        status: Solver status of the kept solution.
        solver: Back end name.
        build_time: Time to describe and build the QP [s]; on the fused path it also holds the
            working set's start (its Cholesky factor and first subset), which the per-stage path
            counts in ``solve_time``.
        solve_time: Time in the solver and the check [s].
        iterations: Solver iterations (0 when unknown).
        active_rows: Inequality rows active at the solution (nonzero multiplier, or within
            1e-9 m of their bound when the multipliers are unknown).
        row_count: Number of inequality rows.
        primal_residual: Largest constraint violation [m].
        dual_residual: Relative dual residual (0 when the multipliers are unknown).
    """

    x: np.ndarray
    status: str
    solver: str
    build_time: float = 0.0
    solve_time: float = 0.0
    iterations: int = 0
    active_rows: int = 0
    row_count: int = 0
    primal_residual: float = 0.0
    dual_residual: float = 0.0


def solve_daqp(problem: QpProblem, qp: VelocityQpParameters, cycle: int | None = None,
               whitened: WhitenedQp | None = None, compiled: bool = True) -> VelocitySolution:
    """Solve the whitened QP with DAQP's stateless ``daqp.solve`` and check the result.

    Args:
        problem: The physical QP.
        qp: Settings (``residual_tolerance``).
        cycle: Cycle index, for errors.
        whitened: ``whiten(problem)`` if already computed.
        compiled: Check with :func:`~mpcwalk.com.velocity.kernels.check_compiled` (else numpy).
    """
    import daqp

    start = time.perf_counter()
    whitened = whitened or whiten(problem)
    white = whitened.problem
    sense = np.zeros(len(white.u), dtype=np.int32)
    w, _, exitflag, info = daqp.solve(white.H, white.g, white.C, white.u, white.l, sense,
                                      primal_tol=1e-10)
    status = daqp_status(exitflag)
    if exitflag != 1:  # no multipliers to check (DAQP leaves them undefined)
        raise NoSolutionFound(status, cycle, problem, f"daqp exit flag {exitflag}")
    w, z = np.asarray(w, dtype=float), np.asarray(info["lam"], dtype=float)
    check = check_compiled if compiled else _check_numpy
    ok, primal, dual, reason = check(white, w, z, qp.residual_tolerance)
    if not ok:
        raise NoSolutionFound(status, cycle, problem, reason)
    return VelocitySolution(whitened.physical(w), status, "daqp", 0.0, time.perf_counter() - start,
                            int(info["iterations"]), int(np.count_nonzero(z)), len(z), primal, dual)


def solve_daqp_working(problem: QpProblem, cycle: VelocityCycle, working: WorkingSet,
                       qp: VelocityQpParameters, period_samples: int, period_count: int,
                       index: int | None = None, build_time: float = 0.0) -> VelocitySolution:
    """The default: DAQP on a working subset of the rows (:mod:`~mpcwalk.com.velocity.working_set`).

    Same minimiser as :func:`solve_daqp` on all the rows (the reference, ``compiled=False``).
    If the loop fails, :func:`solve_daqp` on all the rows is tried; if that fails too, its
    :class:`~mpcwalk.errors.NoSolutionFound` names both statuses. ``build_time`` [s] is
    recorded in the solution.
    """
    import daqp

    start = time.perf_counter()
    result = working.solve(problem, cycle, period_samples, period_count, qp.residual_tolerance,
                           daqp.solve)
    return working_solution(result, len(problem.u), lambda: problem, qp, index, build_time, start)


def working_solution(result: tuple, rows: int, problem: Callable[[], QpProblem],
                     qp: VelocityQpParameters, index: int | None, build_time: float,
                     start: float) -> VelocitySolution:
    """The solution of a working-set loop's ``result`` (:meth:`WorkingSet.solve`).

    If the loop failed, DAQP on all the ``rows`` of ``problem()``; ``start``: when the solve
    began (``perf_counter``).
    """
    ok, z, status, reason, iterations, active, primal, dual = result
    if ok:
        return VelocitySolution(z, status, "daqp", build_time, time.perf_counter() - start,
                                iterations, active, rows, primal, dual)
    whole = problem()
    try:
        return replace(solve_daqp(whole, qp, index), build_time=build_time)
    except NoSolutionFound as error:
        raise NoSolutionFound(error.status, index, whole,
                              f"on a working subset of the rows: {status} ({reason}); then on all "
                              f"{rows} rows: {error}") from None


def _check_numpy(white: QpProblem, w: np.ndarray, z: np.ndarray, tolerance: float):
    return check_solution(white, w, np.zeros(0), z, tolerance)


def solve_proxsuite(problem: QpProblem, qp: VelocityQpParameters, cycle: int | None = None
                    ) -> VelocitySolution:
    """Solve the whitened QP with a fresh ``proxsuite.proxqp.dense.QP`` (no warm start), checked."""
    from proxsuite import proxqp

    start = time.perf_counter()
    whitened = whiten(problem)
    physical, problem = problem, whitened.problem
    solver = proxqp.dense.QP(problem.H.shape[0], 0, len(problem.u))
    settings = solver.settings
    settings.eps_abs, settings.eps_rel, settings.max_iter = 1e-10, 0.0, 10_000
    settings.check_duality_gap, settings.eps_duality_gap_abs = True, 1e-10
    settings.eps_duality_gap_rel = 0.0
    # proxsuite's default 1e-4 declares feasible walking QPs infeasible (see QpParameters).
    settings.eps_primal_inf = settings.eps_dual_inf = 1e-8
    settings.verbose = False
    solver.init(problem.H, problem.g, None, None, problem.C, problem.l, problem.u)
    solver.solve()
    results = solver.results
    status = results.info.status.name
    x, z = np.array(results.x), np.array(results.z)
    ok, primal, dual, reason = check_solution(problem, x, np.zeros(0), z, qp.residual_tolerance)
    if status != "PROXQP_SOLVED" or not ok:
        raise NoSolutionFound(status, cycle, problem, reason or "proxsuite did not converge")
    active = int(np.count_nonzero(np.abs(z) > 1e-9))
    x = whitened.physical(x)
    primal = max(primal, physical.primal_residual(x))
    return VelocitySolution(x, status, "proxsuite", 0.0, time.perf_counter() - start,
                            int(results.info.iter), active, len(z), primal, dual)


def solve_casadi(cycle: VelocityCycle, pred: Prediction, qp: VelocityQpParameters,
                 windows: list[tuple[int, float, float]],
                 plugin: str = "qpoases", index: int | None = None) -> VelocitySolution:
    """The same QP written afresh in casadi from ``cycle`` (multiple shooting), solved by ``qpsol``.

    Args:
        cycle: The cycle data.
        pred: The prediction (only its model, period and horizon are read).
        qp: Weights.
        windows: ``(samples, forward weight, lateral weight)`` of every mean-velocity window.
        plugin: casadi QP plugin.
        index: Cycle index, for errors.

    Returns:
        The solution with ``x`` in the condensed layout ``(u_x, u_y, f_x, f_y)``.
    """
    import casadi as ca

    start = time.perf_counter()
    m, n, f = pred.samples_per_period, pred.period_count, cycle.footstep_count
    base = pred.model
    coarse = CartTable(base.sampling_period * m, base.com_height, base.gravity)
    a, b, c = coarse.state_matrix, coarse.input_matrix.reshape(3, 1), base.output_matrix.reshape(1, 3)
    opti = ca.Opti("conic")
    states = [opti.variable(3, 2) for _ in range(n + 1)]
    jerks = opti.variable(n, 2)
    feet = opti.variable(max(f, 1), 2)
    opti.subject_to(states[0] == ca.DM(cycle.com_state))
    for i in range(n):
        opti.subject_to(states[i + 1] == ca.mtimes(ca.DM(a), states[i]) + ca.mtimes(ca.DM(b), jerks[i, :]))
    cost = qp.jerk_weight / 2 * ca.sumsqr(jerks)
    instant, centering, stopping = qp.velocity_weight, qp.zmp_centering_weight, cycle.stopping
    if stopping:
        instant = instant + max(max(f, lat) for _, f, lat in windows)
        centering = qp.stop_centering_weight

    for i in range(1, n + 1):
        centre = ca.DM(cycle.centre_constant[i - 1]).T
        for q in range(f):
            centre = centre + float(cycle.centre_weights[i - 1, q]) * feet[q, :]
        cost += centering / 2 * ca.sumsqr(ca.mtimes(ca.DM(c), states[i]) - centre)
        cost += instant / 2 * ca.sumsqr(states[i][1, :] - ca.DM(cycle.velocity_reference[i - 1]).T)
        for (window, forward, lateral), reference, known, heading in zip(
                windows, cycle.mean_velocity_reference, cycle.window_start_positions,
                cycle.window_headings):
            if stopping:
                break
            begin = i * m - window  # first sample of the window, relative to now
            if begin >= 1:
                if begin % m:
                    raise ValueError("a mean-velocity window must be a whole number of periods")
                origin = states[begin // m][0, :]
            else:
                origin = ca.DM(known[i - 1]).T
            error = (states[i][0, :] - origin) / (window * base.sampling_period) - ca.DM(reference[i - 1]).T
            cos, sin = math.cos(heading[i - 1]), math.sin(heading[i - 1])
            cost += forward / 2 * (cos * error[0] + sin * error[1]) ** 2
            cost += lateral / 2 * (-sin * error[0] + cos * error[1]) ** 2
        if stopping and cycle.rest_weights is not None and cycle.rest_weights[i - 1]:
            cost += qp.stop_position_weight / 2 * ca.sumsqr(
                states[i][0, :] - ca.DM(cycle.rest_position).T)
        opti.subject_to(opti.bounded(-cycle.acceleration_limit, states[i][2, :].T,
                                     cycle.acceleration_limit))
    for row, step in enumerate(cycle.zmp_steps):
        period, within = (step - 1) // m, step - m * ((step - 1) // m)
        inner = CartTable(within * base.sampling_period, base.com_height, base.gravity)
        zmp = (ca.mtimes(ca.DM(base.output_matrix @ inner.state_matrix).T, states[period])
               + float(base.output_matrix @ inner.input_matrix) * jerks[period, :])
        normal = ca.DM(cycle.zmp_normals[row])
        bound = float(cycle.zmp_offsets[row])
        for q in range(f):
            bound = bound + float(cycle.zmp_weights[row, q]) * ca.mtimes(feet[q, :], normal)
        opti.subject_to(ca.mtimes(zmp, normal) <= bound)
    for row, slot in enumerate(cycle.kinematic_slot):
        displacement = feet[slot, :]
        if cycle.kinematic_previous[row] >= 0:
            displacement = displacement - feet[cycle.kinematic_previous[row], :]
        opti.subject_to(ca.mtimes(displacement, ca.DM(cycle.kinematic_normals[row]))
                        <= float(cycle.kinematic_offsets[row]))
    if cycle.capture_offsets is not None and len(cycle.capture_offsets):
        omega = math.sqrt(base.gravity / base.com_height)
        capture = states[n][0, :] + states[n][1, :] / omega
        for normal, offset in zip(cycle.capture_normals, cycle.capture_offsets):
            opti.subject_to(ca.mtimes(capture, ca.DM(normal)) <= float(offset))
    if f == 0:
        opti.subject_to(feet == 0)
    opti.minimize(cost)
    options = {"error_on_fail": False}
    if plugin == "qpoases":
        options.update({"printLevel": "none", "terminationTolerance": 1e-12})
    opti.solver(plugin, options)
    build_time = time.perf_counter() - start
    solution = opti.solve()
    stats = solution.stats()
    status = f"CASADI_{stats.get('return_status', 'unknown')}"
    if not stats.get("success", False):
        raise NoSolutionFound(status, index, None, f"casadi-{plugin} failed")
    u = np.asarray(solution.value(jerks)).reshape(n, 2)
    footsteps = np.asarray(solution.value(feet)).reshape(-1, 2)[:f]
    x = np.concatenate([u[:, 0], u[:, 1], footsteps[:, 0], footsteps[:, 1]])
    return VelocitySolution(x, status, f"casadi-{plugin}", build_time,
                            time.perf_counter() - start - build_time)
