"""The condensed QP of one cycle (:class:`QpProblem`) and its builder (:class:`CondensedQp`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .constraints import ConstraintMaps, terminal_rows
from .params import QpParameters, TerminalCondition
from .problem import CycleData, LeastSquaresCost, Prediction


@dataclass(frozen=True)
class QpProblem:
    """One condensed QP: ``min 1/2 z^T H z + g^T z`` s.t. ``A z = b``, ``l <= C z <= u``.

    ``z = (w_x, w_y)`` stacks the (whitened) decision variables of both axes; the jerks are
    :meth:`LeastSquaresCost.jerks` of them. Rows of ``C`` with ``u = +inf``
    are padding (unused polygon edges).

    Attributes:
        H: ``(n, n)`` Hessian.
        g: ``(n,)`` linear term.
        A: ``(n_eq, n)`` equality matrix.
        b: ``(n_eq,)`` equality vector.
        C: ``(n_in, n)`` inequality matrix.
        l: ``(n_in,)`` lower bounds (``-inf``).
        u: ``(n_in,)`` upper bounds.
    """

    H: np.ndarray
    g: np.ndarray
    A: np.ndarray
    b: np.ndarray
    C: np.ndarray
    l: np.ndarray  # noqa: E741
    u: np.ndarray

    def primal_residual(self, z: np.ndarray) -> float:
        """Largest violation of the constraints by ``z`` (0 if feasible)."""
        violation = 0.0
        if len(self.b):
            violation = float(np.abs(self.A @ z - self.b).max())
        if len(self.u):
            cz = self.C @ z
            violation = max(violation, float(np.maximum(cz - self.u, self.l - cz).max()), 0.0)
        return violation

    def dual_residual(self, z: np.ndarray, y: np.ndarray, w: np.ndarray) -> float:
        """``|H z + g + A^T y + C^T w|_inf`` relative to the size of its terms."""
        terms = [self.H @ z, self.g]
        if len(self.b):  # an empty A^T y is zero: it changes neither the sum nor the scale
            terms.append(self.A.T @ y)
        if len(self.u):
            terms.append(self.C.T @ w)
        scale, total = 1.0, terms[0]
        for index, term in enumerate(terms):
            if term.size:
                scale = max(scale, float(np.abs(term).max()))
            if index:
                total = total + term
        return float(np.abs(total).max(initial=0.0)) / scale

    def to_qpsolvers(self):
        """The same problem as a :class:`qpsolvers.Problem` (``G z <= h``, padding rows dropped)."""
        import qpsolvers

        upper, lower = np.isfinite(self.u), np.isfinite(self.l)
        g_rows = np.vstack([self.C[upper], -self.C[lower]])
        h = np.concatenate([self.u[upper], -self.l[lower]])
        return qpsolvers.Problem(
            P=np.array(self.H), q=np.array(self.g), G=g_rows if len(h) else None,
            h=h if len(h) else None,
            A=np.array(self.A) if len(self.b) else None, b=np.array(self.b) if len(self.b) else None,
        )

    def save(self, path: str) -> None:
        """Write the matrices to an ``.npz`` file."""
        np.savez(path, H=self.H, g=self.g, A=self.A, b=self.b, C=self.C, l=self.l, u=self.u)


class CondensedQp:
    """Builds ``(H, g, A, b, C, l, u)`` for a cycle; ``H`` is built once.

    Args:
        pred: Prediction matrices.
        cost: The cost (its Hessian is constant).
        qp_params: Which constraints to impose.
        omega: ``sqrt(g / z_c)`` [1/s] for the capture-point condition.
    """

    def __init__(self, pred: Prediction, cost: LeastSquaresCost, qp_params: QpParameters,
                 omega: float, bounds_acceleration: bool = False):
        self.pred = pred
        self.cost = cost
        self.constrained = qp_params.constrained
        self.terminal = TerminalCondition(qp_params.terminal) if self.constrained else (
            TerminalCondition.NONE)
        self.omega = omega
        self.bounds_acceleration = self.constrained and bounds_acceleration
        self.maps = ConstraintMaps.build(pred, cost.input_matrix, cost.previous_input)
        n = cost.hessian.shape[0]
        self.hessian = np.zeros((2 * n, 2 * n))
        self.hessian[:n, :n] = self.hessian[n:, n:] = cost.hessian
        self.hessian.setflags(write=False)
        half = self.maps.acceleration_input.shape[1]
        self._acceleration_matrix = np.zeros((2 * half, 2 * half))
        self._acceleration_matrix[:half, :half] = self.maps.acceleration_input
        self._acceleration_matrix[half:, half:] = self.maps.acceleration_input
        self._acceleration_matrix.setflags(write=False)
        self._no_rows, self._no_values = np.zeros((0, 2 * n)), np.zeros(0)
        for array in (self._no_rows, self._no_values):
            array.setflags(write=False)

    @property
    def variable_count(self) -> int:
        """Number ``2 N`` of decision variables."""
        return self.hessian.shape[0]

    def build(self, cycle: CycleData) -> QpProblem:
        """The QP of one cycle.

        The same rows as :func:`zmp_rows`, :func:`acceleration_rows` and :func:`terminal_rows`
        stacked, written straight into freshly allocated arrays (the constant acceleration block
        is copied from a matrix built once).
        """
        g = self.cost.gradient(cycle).T.reshape(-1)  # (u_x..., u_y...)
        n = self.variable_count
        if not self.constrained:
            return QpProblem(self.hessian, g, self._no_rows, self._no_values, self._no_rows,
                             self._no_values, self._no_values)
        maps = self.maps
        normals = cycle.normals
        steps, edges = normals.shape[0], normals.shape[1]
        zmp_count = steps * edges
        if self.terminal is TerminalCondition.NONE:
            a, b, c_end, u_end = self._no_rows, self._no_values, self._no_rows, self._no_values
        else:
            a, b, c_end, u_end = terminal_rows(maps, cycle, self.terminal, self.omega)
        acc_count = n if self.bounds_acceleration else 0
        total = zmp_count + acc_count + len(u_end)
        c = np.empty((total, n))
        l = np.empty(total)  # noqa: E741
        u = np.empty(total)
        rows = cycle.constraint_steps - 1
        zmp_input = maps.zmp_input[rows]  # (S, N)
        free_zmp = (maps.zmp_state[rows] @ cycle.com_state
                    + (maps.zmp_previous[rows][:, None] * cycle.previous_jerk))  # (S, 2)
        # Row (s, e) is (n_x C Gamma_s, n_y C Gamma_s): one product over (s, (e, axis), N).
        np.multiply(normals.reshape(steps, 2 * edges)[:, :, None], zmp_input[:, None, :],
                    out=c[:zmp_count].reshape(steps, 2 * edges, n // 2))
        l[:zmp_count] = -np.inf
        np.subtract(cycle.offsets, np.einsum("sed,sd->se", normals, free_zmp),
                    out=u[:zmp_count].reshape(steps, edges))
        end = zmp_count
        if acc_count:
            c[end: end + acc_count] = self._acceleration_matrix
            free = (maps.acceleration_state @ cycle.com_state
                    + (maps.acceleration_previous[:, None] * cycle.previous_jerk)).T.reshape(-1)
            limit = cycle.acceleration_limit
            np.subtract(-limit, free, out=l[end: end + acc_count])
            np.subtract(limit, free, out=u[end: end + acc_count])
            end += acc_count
        if len(u_end):
            c[end:] = c_end
            l[end:] = -np.inf
            u[end:] = u_end
        return QpProblem(self.hessian, g, a, b, c, l, u)

    def jerks(self, x: np.ndarray, cycle: CycleData) -> np.ndarray:
        """``(N, 2)`` jerks [m/s^3] of a solution ``x = (v_x, v_y)``."""
        return self.cost.jerks(x.reshape(2, -1).T, cycle.previous_jerk)

    def unconstrained_jerks(self, cycle: CycleData) -> np.ndarray:
        """``(N, 2)`` jerks minimising the cost alone (a dense linear solve), for checks."""
        variables = -np.linalg.solve(self.cost.hessian, self.cost.gradient(cycle))
        return self.cost.jerks(variables, cycle.previous_jerk)
