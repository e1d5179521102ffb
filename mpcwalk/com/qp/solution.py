"""The result of one QP solve, with its diagnostics, and the check every solution goes through."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .condensed import QpProblem


@dataclass(frozen=True)
class QpSolution:
    """One solve of one cycle.

    Attributes:
        found: Whether a solution passed the checks (always True when returned by a back end:
            a failure raises :class:`~mpcwalk.errors.NoSolutionFound`).
        x: ``(2 N,)`` decision variables ``(v_x, v_y)`` (see :func:`~mpcwalk.com.qp.problem.input_map`).
        y: Multipliers of the equality rows.
        z: Multipliers of the inequality rows.
        jerks: ``(N, 2)`` jerks of the horizon, one row per MPC period [m/s^3].
        status: Status of the solve that was kept (for example ``PROXQP_SOLVED``).
        solver: Name of the back end.
        build_time: Time to build the QP [s] (filled in by the controller).
        solve_time: Time spent in the solver(s) [s], fallback included.
        fell_back: True if the warm-started solve was rejected and a cold solve was used.
        rejected_status: Status of the rejected warm-started solve ("" if none).
        iterations: Solver iterations of the kept solve (0 when unknown).
        primal_residual: Largest constraint violation [m].
        dual_residual: Relative dual residual ``|Hx + g + A^T y + C^T z| / scale``.
        attempts: Every solve of the cycle's fallback chain, in order (``"daqp warm: DAQP_SOLVED"``,
            ...); empty for the exact unconstrained shortcut.
        active_rows: Rows active at the solution (0 when unknown or for the shortcut).
    """

    found: bool
    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    jerks: np.ndarray
    status: str
    solver: str
    build_time: float = 0.0
    solve_time: float = 0.0
    fell_back: bool = False
    rejected_status: str = ""
    iterations: int = 0
    primal_residual: float = 0.0
    dual_residual: float = 0.0
    attempts: tuple[str, ...] = ()
    active_rows: int = 0

    @property
    def cycle_time(self) -> float:
        """Build plus solve time [s]."""
        return self.build_time + self.solve_time


def check_solution(problem: QpProblem, x, y, z, tolerance: float) -> tuple[bool, float, float, str]:
    """Independent check of a candidate solution.

    Args:
        problem: The QP.
        x: Primal candidate (or None).
        y: Equality multipliers (or None: the dual residual is then not checked).
        z: Inequality multipliers (or None).
        tolerance: Largest constraint violation [m] and relative dual residual.

    Returns:
        ``(ok, primal_residual, dual_residual, reason)``.
    """
    if x is None or not np.all(np.isfinite(x)):
        return False, np.inf, np.inf, "no finite primal solution"
    primal = problem.primal_residual(x)
    dual = 0.0
    if y is not None and z is not None:
        y = np.zeros(len(problem.b)) if len(y) != len(problem.b) else y
        z = np.where(np.isfinite(problem.u), z, 0.0) if len(z) == len(problem.u) else None
        if z is not None:
            dual = problem.dual_residual(x, y, z)
    if primal > tolerance:
        return False, primal, dual, f"constraint violation {primal:.3g} > {tolerance:g}"
    if dual > tolerance:
        return False, primal, dual, f"dual residual {dual:.3g} > {tolerance:g}"
    return True, primal, dual, ""
