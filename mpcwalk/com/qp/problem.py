"""Condensed prediction of the cart-table over a multi-rate horizon, and the costs.

The horizon has ``N`` MPC periods of ``m`` sampling periods ``T`` each. The jerk ``u_i`` is
constant over period ``i``; integrating it exactly at every sampling period gives, for the fine
step ``j = 1 .. N m`` after the current sample,

.. math::

    x(k + j) = A_T^j x(k) + \\Gamma_j u, \\qquad p(k + j) = C x(k + j),\\qquad
    \\Gamma_j = A_T \\Gamma_{j-1} + B_T e_{\\lfloor (j-1)/m \\rfloor}^T

with ``u = (u_0 .. u_{N-1})`` one axis' jerks [m/s^3]. The MPC samples are ``j = i m``. Both axes
use the same matrices; the decision vector stacks ``(u_x, u_y)``.

*Decision variables.* Each cost is a weighted least-squares residual of one axis' jerks. It is
first written on ``v``, with ``u = T v + t_0 u_{-1}``: the jerk increments
``du_i = u_i - u_{i-1}`` for the preview cost (``T`` lower triangular of ones, ``t_0`` ones),
whose Hessian is then at least ``2 R I``, and the jerks themselves for the Herdt cost
(``T = I``, ``t_0 = 0``). The Hessian ``H_v = 2 M_v^T W M_v`` (constant) is still badly
conditioned (about 7e9 for the preview cost at 5 ms x 320, 5e6 at 0.1 s x 16), so the QP is
solved in whitened variables ``w = L^T v`` with ``H_v = L L^T`` (Cholesky, once): the Hessian is
the identity, the linear term ``g`` is the only cost data that changes from cycle to cycle,
and the constraint rows are mapped by ``L^{-T}`` once, with the prediction. ``L^T`` is the
triangular factor of a QR factorisation of ``W^{1/2} M_v`` (``H_v`` is never formed), so the
unconstrained optimum is as accurate as a least-squares solve (1e-11 relative at 5 ms x 320,
where the normal equations lose five more digits), whatever the solver.

*Preview cost* (Kajita 2003, Katayama 1985): on the augmented state ``X_i = (e_i, dx_i)`` with
``e_i = p_i - p_ref,i`` and ``dx_i = x_i - x_{i-1}`` at MPC samples, and ``du_i = u_i - u_{i-1}``,

.. math::

    J = \\sum_{i=1}^{N-1} Q_e e_i^2 + dx_i^T Q_x dx_i + \\sum_{i=0}^{N-1} R\\, du_i^2
        + X_N^T P X_N

with ``P`` the Riccati solution of the preview controller at period ``m T``. ``X_N^T P X_N`` is
the exact infinite-horizon cost-to-go when the reference stays at ``p_ref(k + N m)`` after the
horizon, which is what the preview law assumes (its ``dp_ref = 0`` beyond ``N``), so the first
input of the unconstrained QP is the preview controller's.

*Herdt cost* (Wieber 2006, Herdt 2010), with ``jerk_weight = gamma``,
``zmp_centering_weight = beta``, ``com_velocity_weight = alpha``:

.. math::

    J = \\frac{\\gamma}{2} \\sum_{i=0}^{N-1} u_i^2
      + \\frac{\\beta}{2} \\sum_{i=1}^{N} (p_i - p_{ref,i})^2
      + \\frac{\\alpha}{2} \\sum_{i=1}^{N} (c'_i - v_{ref})^2
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_triangular

from ...params import PreviewWeights
from ..cart_table import CartTable
from .params import CostKind, QpParameters


@dataclass(frozen=True)
class Prediction:
    """Condensed prediction matrices of one axis (the same for x and y).

    Attributes:
        model: The cart-table at the sampling period ``T``.
        samples_per_period: ``m``, sampling periods per MPC period.
        period_count: ``N``, MPC periods in the horizon.
        state_from_state: ``(N m, 3, 3)`` ``A_T^j`` for ``j = 1 .. N m``.
        state_from_input: ``(N m, 3, N)`` ``Gamma_j``: effect of the jerks on ``x(k + j)``.
        zmp_from_state: ``(N m, 3)`` ``C A_T^j``.
        zmp_from_input: ``(N m, N)`` ``C Gamma_j``.
    """

    model: CartTable
    samples_per_period: int
    period_count: int
    state_from_state: np.ndarray
    state_from_input: np.ndarray
    zmp_from_state: np.ndarray
    zmp_from_input: np.ndarray

    @property
    def fine_count(self) -> int:
        """Number ``N m`` of sampling periods in the horizon."""
        return self.samples_per_period * self.period_count

    @property
    def mpc_steps(self) -> np.ndarray:
        """``(N,)`` fine steps ``j = m, 2m, .., N m`` of the MPC samples."""
        return self.samples_per_period * np.arange(1, self.period_count + 1)

    def coarse(self) -> tuple[np.ndarray, np.ndarray]:
        """``(N + 1, 3, 3)`` and ``(N + 1, 3, N)`` prediction at MPC samples ``i = 0 .. N``."""
        rows = self.mpc_steps - 1
        phi = np.concatenate([np.eye(3)[None], self.state_from_state[rows]])
        gamma = np.concatenate([np.zeros((1, 3, self.period_count)), self.state_from_input[rows]])
        return phi, gamma

    def predict_states(self, com_state: np.ndarray, jerks: np.ndarray) -> np.ndarray:
        """``(N m, 3, 2)`` states ``x(k+1) .. x(k+Nm)`` from ``(3, 2)`` state and ``(N, 2)`` jerks."""
        return (np.einsum("jab,bd->jad", self.state_from_state, com_state)
                + np.einsum("jan,nd->jad", self.state_from_input, jerks))


@functools.lru_cache(maxsize=32)
def prediction(sampling_period: float, samples_per_period: int, period_count: int,
               com_height: float, gravity: float) -> Prediction:
    """Build (once per argument set, then cached) the condensed prediction matrices.

    Args:
        sampling_period: ``T`` [s].
        samples_per_period: ``m``.
        period_count: ``N``.
        com_height: ``z_c`` [m].
        gravity: ``g`` [m/s^2].
    """
    model = CartTable(sampling_period, com_height, gravity)
    a, b, c = model.state_matrix, model.input_matrix, model.output_matrix
    count = samples_per_period * period_count
    phi = np.empty((count, 3, 3))
    gamma = np.empty((count, 3, period_count))
    current_phi, current_gamma = np.eye(3), np.zeros((3, period_count))
    for j in range(count):
        current_phi = a @ current_phi
        current_gamma = a @ current_gamma
        current_gamma[:, j // samples_per_period] += b
        phi[j], gamma[j] = current_phi, current_gamma
    for array in (phi, gamma):
        array.setflags(write=False)
    zmp_phi, zmp_gamma = c @ phi, np.einsum("a,jan->jn", c, gamma)
    return Prediction(model, samples_per_period, period_count, phi, gamma, zmp_phi, zmp_gamma)


@dataclass(frozen=True)
class CycleData:
    """Everything one QP cycle depends on, before condensing (shared by every back end).

    Attributes:
        sample: Index ``k`` of the current sample.
        com_state: ``(3, 2)`` current state ``[c, c', c'']`` of the x and y axes.
        previous_jerk: ``(2,)`` jerk of the previous MPC period [m/s^3].
        zmp_reference: ``(N + 1, 2)`` ZMP reference at the MPC samples ``k, k + m, .., k + N m``.
        constraint_steps: ``(S,)`` fine steps ``j`` (1-based) at which the ZMP is constrained.
        normals: ``(S, E, 2)`` unit outward normals of the support polygon at those samples
            (zero rows for unused edges).
        offsets: ``(S, E)`` offsets [m], already shrunk by the margin (``+inf`` for unused rows).
        terminal_normals: ``(E, 2)`` normals of the last polygon of the horizon.
        terminal_offsets: ``(E,)`` its offsets [m] (shrunk).
        acceleration_limit: Bound on ``|c''|`` of each axis at the MPC samples [m/s^2], or
            ``inf`` for none.
    """

    sample: int
    com_state: np.ndarray
    previous_jerk: np.ndarray
    zmp_reference: np.ndarray
    constraint_steps: np.ndarray
    normals: np.ndarray
    offsets: np.ndarray
    terminal_normals: np.ndarray
    terminal_offsets: np.ndarray
    acceleration_limit: float = np.inf


def input_map(kind: CostKind, period_count: int) -> tuple[np.ndarray, np.ndarray]:
    """``(T, t_0)`` with jerks ``u = T v + t_0 u_{-1}`` for the decision variables of ``kind``."""
    if kind is CostKind.PREVIEW:
        return np.tril(np.ones((period_count, period_count))), np.ones(period_count)
    return np.eye(period_count), np.zeros(period_count)


@dataclass(frozen=True)
class LeastSquaresCost:
    """``r(w)^T W r(w)`` with ``r(w) = M w + r_0`` for one axis, ``w`` the whitened variables.

    Attributes:
        matrix: ``M = M_v L^{-T}`` (R, N), on the decision variables ``w``.
        weight: ``W`` (R, R), symmetric positive semi-definite.
        kind: Which cost it is.
        hessian: ``2 M^T W M``, the identity (N, N).
        gradient_map: ``sqrt(2) Q^T F`` (N, R), so that ``g = gradient_map @ r_0`` (see
            :func:`_finish`).
        input_matrix: ``T L^{-T}`` (N, N): jerks ``u = T L^{-T} w + t_0 u_{-1}``.
        previous_input: ``t_0`` (N,).
    """

    matrix: np.ndarray
    weight: np.ndarray
    kind: CostKind
    hessian: np.ndarray
    gradient_map: np.ndarray
    input_matrix: np.ndarray
    previous_input: np.ndarray
    _offset_terms: tuple  # internal: how r_0 depends on the cycle data

    def residual_offset(self, cycle: CycleData) -> np.ndarray:
        """``(R, 2)`` offsets ``r_0`` of both axes for one cycle."""
        from_state, from_previous, from_reference, constant = self._offset_terms
        return (np.einsum("rb,bd->rd", from_state, cycle.com_state)
                + (from_previous[:, None] * cycle.previous_jerk)
                + from_reference @ cycle.zmp_reference + constant)

    def gradient(self, cycle: CycleData) -> np.ndarray:
        """``(N, 2)`` linear term of both axes.

        It is ``gradient_map @ r_0``, with the products by ``gradient_map`` made once.
        """
        from_state, from_previous, from_reference, constant = self._gradient_terms
        return (from_state @ cycle.com_state + (from_previous[:, None] * cycle.previous_jerk)
                + from_reference @ cycle.zmp_reference + constant)

    @functools.cached_property
    def _gradient_terms(self) -> tuple:
        return tuple(self.gradient_map @ term for term in self._offset_terms)

    def gradient_terms(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(G_s, g_p, G_r, g_0)``: ``g = G_s x(k) + g_p u_{-1} + G_r p_ref + g_0`` per axis.

        Shapes ``(N, 3)``, ``(N,)``, ``(N, N + 1)`` and ``(N, 2)`` (the constant differs by axis).
        """
        return self._gradient_terms

    def value(self, variables: np.ndarray, cycle: CycleData) -> float:
        """Cost of ``(N, 2)`` decision variables (both axes)."""
        residual = self.matrix @ variables + self.residual_offset(cycle)
        return float(np.einsum("rd,rs,sd->", residual, self.weight, residual))

    def jerks(self, variables: np.ndarray, previous_jerk: np.ndarray) -> np.ndarray:
        """``(N, 2)`` jerks [m/s^3] from ``(N, 2)`` decision variables."""
        return self.input_matrix @ variables + (self.previous_input[:, None] * previous_jerk)

    def variables(self, jerks: np.ndarray, previous_jerk: np.ndarray) -> np.ndarray:
        """``(N, 2)`` decision variables of ``(N, 2)`` jerks (inverse of :meth:`jerks`)."""
        return np.linalg.solve(self.input_matrix,
                               jerks - (self.previous_input[:, None] * previous_jerk))


def _finish(matrix_of_jerks, weight_root, kind, terms) -> LeastSquaresCost:
    """Change from jerks to the decision variables of ``kind``, then whiten them.

    ``weight_root`` is ``F`` with ``W = F^T F``. With the thin QR factorisation
    ``F M_v = Q R`` (never forming the badly conditioned ``M_v^T W M_v``), the cost is
    ``|R v + Q^T F r_0|^2`` up to a constant, so ``w = sqrt(2) R v`` gives
    ``1/2 w^T w + sqrt(2) (Q^T F r_0)^T w``.
    """
    from_state, from_previous, from_reference, constant = terms
    t, t0 = input_map(kind, matrix_of_jerks.shape[1])
    matrix = matrix_of_jerks @ t
    terms = (from_state, from_previous + matrix_of_jerks @ t0, from_reference, constant)
    q, r = np.linalg.qr(weight_root @ matrix)
    signs = np.where(np.diag(r) < 0, -1.0, 1.0)
    q, r = q * signs, signs[:, None] * r
    inverse = solve_triangular(r, np.eye(len(r))) / np.sqrt(2.0)  # v = inverse @ w
    return LeastSquaresCost(matrix @ inverse, weight_root.T @ weight_root, kind, np.eye(len(r)),
                            np.sqrt(2.0) * q.T @ weight_root, t @ inverse, t0, terms)


def preview_cost(pred: Prediction, weights: PreviewWeights, riccati: np.ndarray) -> LeastSquaresCost:
    """Kajita's cost on the augmented state, with ``riccati`` (4x4) as terminal weight."""
    n = pred.period_count
    phi, gamma = pred.coarse()
    c = pred.model.output_matrix
    rows = 4 * n + n
    matrix = np.zeros((rows, n))
    from_state = np.zeros((rows, 3))
    from_reference = np.zeros((rows, n + 1))
    from_previous = np.zeros(rows)
    weight = np.zeros((rows, rows))  # its root F, W = F^T F
    stage = np.sqrt(np.diag([weights.zmp_error_weight, *weights.state_increment_weight]))
    terminal = np.linalg.cholesky(riccati).T
    for i in range(1, n + 1):
        top = 4 * (i - 1)
        matrix[top] = c @ gamma[i]
        matrix[top + 1: top + 4] = gamma[i] - gamma[i - 1]
        from_state[top] = c @ phi[i]
        from_state[top + 1: top + 4] = phi[i] - phi[i - 1]
        from_reference[top, i] = -1.0
        weight[top: top + 4, top: top + 4] = terminal if i == n else stage
    start = 4 * n
    matrix[start:] = np.eye(n) - np.eye(n, k=-1)  # du_i = u_i - u_{i-1}
    from_previous[start] = -1.0
    weight[start:, start:] = np.sqrt(weights.input_increment_weight) * np.eye(n)
    terms = (from_state, from_previous, from_reference, np.zeros((rows, 2)))
    return _finish(matrix, weight, CostKind.PREVIEW, terms)


def herdt_cost(pred: Prediction, qp_params: QpParameters) -> LeastSquaresCost:
    """Jerk, ZMP-centring and CoM-velocity cost (Wieber 2006, Herdt 2010)."""
    n = pred.period_count
    phi, gamma = pred.coarse()
    c = pred.model.output_matrix
    rows = 3 * n
    matrix = np.vstack([np.eye(n), c @ gamma[1:], gamma[1:, 1, :]])
    from_state = np.vstack([np.zeros((n, 3)), c @ phi[1:], phi[1:, 1, :]])
    from_reference = np.zeros((rows, n + 1))
    from_reference[n: 2 * n, 1:] = -np.eye(n)
    constant = np.zeros((rows, 2))
    constant[2 * n:] = -np.asarray(qp_params.com_velocity_reference, dtype=float)
    weight = np.sqrt(0.5 * np.diag(np.repeat(
        [qp_params.jerk_weight, qp_params.zmp_centering_weight, qp_params.com_velocity_weight], n)))
    terms = (from_state, np.zeros(rows), from_reference, constant)
    return _finish(matrix, weight, CostKind.HERDT, terms)
