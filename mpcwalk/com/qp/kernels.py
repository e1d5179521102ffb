"""The cycle's hot loops compiled by numba: the same arithmetic as the numpy references.

:func:`evaluate` is :func:`mpcwalk.com.qp.affine.evaluate_numpy` (the unconstrained optimum, its
jerks and rollout, every row's slack) and :func:`fill_rows` writes the finite rows of the
deviation QP (:mod:`mpcwalk.com.qp.active_set`) into preallocated buffers. Both take plain arrays
and write into buffers, so that a cycle allocates none of its large arrays. The numpy functions
stay the reference: tests/test_qp_fast.py checks that both agree to 1e-12. Compiled functions are
cached on disk by numba (``cache=True``): the first import on a machine compiles them, about two
seconds.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .affine import AffineCycle, CycleBuffers

#: LLVM may reassociate sums and fuse multiply-adds, so that the dot products vectorise; no
#: assumption on NaN or infinity (padding rows have infinite bounds). The sums then differ
#: from numpy's in the last bits only (the kernels agree with the reference to 1e-12).
FASTMATH = {"reassoc", "contract"}


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def _affine_rows(matrix, constant, index, count, offset, qx, qy, out):  # pragma: no cover
    """``out[s] = matrix[r] @ (qx, qy) + constant[r]``, ``r = index[s] + offset``, ``s < count``.

    Four rows at a time (eight sums in flight, each ``q`` entry loaded once for them).
    """
    inputs = matrix.shape[1]
    s = 0
    while s + 4 <= count:
        r0, r1, r2, r3 = index[s] + offset, index[s + 1] + offset, index[s + 2] + offset, (
            index[s + 3] + offset)
        a0, b0, a1, b1 = constant[r0, 0], constant[r0, 1], constant[r1, 0], constant[r1, 1]
        a2, b2, a3, b3 = constant[r2, 0], constant[r2, 1], constant[r3, 0], constant[r3, 1]
        for c in range(inputs):
            x, y = qx[c], qy[c]
            a0 += matrix[r0, c] * x
            b0 += matrix[r0, c] * y
            a1 += matrix[r1, c] * x
            b1 += matrix[r1, c] * y
            a2 += matrix[r2, c] * x
            b2 += matrix[r2, c] * y
            a3 += matrix[r3, c] * x
            b3 += matrix[r3, c] * y
        out[s, 0], out[s, 1], out[s + 1, 0], out[s + 1, 1] = a0, b0, a1, b1
        out[s + 2, 0], out[s + 2, 1], out[s + 3, 0], out[s + 3, 1] = a2, b2, a3, b3
        s += 4
    while s < count:
        r = index[s] + offset
        a0, b0 = constant[r, 0], constant[r, 1]
        for c in range(inputs):
            a0 += matrix[r, c] * qx[c]
            b0 += matrix[r, c] * qy[c]
        out[s, 0], out[s, 1] = a0, b0
        s += 1


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def rollout_fine(fine_from_state, fine_from_jerk, com_state, jerks, out):  # pragma: no cover
    """The fine samples of the first MPC period, ``out[j] = S_j x + s_j u_0`` per axis, into ``out``."""
    for j in range(fine_from_state.shape[0]):
        for a in range(3):
            for axis in range(2):
                value = fine_from_jerk[j, a] * jerks[0, axis]
                for b in range(3):
                    value += fine_from_state[j, a, b] * com_state[b, axis]
                out[j, a, axis] = value


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def _evaluate(sample, com_state, previous_jerk, zmp_reference, variables, variables_constant,
              zmp, zmp_constant, acceleration, acceleration_constant, capture, capture_constant,
              jerks, jerks_constant, fine_from_state, fine_from_jerk, grid, identity, flags, numbers,
              phase_index, starts, normals, offsets, norm_sums, q, out_variables, out_jerks,
              out_fine, out_steps, out_phases, out_zmp, out_slack, out_acceleration_slack,
              out_capture_slack, out_scalars):  # pragma: no cover - compiled
    n = variables.shape[0]
    m = fine_from_state.shape[0]
    inputs = n + 5
    last = zmp_reference.shape[0] - 1
    add_boundaries, bounds_acceleration, capture_point, constrained = (
        flags[0], flags[1], flags[2], flags[3])
    sampling_period, max_acceleration, margin = numbers[0], numbers[1], numbers[2]
    for d in range(2):
        q[0, d], q[1, d], q[2, d] = com_state[0, d], com_state[1, d], com_state[2, d]
        q[3, d] = previous_jerk[d]
    for i in range(n + 1):
        row = min(sample + m * i, last)
        q[4 + i, 0], q[4 + i, 1] = zmp_reference[row, 0], zmp_reference[row, 1]
    qx, qy = np.empty(inputs), np.empty(inputs)  # contiguous columns of q: the dots vectorise
    for c in range(inputs):
        qx[c], qy[c] = q[c, 0], q[c, 1]
    _affine_rows(variables, variables_constant, identity, n, 0, qx, qy, out_variables)
    _affine_rows(jerks, jerks_constant, identity, n, 0, qx, qy, out_jerks)
    rollout_fine(fine_from_state, fine_from_jerk, com_state, out_jerks, out_fine)
    if not constrained:
        out_scalars[0], out_scalars[1], out_scalars[2] = 0.0, np.inf, 0.0
        return np.inf
    fine_count = n * m
    # Constrained steps: the grid merged with the last and first sample (fine steps b - 1 and
    # b) of every phase that starts at k + b in the horizon; both sequences are sorted, and
    # duplicates are dropped.
    count = 0
    g = 0
    p = 0
    half = 0
    grid_count = grid.shape[0]
    phase_count = starts.shape[0]
    while p < phase_count and starts[p] <= sample:
        p += 1
    while True:
        boundary = fine_count + 1
        while add_boundaries and p < phase_count and starts[p] <= sample + fine_count:
            value = starts[p] - sample - 1 + half
            if value >= 1:
                boundary = value
                break
            half += 1
            if half == 2:
                half = 0
                p += 1
        candidate = grid[g] if g < grid_count else fine_count + 1
        if candidate > fine_count and boundary > fine_count:
            break
        if boundary <= candidate:
            step = boundary
            half += 1
            if half == 2:
                half = 0
                p += 1
        else:
            step = candidate
            g += 1
        if count == 0 or out_steps[count - 1] != step:
            out_steps[count] = step
            count += 1
    limit = np.inf
    if bounds_acceleration:
        limit = max_acceleration
        for d in range(2):
            limit = max(limit, abs(com_state[2, d]))
    final = phase_index.shape[0] - 1
    edges = offsets.shape[1]
    smallest = np.inf
    previous = 0
    _affine_rows(zmp, zmp_constant, out_steps, count, -1, qx, qy, out_zmp)
    for s in range(count):
        step = out_steps[s]
        gap = step - previous
        previous = step
        inside = gap if gap >= 2 else 0
        right = 0
        if s + 1 < count:
            right = out_steps[s + 1] - step
            right = right if right >= 2 else 0
        longest = max(inside, right) * sampling_period
        coefficient = longest * longest / 8.0
        phase = phase_index[min(sample + step, final)]
        out_phases[s] = phase
        z0, z1 = out_zmp[s, 0], out_zmp[s, 1]
        for e in range(edges):
            value = offsets[phase, e] - margin
            if bounds_acceleration:
                value -= coefficient * limit * norm_sums[phase, e]
            value -= normals[phase, e, 0] * z0 + normals[phase, e, 1] * z1
            out_slack[s, e] = value
            smallest = min(smallest, value)
    if bounds_acceleration:
        values = out_acceleration_slack[1]  # the accelerations first, then their slacks
        _affine_rows(acceleration, acceleration_constant, identity, n, 0, qx, qy, values)
        for i in range(n):
            a0, a1 = values[i, 0], values[i, 1]
            out_acceleration_slack[0, i, 0], out_acceleration_slack[0, i, 1] = limit - a0, limit - a1
            out_acceleration_slack[1, i, 0], out_acceleration_slack[1, i, 1] = a0 + limit, a1 + limit
            smallest = min(smallest, limit - a0, limit - a1, a0 + limit, a1 + limit)
    end_phase = phase_index[min(sample + fine_count, final)]
    if capture_point:
        c0, c1 = capture_constant[0], capture_constant[1]
        for c in range(inputs):
            c0 += capture[c] * qx[c]
            c1 += capture[c] * qy[c]
        for e in range(edges):
            value = (offsets[end_phase, e] - margin - normals[end_phase, e, 0] * c0
                     - normals[end_phase, e, 1] * c1)
            out_capture_slack[e] = value
            smallest = min(smallest, value)
    out_scalars[0], out_scalars[1], out_scalars[2] = count, limit, end_phase
    return smallest


class CompiledEvaluator:
    """:func:`~mpcwalk.com.qp.affine.evaluate_numpy` through the compiled kernel.

    Args:
        affine: The controller's maps (its arrays are bound once).
    """

    def __init__(self, affine: AffineCycle):
        self.affine = a = affine
        self._maps = (a.variables, a.variables_constant, a.zmp, a.zmp_constant, a.acceleration,
                      a.acceleration_constant, a.capture, a.capture_constant, a.jerks,
                      a.jerks_constant, a.fine_from_state, a.fine_from_jerk, a.grid,
                      np.arange(a.period_count, dtype=np.int64),
                      np.array([a.add_boundaries, a.bounds_acceleration, a.capture_point,
                                a.constrained]),
                      np.array([a.sampling_period, a.max_com_acceleration, a.margin]))

    def __call__(self, sample: int, com_state: np.ndarray, previous_jerk: np.ndarray,
                 zmp_reference: np.ndarray, phase_index: np.ndarray, starts: np.ndarray,
                 normals: np.ndarray, offsets: np.ndarray, norm_sums: np.ndarray,
                 out: CycleBuffers) -> float:
        """Same arguments and result as the numpy reference, the table passed as arrays."""
        return _evaluate(sample, com_state, previous_jerk, zmp_reference, *self._maps, phase_index,
                         starts, normals, offsets, norm_sums, out.inputs, out.variables, out.jerks,
                         out.fine, out.steps, out.phases, out.zmp, out.slack,
                         out.acceleration_slack, out.capture_slack, out.scalars)


@njit(cache=True, nogil=True)
def fill_bounds(sample, steps, slack, acceleration_slack, capture_slack, count, period_samples,
                with_acceleration, with_capture, upper, lower, keys):  # pragma: no cover - compiled
    """Bounds and keys of every row of the deviation QP in the row index space; return its size.

    Index space (:func:`mpcwalk.com.qp.active_set.fill_rows_numpy`): ZMP rows ``s E + e`` for
    ``s < count``, then the x and y acceleration rows, then the capture-point rows. Padding rows
    (unused edges) get ``+inf`` bounds and are never violated.
    """
    edges = slack.shape[1]
    n = acceleration_slack.shape[1]
    r = 0
    for s in range(count):
        for e in range(edges):
            upper[r], lower[r] = slack[s, e], -np.inf
            keys[r] = (sample + steps[s]) * 16 + e
            r += 1
    if with_acceleration:
        for d in range(2):
            for i in range(n):
                upper[r], lower[r] = acceleration_slack[0, i, d], -acceleration_slack[1, i, d]
                keys[r] = -((sample + (i + 1) * period_samples) * 2 + d) - 1
                r += 1
    if with_capture:
        for e in range(edges):
            upper[r], lower[r] = capture_slack[e], -np.inf
            keys[r] = -(1 << 40) - e
            r += 1
    return r


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def row_values(d, steps, phases, count, end_phase, normals, zmp_input, acceleration_input,
               capture_input, with_acceleration, with_capture, values):  # pragma: no cover
    """``C d`` of every row of the index space, without forming ``C``."""
    n = zmp_input.shape[1]
    edges = normals.shape[1]
    r = 0
    for s in range(count):
        row = steps[s] - 1
        z0 = 0.0
        z1 = 0.0
        for c in range(n):
            z0 += zmp_input[row, c] * d[c]
            z1 += zmp_input[row, c] * d[n + c]
        phase = phases[s]
        for e in range(edges):
            values[r] = normals[phase, e, 0] * z0 + normals[phase, e, 1] * z1
            r += 1
    if with_acceleration:
        for a in range(2):
            for i in range(n):
                value = 0.0
                for c in range(n):
                    value += acceleration_input[i, c] * d[a * n + c]
                values[r] = value
                r += 1
    if with_capture:
        c0 = 0.0
        c1 = 0.0
        for c in range(n):
            c0 += capture_input[c] * d[c]
            c1 += capture_input[c] * d[n + c]
        for e in range(edges):
            values[r] = normals[end_phase, e, 0] * c0 + normals[end_phase, e, 1] * c1
            r += 1
    return r


@njit(cache=True, nogil=True)
def gather(indices, first, size, steps, phases, count, end_phase, normals, zmp_input,
           acceleration_input, capture_input, with_acceleration, rows):  # pragma: no cover
    """Write the rows ``indices[first:size]`` of the index space into ``rows[first:size]``.

    Index space (:func:`mpcwalk.com.qp.active_set.fill_rows_numpy`): ZMP rows ``s E + e``,
    then the x and y acceleration rows, then the capture-point rows.
    """
    n = zmp_input.shape[1]
    edges = normals.shape[1]
    zmp_rows = count * edges
    for position in range(first, size):
        index = indices[position]
        for c in range(2 * n):
            rows[position, c] = 0.0
        if index < zmp_rows:
            s, e = index // edges, index % edges
            row, phase = steps[s] - 1, phases[s]
            nx, ny = normals[phase, e, 0], normals[phase, e, 1]
            for c in range(n):
                rows[position, c] = nx * zmp_input[row, c]
                rows[position, n + c] = ny * zmp_input[row, c]
            continue
        index -= zmp_rows
        if with_acceleration:
            if index < 2 * n:
                a, i = index // n, index % n
                for c in range(n):
                    rows[position, a * n + c] = acceleration_input[i, c]
                continue
            index -= 2 * n
        for c in range(n):
            rows[position, c] = normals[end_phase, index, 0] * capture_input[c]
            rows[position, n + c] = normals[end_phase, index, 1] * capture_input[c]


@njit(cache=True, nogil=True)
def fill_subset(indices, size, steps, phases, count, end_phase, normals, zmp_input,
                acceleration_input, capture_input, with_acceleration, rows):  # pragma: no cover
    """Write the rows ``indices[:size]`` of the index space into ``rows[:size]``."""
    gather(indices, 0, size, steps, phases, count, end_phase, normals, zmp_input,
           acceleration_input, capture_input, with_acceleration, rows)
