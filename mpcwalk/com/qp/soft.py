r"""The QP of a cycle with its inequality rows softened under an exact (L1) penalty.

When the measured state leaves the QP of :class:`~mpcwalk.com.mpc.QpWalkingMpc` without a
solution (after a push, with the footsteps fixed, no jerk keeps the ZMP of the cart-table inside
the planned polygons), the closed loop still needs a jerk. This module solves the same
condensed problem :math:`\min \tfrac12 z^T H z + g^T z` s.t. :math:`A z = b`, :math:`C z \le u`
(:class:`~mpcwalk.com.qp.condensed.QpProblem`) with one slack per inequality row:

.. math::

    \min_{z, s} \; \tfrac12 z^T H z + g^T z + \rho\, \mathbf 1^T s + \tfrac12 \mu\, s^T s
    \quad \text{s.t.} \quad A z = b, \quad l - s \le C z \le u + s, \quad s \ge 0 .

The L1 penalty is *exact* (Fletcher, "Practical Methods of Optimization", 2nd ed., 1987,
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

#: Stand-in for an infinite bound in DAQP's rows.
INFINITE = 1.0e30


@dataclass(frozen=True)
class SoftSolution:
    """The softened QP's answer.

    Attributes:
        x: ``(n,)`` decision variables.
        slacks: ``(m,)`` violation of each finite side of the inequality rows (0 where it holds):
            the upper sides first, then the lower ones.
        rows: Index in ``problem.C`` of the row of each slack.
        status: DAQP's status.
    """

    x: np.ndarray
    slacks: np.ndarray
    rows: np.ndarray
    status: str

    @property
    def violation(self) -> float:
        """Total violation :math:`\\mathbf 1^T s` of the inequality rows."""
        return float(self.slacks.sum())


def solve_soft(problem: QpProblem, penalty: float = DEFAULT_PENALTY) -> SoftSolution:
    """Solve the softened problem (module docstring).

    Args:
        problem: The hard QP (padding rows with ``u = +inf`` are left out).
        penalty: :math:`\\rho` > 0.

    Raises:
        ParameterError: If the penalty is not a positive finite number.
        NoSolutionFound: If DAQP does not solve it (the equality rows alone infeasible).
    """
    if not (np.isfinite(penalty) and penalty > 0.0):
        raise ParameterError("penalty", penalty, "a finite number > 0")
    import daqp  # noqa: PLC0415  (the qp extra)

    from .daqp_backend import daqp_status  # noqa: PLC0415

    rows = np.flatnonzero(np.isfinite(problem.u) | np.isfinite(problem.l))
    n, m, n_eq = problem.H.shape[0], len(rows), len(problem.b)
    upper_rows = np.flatnonzero(np.isfinite(problem.u[rows]))
    lower_rows = np.flatnonzero(np.isfinite(problem.l[rows]))
    hessian = np.zeros((n + m, n + m))
    hessian[:n, :n] = problem.H
    hessian[n:, n:] = SLACK_CURVATURE * np.eye(m)
    gradient = np.concatenate([problem.g, np.full(m, float(penalty))])
    slack = np.eye(m)
    general = np.vstack([np.hstack([problem.C[rows][upper_rows], -slack[upper_rows]]),  # C z - s <= u
                         np.hstack([problem.C[rows][lower_rows], slack[lower_rows]]),  # C z + s >= l
                         np.hstack([problem.A, np.zeros((n_eq, m))])])
    upper = np.concatenate([np.full(n + m, INFINITE), problem.u[rows][upper_rows],
                            np.full(len(lower_rows), INFINITE), problem.b])
    lower = np.concatenate([np.full(n, -INFINITE), np.zeros(m), np.full(len(upper_rows), -INFINITE),
                            problem.l[rows][lower_rows], problem.b])
    sense = np.zeros(len(upper), dtype=np.int32)
    sense[len(upper) - n_eq:] = 5  # equality rows: active and immutable
    x, _, exitflag, _ = daqp.solve(hessian, gradient, general, upper, lower, sense)
    status = daqp_status(exitflag)
    if exitflag != 1:
        raise NoSolutionFound(status, None, problem, "the softened QP")
    z = np.asarray(x, dtype=float)
    return SoftSolution(z[:n], np.maximum(z[n:], 0.0), rows, status)


def soft_cycle_jerks(mpc: Any, state: Any, reference: Any,
                     penalty: float = DEFAULT_PENALTY) -> tuple[np.ndarray, SoftSolution]:
    """The jerks ``(N, 2)`` of one cycle of a :class:`~mpcwalk.com.mpc.QpWalkingMpc`, softened.

    The cycle's data and hard problem come from the controller's public methods
    (:meth:`~mpcwalk.com.mpc.QpWalkingMpc.cycle_data`,
    :meth:`~mpcwalk.com.qp.condensed.CondensedQp.build`), so the softened problem is the one the
    controller would have solved.
    """
    data = mpc.cycle_data(state, reference)
    solution = solve_soft(mpc.condensed.build(data), penalty)
    return mpc.condensed.jerks(solution.x, data), solution
