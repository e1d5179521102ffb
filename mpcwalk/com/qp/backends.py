"""QP back ends behind one interface: ``solve(cycle, index) -> QpSolution``.

- :class:`ProxsuiteBackend`: the condensed QP in a persistent proxsuite dense workspace
  (:mod:`mpcwalk.com.qp.workspace`), warm-started from the shifted previous solution.
- :class:`QpsolversBackend`: the same condensed QP through :func:`qpsolvers.solve_problem`
  with any installed back end (``daqp``, ``osqp``, ``quadprog``, ``piqp``, ``clarabel``, ...).
- :class:`~mpcwalk.com.qp.casadi_backend.CasadiBackend`: an independent sparse multiple-shooting
  formulation solved by ``casadi.conic``.

Every back end checks its solution (:func:`~mpcwalk.com.qp.solution.check_solution`) and raises
:class:`~mpcwalk.errors.NoSolutionFound` rather than return an unchecked one.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from ...errors import NoSolutionFound, ParameterError
from .base import CondensedBackend
from .condensed import CondensedQp
from .params import QpParameters
from .problem import CycleData
from .solution import QpSolution, check_solution
from .workspace import ProxsuiteWorkspace

#: Settings passed to qpsolvers back ends so that they reach about 1e-9 accuracy.
QPSOLVERS_SETTINGS = {
    "osqp": {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iter": 400_000, "polishing": True,
             "polish_refine_iter": 10, "verbose": False, "raise_error": False},
    "clarabel": {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10,
                 "tol_ktratio": 1e-9, "verbose": False},
    "piqp": {"eps_abs": 1e-10, "eps_rel": 1e-10, "eps_duality_gap_abs": 1e-10,
             "eps_duality_gap_rel": 1e-10, "verbose": False},
    "proxqp": {"eps_abs": 1e-10, "eps_rel": 0.0, "check_duality_gap": True, "verbose": False},
    "daqp": {},
    "quadprog": {},
}


class ProxsuiteBackend(CondensedBackend):
    """Condensed QP in a persistent proxsuite dense workspace."""

    name = "proxsuite"

    def __init__(self, condensed: CondensedQp, qp_params: QpParameters):
        super().__init__(condensed, qp_params)
        self.workspace = ProxsuiteWorkspace(qp_params)

    def solve(self, cycle: CycleData, index: int | None = None) -> QpSolution:
        """Build and solve one cycle."""
        start = time.perf_counter()
        problem = self.condensed.build(cycle)
        build_time = time.perf_counter() - start
        solution = self.workspace.solve(problem, self.guess(cycle), index)
        return self._keep(cycle, replace(solution, build_time=build_time,
                                         jerks=self.condensed.jerks(solution.x, cycle)))


class QpsolversBackend(CondensedBackend):
    """Condensed QP through :func:`qpsolvers.solve_problem` with the back end ``solver``."""

    def __init__(self, condensed: CondensedQp, qp_params: QpParameters, solver: str):
        super().__init__(condensed, qp_params)
        import qpsolvers

        if solver not in qpsolvers.available_solvers:
            raise ParameterError(
                "solver", solver,
                "'proxsuite', 'casadi' or an installed qpsolvers back end: "
                f"{', '.join(qpsolvers.available_solvers)} (pip install 'mpcwalk[solvers]')",
            )
        #: qpsolvers' name of the back end, and the name in diagnostics (``'qpsolvers:proxqp'``:
        #: proxsuite called through qpsolvers, a new problem every cycle, unlike ``'proxsuite'``).
        self.qpsolvers_name, self.name = solver, f"qpsolvers:{solver}"
        self._qpsolvers = qpsolvers

    def solve(self, cycle: CycleData, index: int | None = None) -> QpSolution:
        """Build and solve one cycle, warm (``initvals``) then, if rejected, cold."""
        start = time.perf_counter()
        problem = self.condensed.build(cycle)
        as_qpsolvers = problem.to_qpsolvers()
        if self.qpsolvers_name not in self._qpsolvers.dense_solvers:  # hand sparse solvers CSC matrices
            as_qpsolvers = _sparse(as_qpsolvers)
        build_time = time.perf_counter() - start
        settings = QPSOLVERS_SETTINGS.get(self.qpsolvers_name, {})
        guess = self.guess(cycle) if self.qp_params.warm_start else None
        attempts = [guess[0], None] if guess is not None else [None]
        rejected = ""
        for initvals in attempts:
            try:
                result = self._qpsolvers.solve_problem(as_qpsolvers, solver=self.qpsolvers_name,
                                                       initvals=initvals, **settings)
                x = result.x if result.found else None
            except Exception as error:  # a back end may raise on a hard problem
                x, reason, status = None, f"{type(error).__name__}: {error}", "SOLVER_ERROR"
            else:
                status = "SOLVED" if result.found else "NOT_FOUND"
            ok, primal, dual, why = check_solution(problem, x, None, None,
                                                   self.qp_params.residual_tolerance)
            if ok:
                solve_time = time.perf_counter() - start - build_time
                solution = QpSolution(True, x, np.zeros(len(problem.b)), np.zeros(len(problem.u)),
                                      self.condensed.jerks(x, cycle), status, self.name, build_time,
                                      solve_time, bool(rejected), rejected, 0, primal, dual)
                return self._keep(cycle, solution)
            reason = why if status != "SOLVER_ERROR" else reason
            rejected = f"{status} ({reason})"
        raise NoSolutionFound(f"{self.qpsolvers_name.upper()}_{status}", index, problem, rejected)


def _sparse(problem):
    """The same :class:`qpsolvers.Problem` with CSC matrices."""
    from scipy import sparse

    for name in ("P", "G", "A"):
        value = getattr(problem, name)
        if value is not None:
            setattr(problem, name, sparse.csc_matrix(value))
    return problem
