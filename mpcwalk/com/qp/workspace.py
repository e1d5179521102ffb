"""A persistent proxsuite dense workspace, warm-started, with a checked cold fallback.

One :class:`ProxsuiteWorkspace` lives as long as its controller. The first cycle initialises
``proxsuite.proxqp.dense.QP(n, n_eq, n_in)`` with the whole problem; later cycles only
``update`` what changes (``g``, ``C``, ``l``, ``u``, ``b``: the Hessian is constant) and solve from the
shifted previous solution (``InitialGuess.WARM_START``). Without any constraint, only ``g``
changes and the previous result is used instead (``WARM_START_WITH_PREVIOUS_RESULT``), which
keeps proxsuite's factorisation: passing a guess would redo it (12 ms instead of 3 ms at
640 variables).

Warm-started dense solves have been seen to return wrong answers flagged solved, and spurious
``PROXQP_PRIMAL_INFEASIBLE``. So every result is checked independently (status, constraint
violation, dual residual; proxsuite's own duality-gap check is on), and a rejected result is
replaced by a cold solve on a freshly initialised workspace, recorded in the
:class:`~mpcwalk.com.qp.solution.QpSolution` (``fell_back``, ``rejected_status``). If the cold solve
fails too, :class:`~mpcwalk.errors.NoSolutionFound` carries its status and the problem.
"""

from __future__ import annotations

import time

import numpy as np
import proxsuite

from ...errors import NoSolutionFound
from .condensed import QpProblem
from .params import QpParameters
from .solution import QpSolution, check_solution

_PROXQP = proxsuite.proxqp
_NO_JERKS = np.empty((0, 2))  # filled in by the back end, which knows the variables


class ProxsuiteWorkspace:
    """Persistent ``proxqp.dense.QP`` of one controller.

    Args:
        qp_params: Tolerances and warm-start setting.
    """

    name = "proxsuite"

    def __init__(self, qp_params: QpParameters):
        self.qp_params = qp_params
        self._qp = None
        self._shape: tuple[int, int, int] | None = None
        self.init_count = 0
        #: Inequality rows handed to proxsuite, or None for all of them. When set (by the
        #: controller, from a bound on the constraining rows of its reference), rows with
        #: ``l = -inf`` and ``u = +inf`` (padding) are dropped and the rest padded to this fixed
        #: count: proxsuite's iterations cost about 15 % less than with the full padding.
        self.row_capacity: int | None = None

    def _rows(self, problem: QpProblem):
        """``(kept rows or None, C, l, u)`` of the problem as proxsuite sees it."""
        n_in, capacity = len(problem.u), self.row_capacity
        if not n_in or capacity is None or capacity >= n_in:
            return None, problem.C, problem.l, problem.u
        keep = np.flatnonzero(np.isfinite(problem.u) | np.isfinite(problem.l))
        count = len(keep)
        if count > capacity:  # the bound did not hold: hand every row
            return None, problem.C, problem.l, problem.u
        c = np.zeros((capacity, problem.C.shape[1]))
        c[:count] = problem.C[keep]
        l = np.full(capacity, -np.inf)  # noqa: E741
        l[:count] = problem.l[keep]
        u = np.full(capacity, np.inf)
        u[:count] = problem.u[keep]
        return keep, c, l, u

    def _configure(self, qp, warm: bool) -> None:
        settings = qp.settings
        settings.eps_abs = self.qp_params.eps_abs
        settings.eps_rel = self.qp_params.eps_rel
        settings.check_duality_gap = self.qp_params.check_duality_gap
        settings.eps_duality_gap_abs = self.qp_params.eps_abs
        settings.eps_duality_gap_rel = 0.0
        settings.max_iter = self.qp_params.max_iter
        settings.eps_primal_inf = self.qp_params.infeasibility_tolerance
        settings.eps_dual_inf = self.qp_params.infeasibility_tolerance
        settings.verbose = False
        settings.initial_guess = (_PROXQP.InitialGuess.WARM_START if warm
                                  else _PROXQP.InitialGuess.NO_INITIAL_GUESS)

    def _fresh(self, problem: QpProblem, c, l, u):  # noqa: E741
        n, n_eq, n_in = problem.H.shape[0], len(problem.b), len(u)
        # PrimalDualLDLT: 1.5 to 2.4 times faster here than the backend proxsuite picks itself.
        qp = _PROXQP.dense.QP(n, n_eq, n_in, False, _PROXQP.dense.HessianType.Dense,
                              _PROXQP.dense.DenseBackend.PrimalDualLDLT)
        self._configure(qp, warm=False)
        qp.init(problem.H, problem.g, problem.A if n_eq else None, problem.b if n_eq else None,
                c if n_in else None, l if n_in else None, u if n_in else None)
        self.init_count += 1
        return qp

    def _result(self, qp, problem: QpProblem, keep):
        results = qp.results
        status = results.info.status.name
        x, y = results.x.copy(), results.y.copy()
        if keep is None:
            z = results.z.copy()
        else:  # back to the problem's rows (padding rows are inactive: zero multipliers)
            z = np.zeros(len(problem.u))
            z[keep] = results.z[: len(keep)]
        ok, primal, dual, reason = check_solution(problem, x, y, z, self.qp_params.residual_tolerance)
        if status != "PROXQP_SOLVED":
            ok, reason = False, f"status {status}"
        return ok, status, (x, y, z), primal, dual, reason, int(results.info.iter)

    def solve(self, problem: QpProblem, guess: tuple | None = None,
              cycle: int | None = None) -> QpSolution:
        """Solve one cycle's QP.

        Args:
            problem: The QP (same dimensions every cycle).
            guess: ``(x, y, z)`` shifted previous solution for the warm start, or None.
            cycle: Index of the cycle, for the error message.

        Returns:
            The checked solution.

        Raises:
            NoSolutionFound: If the cold solve fails too.
        """
        start = time.perf_counter()
        keep, c, l, u = self._rows(problem)  # noqa: E741
        shape = (problem.H.shape[0], len(problem.b), len(u))
        warm = self.qp_params.warm_start and guess is not None and self._qp is not None
        warm = warm and shape == self._shape
        rejected = ""
        if warm:
            qp = self._qp
            # The other settings were set by _fresh and do not change.
            qp.settings.initial_guess = _PROXQP.InitialGuess.WARM_START
            n_eq, n_in = shape[1], shape[2]
            qp.update(g=problem.g, b=problem.b if n_eq else None, C=c if n_in else None,
                      l=l if n_in else None, u=u if n_in else None,
                      update_preconditioner=False)
            if n_in or n_eq:
                x0, y0, z0 = (np.asarray(v, dtype=float) for v in guess)
                if keep is not None:
                    z0, full = np.zeros(n_in), z0
                    if len(full) == len(problem.u):
                        z0[: len(keep)] = full[keep]
                qp.solve(x0, y0, z0)
            else:  # only g changed: keep proxsuite's factorisation (a guess would redo it)
                qp.settings.initial_guess = _PROXQP.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
                qp.solve()
            ok, status, xyz, primal, dual, reason, iterations = self._result(qp, problem, keep)
            if ok:
                return QpSolution(True, *xyz, _NO_JERKS, status, self.name,
                                  solve_time=time.perf_counter() - start, iterations=iterations,
                                  primal_residual=primal, dual_residual=dual)
            rejected = f"{status} ({reason})"
        qp = self._fresh(problem, c, l, u)
        qp.solve()
        ok, status, xyz, primal, dual, reason, iterations = self._result(qp, problem, keep)
        if not ok:
            detail = reason + (f"; warm-started solve was rejected first: {rejected}" if rejected else "")
            raise NoSolutionFound(status, cycle, problem, detail)
        self._qp, self._shape = qp, shape
        return QpSolution(True, *xyz, _NO_JERKS, status, self.name, solve_time=time.perf_counter() - start,
                          fell_back=bool(rejected), rejected_status=rejected, iterations=iterations,
                          primal_residual=primal, dual_residual=dual)
