"""The condensed QP in a persistent ``daqp.Model``, without qpsolvers' conversion.

DAQP (a dual active-set solver) works on ``blower <= A x <= bupper`` rows: the equality rows
``A z = b`` come first (``sense = 5``: active and immutable), then the inequality rows
``l <= C z <= u`` (infinite bounds are accepted as they are: padding rows never enter the working
set). The model is set up once; later cycles ``update`` only ``f``, the rows and their bounds,
so the factorisation of the constant Hessian is kept. The warm start is DAQP's working set,
taken from the shifted previous multipliers (:meth:`CondensedBackend.guess`): a positive
multiplier marks its upper bound active, a negative one its lower bound.

Every result is checked (:func:`~mpcwalk.com.qp.solution.check_solution`: DAQP's exit flag,
constraint violation and dual residual). A rejected warm-started result is replaced by a cold
solve on a freshly set-up model; if that fails too, :class:`~mpcwalk.errors.NoSolutionFound`
carries ``DAQP_<exit flag>`` (for example ``DAQP_INFEASIBLE``).
"""

from __future__ import annotations

import time

import numpy as np

from ...errors import NoSolutionFound
from .base import CondensedBackend
from .condensed import CondensedQp, QpProblem
from .params import QpParameters
from .problem import CycleData
from .solution import QpSolution, check_solution

#: DAQP exit flags (``exitflag`` of ``daqp.solve`` / ``daqp.Model.solve``).
EXIT_FLAGS = {
    2: "SOFT_OPTIMAL",
    1: "SOLVED",
    -1: "INFEASIBLE",
    -2: "CYCLING",
    -3: "UNBOUNDED",
    -4: "ITERLIMIT",
    -5: "NONCONVEX",
    -6: "OVERDETERMINED_INITIAL",
}
_ACTIVE, _LOWER, _EQUALITY = 1, 2, 5  # DAQP sense bits: active, lower bound, active + immutable


def daqp_status(exitflag: int) -> str:
    """``DAQP_<name>`` of an exit flag (``DAQP_EXIT_<n>`` for an unknown one)."""
    return f"DAQP_{EXIT_FLAGS.get(int(exitflag), f'EXIT_{int(exitflag)}')}"


class DaqpBackend(CondensedBackend):
    """Condensed QP in a persistent ``daqp.Model`` (``solver='daqp-direct'``).

    Args:
        condensed: The condensed QP builder.
        qp_params: Settings (``eps_abs`` is DAQP's primal tolerance, ``max_iter`` its iteration
            limit).
    """

    name = "daqp-direct"

    def __init__(self, condensed: CondensedQp, qp_params: QpParameters):
        import daqp

        super().__init__(condensed, qp_params)
        self._daqp = daqp
        self._model = None
        self._shape: tuple[int, int, int] | None = None
        self._data: tuple | None = None  # arrays handed to DAQP, kept alive while it uses them
        self._hessian: tuple[np.ndarray, np.ndarray] | None = None  # (problem's H, DAQP's copy)
        self.setup_count = 0

    def _rows(self, problem: QpProblem):
        """``(A, bupper, blower)`` of DAQP: equality rows first, then the inequality rows."""
        if not len(problem.b):  # DAQP takes writable buffers (the empty rows are read-only)
            return np.array(problem.C), np.array(problem.u), np.array(problem.l)
        rows = np.vstack([problem.A, problem.C])
        return (rows, np.concatenate([problem.b, problem.u]),
                np.concatenate([problem.b, problem.l]))

    def _sense(self, problem: QpProblem, z: np.ndarray | None) -> np.ndarray:
        n_eq, n_in = len(problem.b), len(problem.u)
        sense = np.zeros(n_eq + n_in, dtype=np.int32)
        sense[:n_eq] = _EQUALITY
        if z is not None and len(z) == n_in:
            inequality = sense[n_eq:]
            inequality[z > 0.0] = _ACTIVE
            inequality[z < 0.0] = _ACTIVE | _LOWER
            inequality[~(np.isfinite(problem.u) | np.isfinite(problem.l))] = 0
        return sense

    def _setup(self, problem: QpProblem, rows, upper, lower, sense):
        model = self._daqp.Model()
        model.settings = {"primal_tol": self.qp_params.eps_abs,
                          "iter_limit": self.qp_params.max_iter}
        if self._hessian is None or self._hessian[0] is not problem.H:
            # DAQP takes writable buffers: a private copy of the constant Hessian, made once.
            self._hessian = (problem.H, np.array(problem.H, dtype=float, order="C"))
        exitflag, _ = model.setup(self._hessian[1], np.array(problem.g), rows, upper, lower,
                                  sense)
        self.setup_count += 1
        return model, exitflag

    def _result(self, model, problem: QpProblem, setup_flag: int):
        if setup_flag < 0:
            return False, daqp_status(setup_flag), None, np.inf, np.inf, "setup failed", 0
        x, _, exitflag, info = model.solve()
        status = daqp_status(exitflag)
        lam = np.asarray(info["lam"], dtype=float)
        n_eq = len(problem.b)
        y, z = lam[:n_eq].copy(), lam[n_eq:].copy()
        x = np.array(x, dtype=float)
        ok, primal, dual, reason = check_solution(problem, x, y, z,
                                                  self.qp_params.residual_tolerance)
        if exitflag != 1:
            ok, reason = False, f"status {status}"
        return ok, status, (x, y, z), primal, dual, reason, int(info["iterations"])

    def solve(self, cycle: CycleData, index: int | None = None) -> QpSolution:
        """Build and solve one cycle, warm (DAQP's working set) then, if rejected, cold."""
        start = time.perf_counter()
        problem = self.condensed.build(cycle)
        rows, upper, lower = self._rows(problem)
        build_time = time.perf_counter() - start
        shape = (problem.H.shape[0], len(problem.b), len(problem.u))
        guess = self.guess(cycle) if self.qp_params.warm_start else None
        rejected = ""
        if self._model is not None and shape == self._shape and shape[1] + shape[2] > 0:
            model = self._model
            # The Hessian is constant: its factorisation is kept.
            flag = model.update(f=problem.g, A=rows, bupper=upper, blower=lower,
                                sense=self._sense(problem, None if guess is None else guess[2]))
            self._data = (problem, rows, upper, lower)
            ok, status, xyz, primal, dual, reason, iterations = self._result(model, problem, flag)
            if ok:
                return self._solution(cycle, problem, status, xyz, build_time, start, "",
                                      iterations, primal, dual)
            rejected = f"{status} ({reason})"
            self._model = None
        model, flag = self._setup(problem, rows, upper, lower, self._sense(problem, None))
        self._data = (problem, rows, upper, lower)
        ok, status, xyz, primal, dual, reason, iterations = self._result(model, problem, flag)
        if not ok:
            detail = reason + (f"; warm-started solve was rejected first: {rejected}"
                               if rejected else "")
            raise NoSolutionFound(status, index, problem, detail)
        self._model, self._shape = model, shape
        return self._solution(cycle, problem, status, xyz, build_time, start, rejected,
                              iterations, primal, dual)

    def _solution(self, cycle, problem, status, xyz, build_time, start, rejected, iterations,
                  primal, dual) -> QpSolution:
        x, y, z = xyz
        solution = QpSolution(True, x, y, z, self.condensed.jerks(x, cycle), status, self.name,
                              build_time, time.perf_counter() - start - build_time,
                              bool(rejected), rejected, iterations, primal, dual)
        return self._keep(cycle, solution)
