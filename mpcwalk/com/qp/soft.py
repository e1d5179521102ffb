r"""The QP of a cycle with its inequality rows softened under an exact (L1) penalty.

When the measured state leaves the QP of :class:`~mpcwalk.com.mpc.QpWalkingMpc` without a
solution (after a push, with the footsteps fixed, no jerk keeps the ZMP of the cart-table inside
the planned polygons), the closed loop still needs a jerk. This module solves the same
condensed problem :math:`\min \tfrac12 z^T H z + g^T z` s.t. :math:`A z = b`, :math:`C z \le u`
(:class:`~mpcwalk.com.qp.condensed.QpProblem`) with one slack per inequality row:

.. math::

    \min_{z, s} \; \tfrac12 z^T H z + g^T z + \rho\, \mathbf 1^T s + \tfrac12 \mu\, s^T s
    \quad \text{s.t.} \quad A z = b, \quad l - s \le C z \le u + s, \quad s \ge 0 .

With ``norm="linf"`` a single slack bounds every row's violation (:math:`l - s\mathbf 1 \le C z
\le u + s\mathbf 1`, :math:`\rho s`): the largest violation is penalised, which is exact as
well (for :math:`\rho` above the sum of the multipliers) and costs one variable instead of one
per row. The L1 penalty is *exact* (Fletcher, "Practical Methods of Optimization", 2nd ed., 1987,
section 14.3; Kerrigan and Maciejowski, "Soft constraints and exact penalty functions in model
predictive control", UKACC 2000): when :math:`\rho` exceeds the largest Lagrange multiplier of
the hard problem, the softened problem's solution *is* the hard one whenever the hard problem is
feasible (every slack 0), and otherwise its slacks trade the cost against the violation, the
violation approaching its least total as :math:`\rho` grows. The rows softened are all the
inequality rows: the ZMP in the support polygons, the CoM acceleration bounds and the terminal
rows; the equality rows stay hard. The small curvature :math:`\mu` on the slacks makes the
problem strictly convex without changing the exactness (its gradient vanishes at ``s = 0``).
Solved by DAQP's ``daqp.solve`` (Arnström et al. 2022, dual active set), on the whitened variables
of the condensed problem.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ...errors import NoSolutionFound, ParameterError
from .condensed import QpProblem

#: Default penalty :math:`\rho` per unit of violation of a row (in the rows' own units, metres
#: for the ZMP rows): well above the multipliers of the walking QPs.
DEFAULT_PENALTY = 1.0e3

#: Curvature :math:`\mu` of the slacks' small quadratic term :math:`\tfrac12 \mu\, s^T s`,
#: which makes the problem strictly convex for DAQP; its gradient is 0 at ``s = 0``, so the
#: penalty stays exact.
SLACK_CURVATURE = 1.0e-6

#: The violation norms penalised (:func:`solve_soft`).
NORMS = ("l1", "linf")

#: Stand-in for an infinite bound in DAQP's rows.
INFINITE = 1.0e30


@dataclass(frozen=True)
class SoftSolution:
    """The softened QP's answer.

    Attributes:
        x: ``(n,)`` decision variables.
        slacks: With ``norm="l1"``, ``(m,)`` violation of each finite inequality row (0 where it
            holds); with ``"linf"``, ``(1,)`` the largest.
        rows: Index in ``problem.C`` of the row of each slack (``"l1"``; empty for ``"linf"``).
        status: DAQP's status.
        norm: ``"l1"`` or ``"linf"``.
    """

    x: np.ndarray
    slacks: np.ndarray
    rows: np.ndarray
    status: str
    norm: str = "l1"

    @property
    def violation(self) -> float:
        """Total (``"l1"``) or largest (``"linf"``) violation of the inequality rows."""
        return float(self.slacks.sum())


def solve_soft(problem: QpProblem, penalty: float = DEFAULT_PENALTY, norm: str = "l1") -> SoftSolution:
    """Solve the softened problem (module docstring).

    Args:
        problem: The hard QP (padding rows with ``u = +inf`` are left out).
        penalty: :math:`\\rho` > 0.
        norm: ``"l1"``, one slack per row (the total violation penalised), or ``"linf"``, one
            slack for every row (the largest violation penalised: one variable more than the
            hard QP, so about as fast to solve).

    Raises:
        ParameterError: If the penalty is not a positive finite number.
        NoSolutionFound: If DAQP does not solve it (the equality rows alone infeasible).
    """
    if not (np.isfinite(penalty) and penalty > 0.0):
        raise ParameterError("penalty", penalty, "a finite number > 0")
    if norm not in NORMS:
        raise ParameterError("norm", norm, " or ".join(NORMS))
    import daqp  # noqa: PLC0415  (the qp extra)

    from .daqp_backend import daqp_status  # noqa: PLC0415

    rows = np.flatnonzero(np.isfinite(problem.u) | np.isfinite(problem.l))
    n, m, n_eq = problem.H.shape[0], len(rows), len(problem.b)
    upper_rows = np.flatnonzero(np.isfinite(problem.u[rows]))
    lower_rows = np.flatnonzero(np.isfinite(problem.l[rows]))
    slack = np.eye(m) if norm == "l1" else np.ones((m, 1))  # row i's violation <= (S s)_i
    p = slack.shape[1]
    hessian = np.zeros((n + p, n + p))
    hessian[:n, :n] = problem.H
    hessian[n:, n:] = SLACK_CURVATURE * np.eye(p)
    gradient = np.concatenate([problem.g, np.full(p, float(penalty))])
    general = np.vstack([np.hstack([problem.C[rows][upper_rows], -slack[upper_rows]]),  # C z - S s <= u
                         np.hstack([problem.C[rows][lower_rows], slack[lower_rows]]),  # C z + S s >= l
                         np.hstack([problem.A, np.zeros((n_eq, p))])])
    upper = np.concatenate([np.full(n + p, INFINITE), problem.u[rows][upper_rows],
                            np.full(len(lower_rows), INFINITE), problem.b])
    lower = np.concatenate([np.full(n, -INFINITE), np.zeros(p), np.full(len(upper_rows), -INFINITE),
                            problem.l[rows][lower_rows], problem.b])
    sense = np.zeros(len(upper), dtype=np.int32)
    sense[len(upper) - n_eq:] = 5  # equality rows: active and immutable
    x, _, exitflag, _ = daqp.solve(hessian, gradient, general, upper, lower, sense)
    status = daqp_status(exitflag)
    if exitflag != 1:
        raise NoSolutionFound(status, None, problem, "the softened QP")
    z = np.asarray(x, dtype=float)
    return SoftSolution(z[:n], np.maximum(z[n:], 0.0), rows if norm == "l1" else rows[:0], status, norm)


def soft_cycle_jerks(mpc: Any, state: Any, reference: Any, penalty: float = DEFAULT_PENALTY,
                     norm: str = "linf") -> tuple[np.ndarray, SoftSolution]:
    """The jerks ``(N, 2)`` of one cycle of a :class:`~mpcwalk.com.mpc.QpWalkingMpc`, softened.

    The cycle's data and hard problem come from the controller's public methods
    (:meth:`~mpcwalk.com.mpc.QpWalkingMpc.cycle_data`,
    :meth:`~mpcwalk.com.qp.condensed.CondensedQp.build`), so the softened problem is the one the
    controller would have solved. The default norm is ``"linf"`` (the largest excursion of the
    ZMP out of its polygons penalised), fast enough for the loop's every MPC period.
    """
    data = mpc.cycle_data(state, reference)
    solution = solve_soft(mpc.condensed.build(data), penalty, norm)
    return mpc.condensed.jerks(solution.x, data), solution
