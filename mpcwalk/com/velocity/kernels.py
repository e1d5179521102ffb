"""Compiled assembly of the velocity QP (Hessian, gradient, rows and bounds) and its check.

The same maths as :meth:`mpcwalk.com.velocity.problem.VelocityQp.build_numpy` (the reference, kept
and tested to agree to 1e-12), written as loops over the small arrays of a
:class:`~mpcwalk.com.velocity.problem.VelocityCycle` so that one call replaces about a hundred
small numpy operations (``@njit(cache=True, nogil=True)``, as :mod:`mpcwalk.com.qp.kernels`).

- :func:`assemble`: ``H``, ``g``, ``C``, ``l``, ``u`` of ``z = (u_x, u_y, f_x, f_y)``: the jerk
  block (constant, chosen by the caller for walking or stopping), the ZMP centring coupling
  ``-beta Z_u^T W`` and ``beta W^T W``, the mean-velocity windows along and across their
  headings, the rest term, then the rows: ZMP at the key samples, ``|c''|`` at the MPC
  samples, the kinematic region, the terminal capture point.
- :func:`residuals`: the primal violation and the relative dual residual of the whitened QP
  (Hessian the identity), as :func:`mpcwalk.com.qp.solution.check_solution` computes them.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

from ..qp.condensed import QpProblem


@njit(cache=True, nogil=True)
def assemble(jerk_hessian, alpha, beta, zmp_input, zmp_state,  # pragma: no cover - compiled
             velocity_input, velocity_state, state, centre_constant, w, velocity_reference,
             mean_inputs, mean_states, mean_scales, in_horizon, forwards, laterals, mean_references,
             known_starts, headings,
             rest_weight, rest_weights, rest_position, position_input, position_state,
             steps, normals, zmp_from_input, zmp_from_state, zmp_weights, zmp_offsets,
             acceleration_input, acceleration_state, limit,
             kinematic_normals, kinematic_offsets, kinematic_slot, kinematic_previous,
             capture_input, capture_state, capture_normals, capture_offsets,
             hessian, gradient, rows, lower, upper):
    """Fill ``hessian``, ``gradient``, ``rows``, ``lower``, ``upper`` (zeroed here) of one cycle."""
    n = jerk_hessian.shape[0]
    f = w.shape[1]
    two = 2 * n
    hessian[:, :] = 0.0
    gradient[:] = 0.0
    rows[:, :] = 0.0
    for i in range(n):
        for j in range(n):
            hessian[i, j] = jerk_hessian[i, j]
            hessian[n + i, n + j] = jerk_hessian[i, j]
    zmp_free = np.empty((n, 2))
    velocity_free = np.empty((n, 2))
    for i in range(n):
        for a in range(2):
            p = 0.0
            v = 0.0
            for k in range(3):
                p += zmp_state[i, k] * state[k, a]
                v += velocity_state[i, k] * state[k, a]
            zmp_free[i, a] = p - centre_constant[i, a]
            velocity_free[i, a] = v - velocity_reference[i, a]
    for j in range(n):
        for a in range(2):
            value = 0.0
            for i in range(n):
                value += beta * zmp_input[i, j] * zmp_free[i, a]
                if alpha != 0.0:
                    value += alpha * velocity_input[i, j] * velocity_free[i, a]
            gradient[a * n + j] = value
    for j in range(n):  # coupling -beta Z_u^T W
        for q in range(f):
            value = 0.0
            for i in range(n):
                value += zmp_input[i, j] * w[i, q]
            value *= -beta
            hessian[j, two + q] = value
            hessian[n + j, two + f + q] = value
            hessian[two + q, j] = value
            hessian[two + f + q, n + j] = value
    for q in range(f):
        for r in range(f):
            value = 0.0
            for i in range(n):
                value += w[i, q] * w[i, r]
            hessian[two + q, two + r] = beta * value
            hessian[two + f + q, two + f + r] = beta * value
        for a in range(2):
            value = 0.0
            for i in range(n):
                value += w[i, q] * zmp_free[i, a]
            gradient[two + a * f + q] = -beta * value
    # Mean-velocity windows (none when stopping).
    xx = np.empty(n)
    xy = np.empty(n)
    yy = np.empty(n)
    free = np.empty((n, 2))
    for window in range(mean_inputs.shape[0]):
        m_in = mean_inputs[window]
        scale = mean_scales[window]
        forward, lateral = forwards[window], laterals[window]
        for i in range(n):
            for a in range(2):
                value = 0.0
                for k in range(3):
                    value += mean_states[window, i, k] * state[k, a]
                known = 0.0 if in_horizon[window, i] else known_starts[window, i, a]
                free[i, a] = value - scale * known - mean_references[window, i, a]
            cos, sin = np.cos(headings[window, i]), np.sin(headings[window, i])
            xx[i] = forward * cos * cos + lateral * sin * sin
            xy[i] = (forward - lateral) * cos * sin
            yy[i] = forward * sin * sin + lateral * cos * cos
        # M^T diag(.) M by rows of M (its zeros skipped: M is causal), the y-x block mirrored below.
        for i in range(n):
            fx = xx[i] * free[i, 0] + xy[i] * free[i, 1]
            fy = xy[i] * free[i, 0] + yy[i] * free[i, 1]
            for j in range(n):
                mij = m_in[i, j]
                if mij == 0.0:
                    continue
                gradient[j] += mij * fx
                gradient[n + j] += mij * fy
                ax, axy, ay = xx[i] * mij, xy[i] * mij, yy[i] * mij
                for c in range(n):
                    mic = m_in[i, c]
                    hessian[j, c] += ax * mic
                    hessian[j, n + c] += axy * mic
                    hessian[n + j, n + c] += ay * mic
    if mean_inputs.shape[0]:
        for j in range(n):
            for c in range(n):
                hessian[n + c, j] = hessian[j, n + c]
    # Rest term q/2 sum_i r_i ||c_i - c_rest||^2.
    if rest_weight != 0.0:
        for i in range(n):
            if rest_weights[i] == 0.0:
                continue
            r = rest_weight * rest_weights[i]
            for a in range(2):
                value = -rest_position[a]
                for k in range(3):
                    value += position_state[i, k] * state[k, a]
                free[i, a] = value
            for j in range(n):
                pj = r * position_input[i, j]
                for c in range(n):
                    product = pj * position_input[i, c]
                    hessian[j, c] += product
                    hessian[n + j, n + c] += product
                gradient[j] += pj * free[i, 0]
                gradient[n + j] += pj * free[i, 1]
    # ZMP rows: n . (Z_s x + Z_u u) - w n . f <= offset.
    zmp_count = steps.shape[0]
    for r in range(zmp_count):
        step = steps[r] - 1  # 1-based fine steps
        nx, ny = normals[r, 0], normals[r, 1]
        for j in range(n):
            value = zmp_from_input[step, j]
            rows[r, j] = nx * value
            rows[r, n + j] = ny * value
        for q in range(f):
            rows[r, two + q] = -nx * zmp_weights[r, q]
            rows[r, two + f + q] = -ny * zmp_weights[r, q]
        fx = 0.0
        fy = 0.0
        for k in range(3):
            fx += zmp_from_state[step, k] * state[k, 0]
            fy += zmp_from_state[step, k] * state[k, 1]
        upper[r] = zmp_offsets[r] - (nx * fx + ny * fy)
        lower[r] = -np.inf
    # |c''| <= a_max at the MPC samples, both axes.
    for a in range(2):
        for i in range(n):
            r = zmp_count + a * n + i
            value = 0.0
            for k in range(3):
                value += acceleration_state[i, k] * state[k, a]
            for j in range(n):
                rows[r, a * n + j] = acceleration_input[i, j]
            upper[r] = limit - value
            lower[r] = -limit - value
    # Kinematic region: n . (f_q - f_prev) <= offset.
    base = zmp_count + two
    for r in range(kinematic_offsets.shape[0]):
        slot, previous = kinematic_slot[r], kinematic_previous[r]
        kx, ky = kinematic_normals[r, 0], kinematic_normals[r, 1]
        rows[base + r, two + slot] = kx
        rows[base + r, two + f + slot] = ky
        if previous >= 0:
            rows[base + r, two + previous] = -kx
            rows[base + r, two + f + previous] = -ky
        upper[base + r] = kinematic_offsets[r]
        lower[base + r] = -np.inf
    # Capture point at the horizon's end: n . (c_N + c'_N / omega) <= d.
    base += kinematic_offsets.shape[0]
    cx = 0.0
    cy = 0.0
    for k in range(3):
        cx += capture_state[k] * state[k, 0]
        cy += capture_state[k] * state[k, 1]
    for r in range(capture_offsets.shape[0]):
        nx, ny = capture_normals[r, 0], capture_normals[r, 1]
        for j in range(n):
            rows[base + r, j] = nx * capture_input[j]
            rows[base + r, n + j] = ny * capture_input[j]
        upper[base + r] = capture_offsets[r] - (nx * cx + ny * cy)
        lower[base + r] = -np.inf


@njit(cache=True, nogil=True)
def residuals(white_rows, white_gradient, lower, upper, w, multipliers):  # pragma: no cover
    """``(primal violation, relative dual residual)`` of the whitened QP (Hessian the identity).

    The dual residual is ``|w + g + C^T z|_inf / max(1, |w|_inf, |g|_inf, |C^T z|_inf)``, the
    rows of infinite upper bound not counted (none here).
    """
    size = w.shape[0]
    primal = 0.0
    for r in range(white_rows.shape[0]):
        value = 0.0
        for i in range(size):
            value += white_rows[r, i] * w[i]
        primal = max(primal, value - upper[r], lower[r] - value)
    scale = 1.0
    dual = 0.0
    for i in range(size):
        value = 0.0
        for r in range(white_rows.shape[0]):
            if np.isfinite(upper[r]):
                value += white_rows[r, i] * multipliers[r]
        scale = max(scale, abs(w[i]), abs(white_gradient[i]), abs(value))
        dual = max(dual, abs(w[i] + white_gradient[i] + value))
    return primal, dual / scale


_EMPTY_MEANS = (np.zeros((0, 1, 1)), np.zeros((0, 1, 3)), np.zeros(0), np.zeros((0, 1), dtype=np.bool_),
                np.zeros(0), np.zeros(0), np.zeros((0, 1, 2)), np.zeros((0, 1, 2)), np.zeros((0, 1)))


def assemble_cycle(builder: Any, cycle: Any) -> QpProblem:
    """:meth:`~mpcwalk.com.velocity.problem.VelocityQp.build_numpy` by :func:`assemble`."""
    n, f = builder.pred.period_count, cycle.footstep_count
    size, two = 2 * n + 2 * f, 2 * n
    zmp_count, kinematic_count = len(cycle.zmp_steps), len(cycle.kinematic_offsets)
    capture_count = 0 if cycle.capture_offsets is None else len(cycle.capture_offsets)
    count = zmp_count + two + kinematic_count + capture_count
    hessian, gradient = np.empty((size, size)), np.empty(size)
    rows, lower, upper = np.empty((count, size)), np.empty(count), np.empty(count)
    qp = builder.qp
    if cycle.stopping:
        alpha, jerk_hessian, beta = builder.stop_weight, builder.stop_hessian, builder.stop_centering
        means = _EMPTY_MEANS
        rest = qp.stop_position_weight if cycle.rest_weights is not None else 0.0
    else:
        alpha, jerk_hessian, beta = qp.velocity_weight, builder.jerk_hessian, qp.zmp_centering_weight
        means = builder.mean_stack + (cycle.mean_velocity_reference, cycle.window_start_positions,
                                      cycle.window_headings)
        rest = 0.0
    rest_weights = cycle.rest_weights if rest else builder.no_rest
    rest_position = cycle.rest_position if rest else builder.no_rest[:2]
    capture_normals = cycle.capture_normals if capture_count else _NO_ROWS
    capture_offsets = cycle.capture_offsets if capture_count else _NO_OFFSETS
    assemble(jerk_hessian, float(alpha), float(beta), builder.zmp_input, builder.zmp_state,
             builder.velocity_input, builder.velocity_state, cycle.com_state,
             cycle.centre_constant, cycle.centre_weights,
             cycle.velocity_reference, *means, float(rest), rest_weights, rest_position,
             builder.position_input, builder.position_state, cycle.zmp_steps,
             cycle.zmp_normals, builder.pred.zmp_from_input, builder.pred.zmp_from_state,
             cycle.zmp_weights, cycle.zmp_offsets,
             builder.acceleration_input, builder.acceleration_state,
             float(cycle.acceleration_limit), cycle.kinematic_normals, cycle.kinematic_offsets,
             cycle.kinematic_slot, cycle.kinematic_previous, builder.capture_input,
             builder.capture_state, capture_normals, capture_offsets,
             hessian, gradient, rows, lower, upper)
    return QpProblem(hessian, gradient, np.zeros((0, size)), np.zeros(0), rows, lower, upper)


_NO_ROWS, _NO_OFFSETS = np.zeros((0, 2)), np.zeros(0)


def check_compiled(white: QpProblem, w: np.ndarray, z: np.ndarray,
                   tolerance: float) -> tuple[bool, float, float, str]:
    """:func:`~mpcwalk.com.qp.solution.check_solution` of the whitened QP by :func:`residuals`."""
    if not np.all(np.isfinite(w)):
        return False, np.inf, np.inf, "no finite primal solution"
    primal, dual = residuals(white.C, white.g, white.l, white.u, w, z)
    if primal > tolerance:
        return False, primal, dual, f"constraint violation {primal:.3g} > {tolerance:g}"
    if dual > tolerance:
        return False, primal, dual, f"dual residual {dual:.3g} > {tolerance:g}"
    return True, primal, dual, ""
