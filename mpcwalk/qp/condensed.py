"""Assembly of the condensed QP of one cycle from its :class:`~mpcwalk.qp.problem.CycleData`."""

from __future__ import annotations

import numpy as np

from .constraints import ConstraintMaps, acceleration_rows, terminal_rows, zmp_rows
from .params import QpParameters, TerminalCondition
from .problem import CycleData, LeastSquaresCost, Prediction, QpProblem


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

    @property
    def variable_count(self) -> int:
        """Number ``2 N`` of decision variables."""
        return self.hessian.shape[0]

    def build(self, cycle: CycleData) -> QpProblem:
        """The QP of one cycle."""
        g = self.cost.gradient(cycle).T.reshape(-1)  # (u_x..., u_y...)
        n = self.variable_count
        a, b = np.zeros((0, n)), np.zeros(0)
        c, l, u = np.zeros((0, n)), np.zeros(0), np.zeros(0)  # noqa: E741
        if self.constrained:
            blocks = [zmp_rows(self.maps, cycle)]
            blocks = [(blocks[0][0], np.full(len(blocks[0][1]), -np.inf), blocks[0][1])]
            if self.bounds_acceleration:
                blocks.append(acceleration_rows(self.maps, cycle))
            a, b, c_end, u_end = terminal_rows(self.maps, cycle, self.terminal, self.omega)
            if len(u_end):
                blocks.append((c_end, np.full(len(u_end), -np.inf), u_end))
            c = np.vstack([block[0] for block in blocks])
            l = np.concatenate([block[1] for block in blocks])  # noqa: E741
            u = np.concatenate([block[2] for block in blocks])
        return QpProblem(self.hessian, g, a, b, c, l, u)

    def jerks(self, x: np.ndarray, cycle: CycleData) -> np.ndarray:
        """``(N, 2)`` jerks [m/s^3] of a solution ``x = (v_x, v_y)``."""
        return self.cost.jerks(x.reshape(2, -1).T, cycle.previous_jerk)

    def unconstrained_jerks(self, cycle: CycleData) -> np.ndarray:
        """``(N, 2)`` jerks minimising the cost alone (a dense linear solve), for checks."""
        variables = -np.linalg.solve(self.cost.hessian, self.cost.gradient(cycle))
        return self.cost.jerks(variables, cycle.previous_jerk)
