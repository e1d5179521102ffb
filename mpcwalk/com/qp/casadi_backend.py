"""An independent, sparse multiple-shooting formulation of the same QP, solved by casadi.

It is written from the cycle data alone, without the condensed prediction matrices: the decision
variables are the states ``X_i = [c, c', c'']`` at the MPC samples and the jerks ``U_i`` of both
axes, linked by the cart-table at the MPC period (closed-form matrices of
:class:`~mpcwalk.com.cart_table.CartTable`),

.. math::

    X_{i+1} = A_{mT} X_i + B_{mT} U_i, \\qquad X_0 = x(k),

the ZMP at fine step ``j = i m + l`` (``1 <= l <= m``) is ``C (A_{lT} X_i + B_{lT} U_i)``, and the
cost is written directly on ``X`` and ``U`` (no change of variables). The QP is handed to
``casadi.qpsol`` with the plugin ``qp_params.casadi_plugin``: ``qrqp`` (casadi's own active-set
solver) by default; ``qpoases``, ``osqp``, ``proxqp``, ``highs``, ``daqp``, ``hpipm`` ... are
bundled with the casadi 3.8 wheel. It serves as a cross-check of :mod:`mpcwalk.com.qp.condensed`.
A failure raises :class:`~mpcwalk.errors.NoSolutionFound` whose ``problem`` is the dict of
``qpsol`` arguments (``p``, ``lbg``, ``ubg``).
"""

from __future__ import annotations

import time

import numpy as np

from ...errors import MissingDependency, NoSolutionFound
from ..cart_table import CartTable
from .condensed import CondensedQp
from .params import CostKind, QpParameters, TerminalCondition
from .problem import CycleData
from .solution import QpSolution

#: Options of the casadi QP plugins for about 1e-9 accuracy and no printing.
_PLUGIN_OPTIONS = {
    "qpoases": {"printLevel": "none", "sparse": True, "terminationTolerance": 1e-10},
    "osqp": {"osqp": {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iter": 400_000, "polish": True,
                      "verbose": False}},
    "qrqp": {"print_iter": False, "print_header": False, "print_info": False},
}


class CasadiBackend:
    """Multiple-shooting QP through ``casadi.qpsol`` (built once per constraint layout, cached).

    Args:
        condensed: The condensed builder (only its settings are used: cost weights, terminal
            condition, which constraints).
        qp_params: Settings.
    """

    def __init__(self, condensed: CondensedQp, qp_params: QpParameters):
        try:
            import casadi
        except ImportError as error:  # pragma: no cover - casadi is a dependency
            raise MissingDependency("casadi", "all") from error
        self._casadi = casadi
        self.condensed = condensed
        self.qp_params = qp_params
        self.name = f"casadi-{qp_params.casadi_plugin}"
        self._solvers: dict = {}
        self._previous: np.ndarray | None = None
        self._weights = None
        self._riccati = None

    def reset(self) -> None:
        """Forget the previous solution."""
        self._previous = None

    def _build(self, steps: tuple[int, ...], edges: int):
        ca = self._casadi
        pred, cond = self.condensed.pred, self.condensed
        m, n = pred.samples_per_period, pred.period_count
        base = pred.model
        coarse = CartTable(base.sampling_period * m, base.com_height, base.gravity)
        a, b, c = coarse.state_matrix, coarse.input_matrix, base.output_matrix
        states = ca.SX.sym("X", 3 * (n + 1), 2)
        jerks = ca.SX.sym("U", n, 2)
        x0, u_prev = ca.SX.sym("x0", 3, 2), ca.SX.sym("u_prev", 1, 2)
        zmp_ref = ca.SX.sym("zmp_ref", n + 1, 2)
        normals = ca.SX.sym("normals", len(steps) * edges, 2)
        end_normals = ca.SX.sym("end_normals", edges, 2)
        x = [states[3 * i: 3 * i + 3, :] for i in range(n + 1)]
        equalities = [x[0] - x0]
        equalities += [x[i + 1] - (ca.mtimes(a, x[i]) + ca.mtimes(b.reshape(3, 1), jerks[i, :]))
                       for i in range(n)]
        inequalities = []
        if cond.constrained:
            for s, step in enumerate(steps):
                period, offset = (step - 1) // m, step - m * ((step - 1) // m)
                within = CartTable(offset * base.sampling_period, base.com_height, base.gravity)
                zmp = (ca.mtimes((c @ within.state_matrix).reshape(1, 3), x[period])
                       + float(c @ within.input_matrix) * jerks[period, :])  # (1, 2)
                inequalities += [ca.mtimes(normals[s * edges + e, :], zmp.T) for e in range(edges)]
            if cond.bounds_acceleration:
                inequalities += [x[i][2, axis] for axis in (0, 1) for i in range(1, n + 1)]
            if cond.terminal is TerminalCondition.STOP:
                equalities.append(x[n][1:3, :])
            elif cond.terminal is TerminalCondition.CAPTURE_POINT:
                dcm = x[n][0, :] + x[n][1, :] / cond.omega
                inequalities += [ca.mtimes(end_normals[e, :], dcm.T) for e in range(edges)]
        equality = ca.vertcat(*[ca.vec(item) for item in equalities])
        g = ca.vertcat(equality, *inequalities)
        w = ca.vertcat(ca.vec(states), ca.vec(jerks))
        p = ca.vertcat(ca.vec(x0), ca.vec(u_prev), ca.vec(zmp_ref), ca.vec(normals),
                       ca.vec(end_normals))
        cost = self._cost(ca, x, jerks, u_prev, zmp_ref, c, n)
        plugin = self.qp_params.casadi_plugin
        options = {"error_on_fail": False}
        options.update(_PLUGIN_OPTIONS.get(plugin, {}))
        solver = ca.qpsol("mpcwalk_qp", plugin, {"x": w, "p": p, "f": cost, "g": g}, options)
        residual = ca.Function("g", [w, p], [g])
        return solver, residual, equality.shape[0]

    def _cost(self, ca, x, jerks, u_prev, zmp_ref, c, n):
        q = self.qp_params
        if self.condensed.cost.kind is CostKind.HERDT:
            cost = q.jerk_weight / 2 * ca.sumsqr(jerks)
            for i in range(1, n + 1):
                cost += q.zmp_centering_weight / 2 * ca.sumsqr(ca.mtimes(c.reshape(1, 3), x[i])
                                                               - zmp_ref[i, :])
                cost += q.com_velocity_weight / 2 * ca.sumsqr(
                    x[i][1, :] - ca.DM(np.asarray(q.com_velocity_reference)).T)
            return cost
        weights = self._weights
        stage = np.diag([weights.zmp_error_weight, *weights.state_increment_weight])
        cost = 0
        previous = u_prev
        for i in range(n):
            cost += weights.input_increment_weight * ca.sumsqr(jerks[i, :] - previous)
            previous = jerks[i, :]
        for i in range(1, n + 1):
            error = ca.mtimes(c.reshape(1, 3), x[i]) - zmp_ref[i, :]
            augmented = ca.vertcat(error, x[i] - x[i - 1])  # (4, 2)
            weight = self._riccati if i == n else stage
            cost += ca.trace(ca.mtimes([augmented.T, ca.DM(weight), augmented]))
        return cost

    def configure_preview(self, weights, riccati: np.ndarray) -> None:
        """Preview-cost weights and the terminal Riccati matrix (set by the controller)."""
        self._weights, self._riccati = weights, riccati

    def solve(self, cycle: CycleData, index: int | None = None) -> QpSolution:
        """Build the parameters, solve with casadi and check the result."""
        start = time.perf_counter()
        key = (tuple(int(j) for j in cycle.constraint_steps), cycle.normals.shape[1])
        if key not in self._solvers:
            if len(self._solvers) >= 64:
                self._solvers.clear()
            self._solvers[key] = self._build(*key)
        solver, residual, equalities = self._solvers[key]
        p = np.concatenate([cycle.com_state.reshape(-1, order="F"), cycle.previous_jerk,
                            cycle.zmp_reference.reshape(-1, order="F"),
                            cycle.normals.reshape(-1, 2).reshape(-1, order="F"),
                            cycle.terminal_normals.reshape(-1, order="F")])
        lower, upper = self._bounds(cycle, equalities)
        build_time = time.perf_counter() - start
        arguments = {"p": p, "lbg": lower, "ubg": upper}
        if self.qp_params.warm_start and self._previous is not None:
            arguments["x0"] = self._previous
        result = solver(**arguments)
        stats = solver.stats()
        w = np.asarray(result["x"]).ravel()
        g = np.asarray(residual(w, p)).ravel()
        violation = float(np.max(np.maximum(g - upper, lower - g), initial=0.0))
        status = str(stats.get("return_status", "unknown"))
        if not stats.get("success", False) or violation > self.qp_params.residual_tolerance:
            raise NoSolutionFound(f"CASADI_{status}", index, {"p": p, "lbg": lower, "ubg": upper},
                                  f"{self.name}: constraint violation {violation:.3g}")
        n = self.condensed.pred.period_count
        jerks = w[6 * (n + 1):].reshape(2, n).T
        self._previous = w
        return QpSolution(True, w, np.zeros(0), np.asarray(result["lam_g"]).ravel(), jerks, status,
                          self.name, build_time, time.perf_counter() - start - build_time,
                          primal_residual=violation)

    def _bounds(self, cycle: CycleData, equalities: int) -> tuple[np.ndarray, np.ndarray]:
        cond = self.condensed
        n = cond.pred.period_count
        lower, upper = [np.zeros(equalities)], [np.zeros(equalities)]
        if cond.constrained:
            offsets = cycle.offsets.reshape(-1)
            lower.append(np.full(len(offsets), -np.inf))
            upper.append(offsets)
            if cond.bounds_acceleration:
                limit = cycle.acceleration_limit
                lower.append(np.full(2 * n, -limit))
                upper.append(np.full(2 * n, limit))
            if cond.terminal is TerminalCondition.CAPTURE_POINT:
                lower.append(np.full(len(cycle.terminal_offsets), -np.inf))
                upper.append(cycle.terminal_offsets)
        return np.concatenate(lower), np.concatenate(upper)
