"""Constraint generation on the deviation QP, compiled: the working subset and its check.

The deviation QP of :mod:`mpcwalk.com.qp.active_set` (``min 1/2 |d|^2`` s.t.
``l - C w* <= C d <= u - C w*``) is handed to DAQP as a *working subset* of its rows, grown until
no row of the whole problem is violated. Each round of that loop used to be a dozen numpy calls
(a few microseconds each); here every round is one call of :func:`grow`, between two
``daqp.solve`` calls:

1. :func:`start_working`: the rows whose key was active in the previous cycle (DAQP's ``sense``
   marks them active, on the side of their previous multiplier), then the rows violated or
   active at ``d = 0`` (slack below the tolerance), copied with their rows into the subset's
   buffers.
2. DAQP solves the subset (``daqp.solve`` without Hessian nor linear term: the least-distance
   problem, :class:`~mpcwalk.com.qp.active_set.DeviationSolver`).
3. :func:`grow` takes ``d = -C_W^T lambda`` from DAQP's multipliers (stationarity then holds
   by construction; DAQP's own primal ``x`` must equal it, the stationarity residual), evaluates
   ``C d`` on every row of the index space (``C`` never formed: row by row,
   :func:`~mpcwalk.com.qp.kernels.row_values`, or from the Gram matrix of the rows' basis when
   that is cheaper, long horizons with few active rows), sets the subset's ``sense`` from the
   multipliers (the next solve starts from this active set), and appends every violated row. A
   violated polygon row brings along the same edge at the other constrained samples of its
   support phase (``reach`` samples away at most): the ZMP that one active row pushes back tends
   to leave the polygon by the same edge next to it, and each round saved is a DAQP call.
4. When no row is violated, :func:`grow` returns the check of the result: largest violation
   over every row, the stationarity residual ``|x - d|_inf`` (relative to
   ``max(1, |x|_inf, |lambda|_inf)``), the multipliers' signs and complementarity (an active
   row off its bound, or active on an infinite bound), and the sorted keys of the active rows.

With ``d = -C_W^T lambda``, a multiplier of the right sign on every active row, every row
satisfied and every active row on its bound, ``(d, lambda)`` satisfies the KKT conditions of
the whole QP: ``d`` is its unique solution (the Hessian is the identity).

The numpy loop of :class:`~mpcwalk.com.qp.active_set.DeviationSolver` (``kernel='numpy'``) is
the reference; tests/test_qp_fast.py checks both against proxsuite and casadi.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .kernels import FASTMATH, gather, rollout_fine, row_values

#: DAQP's ``sense`` bits: active (a warm start), and the lower bound of a two-sided row.
ACTIVE, LOWER = 1, 2
#: Key of the first capture-point row (:data:`mpcwalk.com.qp.active_set.CAPTURE_KEY`).
CAPTURE_KEY = -(1 << 40)


@njit(cache=True, nogil=True)
def _append(r, size, upper, lower, member, working, sense, sub_upper,
            sub_lower):  # pragma: no cover - compiled
    member[r] = 1
    working[size], sense[size] = r, 0
    sub_upper[size], sub_lower[size] = upper[r], lower[r]
    return size + 1


@njit(cache=True, nogil=True)
def _append_reaching(r, size, reach, edges, count, phases, upper, lower, member, working, sense,
                     sub_upper, sub_lower):  # pragma: no cover - compiled
    """Append row ``r``, and the same edge at up to ``reach`` neighbouring samples of its phase.

    Only for a polygon row, and only the rows not in the subset yet.
    """
    size = _append(r, size, upper, lower, member, working, sense, sub_upper, sub_lower)
    if r >= count * edges or reach <= 0:
        return size
    s, e = r // edges, r % edges
    phase = phases[s]
    t = s - 1
    while t >= 0 and s - t <= reach and phases[t] == phase:
        other = t * edges + e
        if not member[other] and upper[other] < np.inf:
            size = _append(other, size, upper, lower, member, working, sense, sub_upper,
                           sub_lower)
        t -= 1
    t = s + 1
    while t < count and t - s <= reach and phases[t] == phase:
        other = t * edges + e
        if not member[other] and upper[other] < np.inf:
            size = _append(other, size, upper, lower, member, working, sense, sub_upper,
                           sub_lower)
        t += 1
    return size


@njit(cache=True, nogil=True)
def _row_of_key(key, sample, steps, count, edges, period_samples, period_count,
                with_acceleration, total):  # pragma: no cover - compiled
    """Row of this cycle's index space with ``key``, or -1.

    Keys of :func:`~mpcwalk.com.qp.kernels.fill_bounds`.
    """
    zmp_rows = count * edges
    if key >= 0:  # polygon row (k + j) * 16 + e
        step, edge = key // 16 - sample, key % 16
        if edge >= edges:
            return -1
        low = lower_bound(steps, count, step)  # steps[:count] is sorted
        if low < count and steps[low] == step:
            return low * edges + edge
        return -1
    if key > CAPTURE_KEY:  # acceleration row -((k + i m) * 2 + axis) - 1, i = 1 .. N
        if not with_acceleration:
            return -1
        code = -key - 1
        offset, axis = code // 2 - sample, code % 2
        if offset <= 0 or offset % period_samples:
            return -1
        i = offset // period_samples - 1
        if i >= period_count:
            return -1
        return zmp_rows + axis * period_count + i
    row = zmp_rows + (2 * period_count if with_acceleration else 0) + (CAPTURE_KEY - key)
    return row if row < total else -1


@njit(cache=True, nogil=True)
def start_working(total, upper, lower, tolerance, active_keys, active_signs, sample, period_samples,
                  reach, member, working, sense, sub_upper, sub_lower, sub_rows, steps, phases,
                  count, end_phase, normals, zmp_input, acceleration_input, capture_input,
                  with_acceleration):  # pragma: no cover - compiled
    """The first working subset: previous active rows, then rows violated or active at ``d = 0``.

    Every previous active key is mapped back to its row of this cycle's index space
    (:func:`_row_of_key`; keys that are no row of this cycle are dropped), marked active in
    ``sense`` on its multiplier's side. Writes ``member`` (1 for rows of the subset),
    ``working``, ``sense``, ``sub_upper``, ``sub_lower`` and the subset's rows ``sub_rows``;
    returns the size.
    """
    edges, period_count = normals.shape[1], zmp_input.shape[1]
    for r in range(total):
        member[r] = 0
    size = 0
    for a in range(active_keys.shape[0]):
        r = _row_of_key(active_keys[a], sample, steps, count, edges, period_samples,
                        period_count, with_acceleration, total)
        if r < 0 or member[r]:
            continue
        if active_signs[a] < 0 and lower[r] > -np.inf:
            flag = ACTIVE | LOWER
        elif active_signs[a] > 0 and upper[r] < np.inf:
            flag = ACTIVE
        else:
            continue
        member[r] = 1
        working[size], sense[size] = r, flag
        sub_upper[size], sub_lower[size] = upper[r], lower[r]
        size += 1
    for r in range(total):
        if not member[r] and (upper[r] < tolerance or lower[r] > -tolerance):
            size = _append_reaching(r, size, reach, edges, count, phases, upper, lower, member,
                                    working, sense, sub_upper, sub_lower)
    gather(working, 0, size, steps, phases, count, end_phase, normals, zmp_input,
           acceleration_input, capture_input, with_acceleration, sub_rows)
    return size


@njit(cache=True, nogil=True)
def _basis(r, steps, phases, count, end_phase, normals, period_count, fine_count,
           with_acceleration):  # pragma: no cover - compiled
    """Row ``r`` of the index space as ``(basis row b, c_x, c_y)``: ``C_r = (c_x B_b, c_y B_b)``.

    ``B`` stacks ``zmp_input`` (fine steps), ``acceleration_input`` and ``capture_input``.
    """
    edges = normals.shape[1]
    zmp_rows = count * edges
    if r < zmp_rows:
        s, e = r // edges, r % edges
        return steps[s] - 1, normals[phases[s], e, 0], normals[phases[s], e, 1]
    r -= zmp_rows
    if with_acceleration:
        if r < 2 * period_count:
            axis, i = r // period_count, r % period_count
            return fine_count + i, 1.0 - axis, float(axis)
        r -= 2 * period_count
    return fine_count + period_count, normals[end_phase, r, 0], normals[end_phase, r, 1]


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def _values_from_gram(lam, size, working, total, gram, steps, phases, count, end_phase, normals,
                      period_count, fine_count, with_acceleration, along,
                      values):  # pragma: no cover - compiled
    """``C d`` for ``d = -C_W^T lambda`` from the Gram matrix ``B B^T``.

    ``2 |W| (N m + N + 1)`` multiply-adds instead of ``C``'s ``rows x 2 N``. ``along``
    ``(2, N m + N + 1)`` receives ``B d_x`` and ``B d_y``.
    """
    bases = gram.shape[0]
    along_x, along_y = along[0], along[1]
    for c in range(bases):
        along_x[c] = 0.0
        along_y[c] = 0.0
    for p in range(size):
        b, cx, cy = _basis(working[p], steps, phases, count, end_phase, normals, period_count,
                           fine_count, with_acceleration)
        wx, wy = -lam[p] * cx, -lam[p] * cy
        for c in range(bases):
            along_x[c] += wx * gram[b, c]
            along_y[c] += wy * gram[b, c]
    edges = normals.shape[1]
    r = 0
    for s in range(count):
        b, phase = steps[s] - 1, phases[s]
        for e in range(edges):
            values[r] = normals[phase, e, 0] * along_x[b] + normals[phase, e, 1] * along_y[b]
            r += 1
    if with_acceleration:
        for axis in range(2):
            source = along_x if axis == 0 else along_y
            for i in range(period_count):
                values[r] = source[fine_count + i]
                r += 1
    capture = fine_count + period_count
    while r < total:
        e = r - (total - edges)
        values[r] = normals[end_phase, e, 0] * along_x[capture] + (
            normals[end_phase, e, 1] * along_y[capture])
        r += 1


@njit(cache=True, nogil=True)
def lower_bound(values, count, key):  # pragma: no cover - compiled
    """First ``i < count`` with ``values[i] >= key`` in the sorted ``values[:count]`` (else ``count``)."""
    low, high = 0, count
    while low < high:
        middle = (low + high) // 2
        if values[middle] < key:
            low = middle + 1
        else:
            high = middle
    return low


@njit(cache=True, nogil=True)
def insert_sorted(keys, signs, count, key, sign):  # pragma: no cover - compiled
    """Insert ``(key, sign)`` into the first ``count`` entries of ``keys`` / ``signs``, kept sorted by key.

    An insertion sort: the active rows of a cycle are a handful.
    """
    t = count
    while t > 0 and keys[t - 1] > key:
        keys[t], signs[t] = keys[t - 1], signs[t - 1]
        t -= 1
    keys[t], signs[t] = key, sign


@njit(cache=True, nogil=True)
def mark_sense(lam, size, sense):  # pragma: no cover - compiled
    """DAQP's ``sense`` of the subset's rows from their multipliers: active upper, active lower, free."""
    for p in range(size):
        if lam[p] > 0.0:
            sense[p] = ACTIVE
        elif lam[p] < 0.0:
            sense[p] = ACTIVE | LOWER
        else:
            sense[p] = 0


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def stationarity(x, lam, size, sub_rows, deviation):  # pragma: no cover - compiled
    """``deviation = -C_W^T lambda`` over the subset's first ``size`` rows, and its gap to ``x``.

    Returns:
        ``(max |x - deviation|, scale)`` with ``scale = max(1, |x|_inf, |lambda|_inf)``: the
        stationarity residual of the least-distance problem and what it is relative to.
    """
    variables = x.shape[0]
    for c in range(variables):
        deviation[c] = 0.0
    for p in range(size):
        for c in range(variables):
            deviation[c] -= sub_rows[p, c] * lam[p]
    scale = 1.0
    dual = 0.0
    for c in range(variables):
        scale = max(scale, abs(x[c]))
        dual = max(dual, abs(x[c] - deviation[c]))
    for p in range(size):
        scale = max(scale, abs(lam[p]))
    return dual, scale


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def grow(x, lam, size, total, values, upper, lower, tolerance, check_tolerance, reach, member,
         working, sense, sub_upper, sub_lower, sub_rows, steps, phases, count, end_phase, normals,
         zmp_input, acceleration_input, capture_input, with_acceleration, with_capture, gram,
         along, deviation, keys, active_keys, active_signs,
         residuals):  # pragma: no cover - compiled
    """After a DAQP solve of the subset: append the violated rows, or check the result.

    The deviation is taken as ``d = -C_W^T lambda`` (``deviation``): the stationarity of the
    least-distance problem then holds by construction, and DAQP's own primal ``x`` is compared
    with it (the stationarity residual). ``C d`` is evaluated on every row of the index space,
    from the Gram matrix ``gram`` of the rows' basis when that is cheaper (long horizons with
    few active rows), else row by row.

    Returns:
        The new size of the subset; if it did not grow, ``residuals`` holds ``(largest
        violation, relative stationarity residual, complementarity gap, active rows)`` and the
        first ``active rows`` entries of ``active_keys`` and ``active_signs`` the keys (sorted)
        and multiplier signs of the rows with a nonzero multiplier. A stationarity residual
        above ``check_tolerance`` ends the loop at once (violation and gap NaN: not evaluated).
    """
    variables = x.shape[0]
    dual, scale = stationarity(x, lam, size, sub_rows, deviation)
    if not dual <= check_tolerance * scale:
        residuals[0], residuals[1], residuals[2], residuals[3] = np.nan, dual / scale, np.nan, 0.0
        return size
    period_count = zmp_input.shape[1]
    fine_count = zmp_input.shape[0]
    direct = count * variables + (variables * period_count if with_acceleration else 0)
    if gram.shape[0] and 2 * size * gram.shape[0] < direct:
        _values_from_gram(lam, size, working, total, gram, steps, phases, count, end_phase,
                          normals, period_count, fine_count, with_acceleration, along, values)
    else:
        row_values(deviation, steps, phases, count, end_phase, normals, zmp_input,
                   acceleration_input, capture_input, with_acceleration, with_capture, values)
    mark_sense(lam, size, sense)
    edges = normals.shape[1]
    grown = size
    primal = 0.0
    for r in range(total):
        excess = max(values[r] - upper[r], lower[r] - values[r])
        primal = max(primal, excess)
        if excess <= tolerance or member[r]:
            continue
        grown = _append_reaching(r, grown, reach, edges, count, phases, upper, lower, member,
                                 working, sense, sub_upper, sub_lower)
    if grown > size:
        gather(working, size, grown, steps, phases, count, end_phase, normals, zmp_input,
               acceleration_input, capture_input, with_acceleration, sub_rows)
        return grown
    gap = 0.0
    active = 0
    for p in range(size):
        r = working[p]
        if lam[p] == 0.0:
            continue
        if lam[p] > 0.0:
            gap = max(gap, abs(upper[r] - values[r]))
        else:
            gap = max(gap, abs(values[r] - lower[r]))
        insert_sorted(active_keys, active_signs, active, keys[r], 1.0 if lam[p] > 0.0 else -1.0)
        active += 1
    residuals[0], residuals[1], residuals[2], residuals[3] = primal, dual / scale, gap, active
    return size


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def apply_deviation(d, jerk_input, fine_from_state, fine_from_jerk, com_state, variables, jerks,
                    fine):  # pragma: no cover - compiled
    """Move the optimum by ``d`` (x then y): variables, jerks ``+= T L^{-T} d``, the rollout."""
    n = variables.shape[0]
    for axis in range(2):
        for i in range(n):
            variables[i, axis] += d[axis * n + i]
        for i in range(n):
            value = 0.0
            for c in range(n):
                value += jerk_input[i, c] * d[axis * n + c]
            jerks[i, axis] += value
    rollout_fine(fine_from_state, fine_from_jerk, com_state, jerks, fine)
