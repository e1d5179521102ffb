"""The QP of one cycle of the velocity-driven walk (Herdt et al. 2010), condensed.

Decision variables, both axes: the jerks ``u_x, u_y`` (``N`` each, constant over an MPC period)
and the positions ``f_x, f_y`` of the ``F`` footsteps of the horizon not yet placed,
``z = (u_x, u_y, f_x, f_y)``. With the condensed prediction of :func:`mpcwalk.com.qp.problem.prediction`
(``c'_i = V_s x + V_u u``, ``p_i = Z_s x + Z_u u`` at the MPC samples, per axis) and the ZMP
centring reference ``z_i = z^0_i + W_i f`` (support centres, :mod:`~mpcwalk.com.velocity.horizon`):

.. math::

    \\min_{u, f} \\; \\frac{\\alpha}{2} \\sum_{i=1}^{N} \\|c'_i - R(\\theta_i) v_{cmd}\\|^2
        + \\frac{\\beta}{2} \\sum_{i=1}^{N} \\|p_i - z^0_i - W_i f\\|^2
        + \\frac{\\gamma}{2} \\sum_{i=0}^{N-1} \\|u_i\\|^2

subject to, at the key samples ``j`` of :class:`~mpcwalk.com.qp.sampling.KeySampler`,
``n_e^T p(k + j) <= d_e - \\delta_j + \\sum_q w_{j,q} n_e^T f_q`` (the rotated polygons of
:class:`~mpcwalk.com.velocity.horizon.HorizonPlan`, shrunk by the interpolation bound
``\\delta_j``), ``|c''| <= a_max`` at the MPC samples, and for every variable footstep the
kinematic region ``\\nu^T R(\\psi_q)^T (f_q - f_{prev}) <= \\delta``: the displacement from
the previous support in the NEW foot's frame, as in
:meth:`mpcwalk.steps.footsteps.Footstep.in_frame_of` (its yaw ``psi_q`` is known, so the rows
stay linear). ``theta_i`` is the predicted heading, ``R`` the rotation by it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..qp.condensed import QpProblem
from ..qp.problem import Prediction
from ..qp.sampling import KeySampler
from .cycle_kernels import compiles, describe_arrays
from .horizon import HorizonPlan
from .kernels import assemble_cycle
from .kinematic import kinematic_rows
from .params import KinematicRegion, VelocityQpParameters


@dataclass(frozen=True)
class VelocityCycle:
    """Everything one cycle's QP depends on, read by the condensed and the casadi formulations.

    Attributes:
        sample: Current sample ``k``.
        com_state: ``(3, 2)`` state ``[c, c', c'']`` of both axes.
        velocity_reference: ``(N, 2)`` CoM velocity reference at the MPC samples [m/s], world frame.
        centre_constant: ``(N, 2)`` known part of the ZMP centring reference [m].
        centre_weights: ``(N, F)`` weights of the footstep variables in it.
        zmp_steps: ``(R,)`` fine step ``j`` (1-based) of every ZMP row.
        zmp_normals: ``(R, 2)`` unit outward normals.
        zmp_offsets: ``(R,)`` offsets [m], known feet folded in, shrunk.
        zmp_weights: ``(R, F)`` footstep weights of the offsets.
        kinematic_normals: ``(Q, 2)`` world-frame normals on ``f_q - f_prev``.
        kinematic_offsets: ``(Q,)`` offsets [m] (a known previous foot folded in).
        kinematic_slot: ``(Q,)`` variable ``q`` of every kinematic row.
        kinematic_previous: ``(Q,)`` variable of the previous foot, -1 when it is known.
        acceleration_limit: Bound on ``|c''|`` at the MPC samples [m/s^2].
        footstep_count: ``F``.
        mean_velocity_reference: ``(W, N, 2)`` reference of the mean CoM velocity over each
            window (one step, two steps) ending at each MPC sample [m/s], world frame.
        window_start_positions: ``(W, N, 2)`` CoM position [m] at the start of each of those
            windows when it is now or in the past (NaN when it is in the horizon).
        stopping: Whether the robot stands or stops: the velocity terms become one on the
            instantaneous velocity (reference 0), the ZMP centring weight
            ``stop_centering_weight``, and the rest term below enters.
        window_headings: ``(W, N)`` heading of every mean-velocity window [rad].
        rest_weights: ``(N,)`` 1 at the MPC samples where the robot is to stand (the final
            double support and the final phase, or standing before any step), else 0.
        rest_position: ``(2,)`` where the CoM is to stand there [m]: the centre of the final
            double-support hull (the middle of the last two feet), or of the standing feet.
        capture_normals: ``(E, 2)`` edges of the hull the capture point ``c + c' / omega`` at the
            end of the horizon must lie in (``omega = sqrt(g / z_c)``), when the robot is to
            stand there (stopping, the horizon's end in the final phases or standing): from a
            capture point inside, the ZMP can hold the CoM, so the tail of every stopping plan
            stays feasible cycle after cycle (none otherwise).
        capture_offsets: ``(E,)`` their offsets [m] (less the ZMP margin).
    """

    sample: int
    com_state: np.ndarray
    velocity_reference: np.ndarray
    centre_constant: np.ndarray
    centre_weights: np.ndarray
    zmp_steps: np.ndarray
    zmp_normals: np.ndarray
    zmp_offsets: np.ndarray
    zmp_weights: np.ndarray
    kinematic_normals: np.ndarray
    kinematic_offsets: np.ndarray
    kinematic_slot: np.ndarray
    kinematic_previous: np.ndarray
    acceleration_limit: float
    footstep_count: int
    mean_velocity_reference: np.ndarray | None = None
    window_start_positions: np.ndarray | None = None
    stopping: bool = False
    window_headings: np.ndarray | None = None
    rest_weights: np.ndarray | None = None
    rest_position: np.ndarray | None = None
    capture_normals: np.ndarray | None = None
    capture_offsets: np.ndarray | None = None


def describe_cycle(plan: HorizonPlan, sample: int, com_state: np.ndarray,
                   velocity_reference: np.ndarray, sampler: KeySampler, region: KinematicRegion,
                   qp: VelocityQpParameters, mean_velocity_reference: np.ndarray | None = None,
                   window_start_positions: np.ndarray | None = None,
                   stopping: bool = False, window_headings: np.ndarray | None = None,
                   compiled: bool = False) -> VelocityCycle:
    """The data of the cycle at ``sample``.

    Args:
        plan: The horizon's supports.
        sample: Current sample ``k``.
        com_state: ``(3, 2)`` current state.
        velocity_reference: ``(N, 2)`` velocity reference at the MPC samples [m/s].
        sampler: Key samples and their interpolation shrink.
        region: Kinematic region of the footsteps.
        qp: QP settings (margin, acceleration bound).
        mean_velocity_reference: ``(W, N, 2)`` mean-velocity references [m/s] (none if None).
        window_start_positions: ``(W, N, 2)`` known window-start positions [m] (none if None).
        stopping: Whether the robot stands or stops (see :class:`VelocityCycle`).
        window_headings: ``(W, N)`` headings of the windows [rad] (zeros if None).
        compiled: Key samples, ZMP rows, centres and rest by one call of
            :func:`~mpcwalk.com.velocity.cycle_kernels.describe` (else the numpy reference:
            the timing's phase starts, the sampler, the plan's polygons).
    """
    m, n = sampler.m, sampler.n
    if compiled and compiles(sampler):  # one call (cycle_kernels), else numpy
        (zmp_steps, zmp_normals, zmp_offsets, zmp_weights, centre_constant, centre_weights,
         rest_weights, rest_position, capture_normals, capture_offsets, limit) = describe_arrays(
            plan, sample, com_state, sampler, qp.max_com_acceleration, qp.zmp_margin, stopping)
    else:
        starts = plan.timing.phase_starts(sample, sample + m * n)
        steps, coefficients = sampler.steps_and_coefficients(sample, starts)
        limit = max(qp.max_com_acceleration, float(np.abs(com_state[2]).max()))
        zmp_steps, zmp_normals, zmp_offsets, zmp_weights = plan.zmp_rows(
            sample, steps, coefficients, limit, qp.zmp_margin)
        centre_constant, centre_weights = plan.cycle_centres(sample, m, n)[2:]
        rest_weights, rest_position = np.zeros(n), np.zeros(2)
        capture_normals, capture_offsets = np.zeros((0, 2)), np.zeros(0)
        if stopping:
            rest_weights, rest_position = rest_samples(plan, sample + m * np.arange(1, n + 1))
            if rest_weights[-1]:
                hull = plan.polygon(sample + m * n)
                capture_normals, capture_offsets = hull.normals, hull.offsets - qp.zmp_margin
    return VelocityCycle(
        sample, np.array(com_state, dtype=float), np.asarray(velocity_reference, dtype=float),
        centre_constant, centre_weights, zmp_steps, zmp_normals, zmp_offsets, zmp_weights,
        *kinematic_rows(plan, region, plan.polygon_cache), limit, plan.slot_count,
        np.zeros((0, n, 2)) if mean_velocity_reference is None else np.asarray(mean_velocity_reference),
        np.zeros((0, n, 2)) if window_start_positions is None else np.asarray(window_start_positions),
        stopping,
        np.zeros((0, n)) if window_headings is None else np.asarray(window_headings),
        rest_weights, rest_position, capture_normals, capture_offsets)


def rest_samples(plan: HorizonPlan, samples: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(len(samples),)`` rest weights (0 or 1) and the ``(2,)`` rest position [m] of a stop.

    The robot is to stand from its last landing on (the final double support, then the final
    phase), or throughout while it stands before any step; it stands at the centre of the
    hull of its two last feet (their middle, the feet being side by side) or of the standing
    feet.
    """
    timing, weights = plan.timing, np.zeros(len(samples))
    if timing.start is None:
        left, right = plan.standing
        return np.ones(len(samples)), 0.5 * (left.position + right.position)
    if timing.final is None:
        return weights, np.zeros(2)
    weights[np.asarray(samples) >= timing.double_start(timing.final)] = 1.0  # the final phases
    last, previous = plan.feet[timing.final], plan.feet[timing.final - 1]
    return weights, 0.5 * (last.position + previous.position)


class VelocityQp:
    """Builds the condensed QP of a cycle from the prediction and the weights.

    Args:
        pred: Condensed prediction of one axis.
        qp: Weights and settings.
    """

    def __init__(self, pred: Prediction, qp: VelocityQpParameters,
                 windows: list[tuple[int, float, float]]):
        self.pred, self.qp, self.windows = pred, qp, windows
        rows = pred.mpc_steps - 1
        self.velocity_input = pred.state_from_input[rows, 1, :]
        self.velocity_state = pred.state_from_state[rows, 1, :]
        self.zmp_input = pred.zmp_from_input[rows]
        self.zmp_state = pred.zmp_from_state[rows]
        self.acceleration_input = pred.state_from_input[rows, 2, :]
        self.acceleration_state = pred.state_from_state[rows, 2, :]
        n = pred.period_count
        alpha, beta, gamma = qp.velocity_weight, qp.zmp_centering_weight, qp.jerk_weight
        # Mean velocity over each window ending at each MPC sample: (c(j) - c(j - w)) / (w T).
        position_input, position_state = pred.state_from_input[:, 0, :], pred.state_from_state[:, 0, :]
        self.means = []
        hessian = alpha * self.velocity_input.T @ self.velocity_input
        for window, forward, lateral in windows:
            scale = 1.0 / (window * pred.model.sampling_period)
            starts = pred.mpc_steps - window
            in_horizon = starts >= 1
            mean_input = scale * position_input[rows].copy()
            mean_state = scale * position_state[rows].copy()
            future = np.flatnonzero(in_horizon)
            mean_input[future] -= scale * position_input[starts[future] - 1]
            mean_state[future] -= scale * position_state[starts[future] - 1]
            self.means.append((forward, lateral, scale, in_horizon, mean_input, mean_state))
        base = beta * self.zmp_input.T @ self.zmp_input + gamma * np.eye(n)
        self.jerk_hessian = hessian + base
        self.stop_weight = alpha + max(max(f, lat) for _, f, lat in windows)
        self.stop_centering = qp.stop_centering_weight
        self.position_input = pred.state_from_input[rows, 0, :]
        self.position_state = pred.state_from_state[rows, 0, :]
        self.stop_hessian = (self.stop_weight * self.velocity_input.T @ self.velocity_input
                             + self.stop_centering * self.zmp_input.T @ self.zmp_input + gamma * np.eye(n))
        # The compiled assembly's inputs (mpcwalk.com.velocity.kernels): stacked windows, the
        # capture point's prediction, contiguous copies.
        means = [item for item in zip(*self.means)] or [()] * 6
        self.mean_stack = (np.array(means[4], dtype=float).reshape(-1, n, n),
                           np.array(means[5], dtype=float).reshape(-1, n, 3),
                           np.array(means[2], dtype=float), np.array(means[3], dtype=bool).reshape(-1, n),
                           np.array(means[0], dtype=float), np.array(means[1], dtype=float))
        omega = np.sqrt(pred.model.gravity / pred.model.com_height)
        self.capture_input = self.position_input[-1] + self.velocity_input[-1] / omega
        self.capture_state = self.position_state[-1] + self.velocity_state[-1] / omega
        self.no_rest = np.zeros(max(n, 2))
        self.compiled = True  # False: build_numpy, the reference

    def build(self, cycle: VelocityCycle) -> QpProblem:
        """``min 1/2 z^T H z + g^T z`` s.t. ``l <= C z <= u`` for ``z = (u_x, u_y, f_x, f_y)``.

        Assembled by the compiled :func:`~mpcwalk.com.velocity.kernels.assemble_cycle`, or by
        :meth:`build_numpy` when :attr:`compiled` is False.
        """
        if self.compiled:
            return assemble_cycle(self, cycle)
        return self.build_numpy(cycle)

    def build_numpy(self, cycle: VelocityCycle) -> QpProblem:
        """:meth:`build` in numpy (the reference of the compiled assembly)."""
        n, f = self.pred.period_count, cycle.footstep_count
        beta, alpha = self.qp.zmp_centering_weight, self.qp.velocity_weight
        size, two = 2 * n + 2 * f, 2 * n
        w = cycle.centre_weights
        hessian = np.zeros((size, size))
        gradient = np.zeros(size)
        state = cycle.com_state
        zmp_free = self.zmp_state @ state - cycle.centre_constant  # (N, 2)
        jerk_hessian = self.jerk_hessian
        if cycle.stopping:
            alpha, jerk_hessian, beta = self.stop_weight, self.stop_hessian, self.stop_centering
        hessian[:n, :n] = hessian[n:two, n:two] = jerk_hessian
        jerk_gradient = beta * self.zmp_input.T @ zmp_free  # (N, 2)
        if alpha:
            jerk_gradient += alpha * self.velocity_input.T @ (self.velocity_state @ state
                                                              - cycle.velocity_reference)
        gradient[:two] = jerk_gradient.T.reshape(-1)
        if f:
            coupling = -beta * self.zmp_input.T @ w  # (N, F)
            hessian[:n, two: two + f] = hessian[n:two, two + f:] = coupling
            hessian[two: two + f, :n] = hessian[two + f:, n:two] = coupling.T
            hessian[two: two + f, two: two + f] = hessian[two + f:, two + f:] = beta * w.T @ w
            gradient[two:] = (-beta * w.T @ zmp_free).T.reshape(-1)
        if cycle.stopping:
            self._add_rest(hessian, gradient, cycle)
        else:
            self._add_means(hessian, gradient, cycle)
        # ZMP inside the polygons: n . (Z_s x + Z_u u) - w n . f <= offset.
        steps = cycle.zmp_steps - 1
        normals = cycle.zmp_normals
        zmp_count, kinematic_count = len(steps), len(cycle.kinematic_offsets)
        capture_count = 0 if cycle.capture_offsets is None else len(cycle.capture_offsets)
        rows = np.zeros((zmp_count + two + kinematic_count + capture_count, size))
        upper = np.empty(len(rows))
        lower = np.full(len(rows), -np.inf)
        zmp_input = self.pred.zmp_from_input[steps]  # (R, N)
        nx, ny = normals[:, :1], normals[:, 1:]
        np.multiply(nx, zmp_input, out=rows[:zmp_count, :n])
        np.multiply(ny, zmp_input, out=rows[:zmp_count, n:two])
        if f:
            np.multiply(-nx, cycle.zmp_weights, out=rows[:zmp_count, two: two + f])
            np.multiply(-ny, cycle.zmp_weights, out=rows[:zmp_count, two + f:])
        free = self.pred.zmp_from_state[steps] @ state  # (R, 2)
        upper[:zmp_count] = cycle.zmp_offsets - (normals * free).sum(axis=1)
        # |c''| <= a_max at the MPC samples, both axes.
        block = rows[zmp_count: zmp_count + two]
        block[:n, :n] = block[n:, n:two] = self.acceleration_input
        free = (self.acceleration_state @ state).T.reshape(-1)
        upper[zmp_count: zmp_count + two] = cycle.acceleration_limit - free
        lower[zmp_count: zmp_count + two] = -cycle.acceleration_limit - free
        # Kinematic region: n . (f_q - f_prev) <= offset.
        if kinematic_count:
            index = zmp_count + two + np.arange(kinematic_count)
            slot, previous = cycle.kinematic_slot, cycle.kinematic_previous
            kx, ky = cycle.kinematic_normals[:, 0], cycle.kinematic_normals[:, 1]
            rows[index, two + slot], rows[index, two + f + slot] = kx, ky
            chained = previous >= 0
            rows[index[chained], two + previous[chained]] = -kx[chained]
            rows[index[chained], two + f + previous[chained]] = -ky[chained]
            upper[zmp_count + two: zmp_count + two + kinematic_count] = cycle.kinematic_offsets
        if capture_count:  # n . (c_N + c'_N / omega) <= d at the horizon's end
            omega = np.sqrt(self.pred.model.gravity / self.pred.model.com_height)
            capture_input = self.position_input[-1] + self.velocity_input[-1] / omega
            capture_free = (self.position_state[-1] + self.velocity_state[-1] / omega) @ state
            block = rows[len(rows) - capture_count:]
            normals = cycle.capture_normals
            np.multiply(normals[:, :1], capture_input, out=block[:, :n])
            np.multiply(normals[:, 1:], capture_input, out=block[:, n:two])
            upper[len(rows) - capture_count:] = cycle.capture_offsets - normals @ capture_free
        return QpProblem(hessian, gradient, np.zeros((0, size)), np.zeros(0), rows, lower, upper)

    def _add_rest(self, hessian: np.ndarray, gradient: np.ndarray, cycle: VelocityCycle) -> None:
        """Add ``q/2 sum_i r_i ||c_i - c_rest||^2`` (``q = stop_position_weight``), both axes."""
        weights = cycle.rest_weights
        if weights is None or not weights.any():
            return
        n, q = self.pred.period_count, self.qp.stop_position_weight
        rows = weights[:, None] * self.position_input  # (N, N)
        block = q * self.position_input.T @ rows
        free = self.position_state @ cycle.com_state - cycle.rest_position  # (N, 2)
        for axis in (0, 1):
            u = slice(axis * n, (axis + 1) * n)
            hessian[u, u] += block
            gradient[u] += q * rows.T @ free[:, axis]

    def _add_means(self, hessian: np.ndarray, gradient: np.ndarray, cycle: VelocityCycle) -> None:
        """Add the mean-velocity terms, along and across the heading of each window.

        The residual of window ``w`` at MPC sample ``i`` is ``e = M u + m_0 - v_ref`` per axis;
        its components along ``(cos t, sin t)`` and across ``(-sin t, cos t)`` the heading
        ``t`` of the window are weighted separately, which couples the two axes:
        ``H_xx += M^T diag(a cos^2 + b sin^2) M``, ``H_xy += M^T diag((a - b) cos sin) M``,
        ``H_yy += M^T diag(a sin^2 + b cos^2) M`` for weights ``a`` (along), ``b`` (across).
        """
        n = self.pred.period_count
        for (forward, lateral, scale, in_horizon, mean_input, mean_state), reference, known, headings in zip(
                self.means, cycle.mean_velocity_reference, cycle.window_start_positions,
                cycle.window_headings):
            known = np.where(in_horizon[:, None], 0.0, known)
            free = mean_state @ cycle.com_state - scale * known - reference  # (N, 2)
            cos, sin = np.cos(headings), np.sin(headings)
            xx = forward * cos * cos + lateral * sin * sin
            xy = (forward - lateral) * cos * sin
            yy = forward * sin * sin + lateral * cos * cos
            transposed = mean_input.T
            hessian[:n, :n] += transposed @ (xx[:, None] * mean_input)
            cross = transposed @ (xy[:, None] * mean_input)
            hessian[:n, n: 2 * n] += cross
            hessian[n: 2 * n, :n] += cross.T
            hessian[n: 2 * n, n: 2 * n] += transposed @ (yy[:, None] * mean_input)
            gradient[:n] += transposed @ (xx * free[:, 0] + xy * free[:, 1])
            gradient[n: 2 * n] += transposed @ (xy * free[:, 0] + yy * free[:, 1])

    def split(self, z: np.ndarray, footstep_count: int) -> tuple[np.ndarray, np.ndarray]:
        """``(N, 2)`` jerks [m/s^3] and ``(F, 2)`` footstep positions [m] of a solution."""
        n, f = self.pred.period_count, footstep_count
        return z[: 2 * n].reshape(2, n).T, z[2 * n:].reshape(2, f).T
