"""Constraint generation on the whitened velocity QP, compiled: only a few rows reach DAQP.

With ``H = L L^T`` and ``w = L^T z`` (:mod:`~mpcwalk.com.velocity.whitening`) the QP is
``min 1/2 |w|^2 + (L^{-1} g)^T w`` s.t. ``l <= C L^{-T} w <= u``. Its unconstrained minimiser is
``w0 = -L^{-1} g``, i.e. ``z0 = -H^{-1} g``; with ``w = w0 + d`` the QP becomes the
least-distance problem ``min 1/2 |d|^2`` s.t. ``l - C z0 <= A d <= u - C z0``, ``A = C L^{-T}``
(the deviation QP of :mod:`mpcwalk.com.qp.active_set`). The cycle:

1. :func:`start`: the Cholesky factor ``L`` of ``H``, ``z0``, ``C z0`` on every row; the
   working subset is the rows active in the previous cycle (their keys mapped to this cycle's
   rows, :func:`row_keys`, marked active in DAQP's ``sense``) and every row violated at ``z0``.
   Only those rows are whitened (``a_r = L^{-1} C_r^T``, a forward substitution each;
   ``L^{-1}`` is never formed).
2. DAQP solves the subset (``daqp.solve`` without Hessian nor linear term).
3. :func:`grow`: ``d = -A_W^T lambda`` from DAQP's multipliers (stationarity of the subset by
   construction; DAQP's own ``x`` must equal it), ``z = z0 + L^{-T} d``, ``C z`` on every row,
   the violated rows appended (and whitened). When none is violated it returns the check:
   largest violation over every row, the relative stationarity residual, the multipliers' signs
   and complementarity (an active row off its bound), ``z`` and the keys of the active rows.

With ``d = -A_W^T lambda``, every row satisfied, every multiplier of the right sign on a row at
its bound, ``(d, lambda)`` satisfies the KKT conditions of the whole QP, whose minimiser is unique
(``H`` positive definite): the same point DAQP finds on all the rows. The full solve
(:func:`~mpcwalk.com.velocity.solvers.solve_daqp` with ``compiled=False``) is the reference.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..qp.active_set import kkt_rejection
from ..qp.daqp_backend import daqp_status
from ..qp.kernels import FASTMATH
from ..qp.working_set import ACTIVE, LOWER, insert_sorted, lower_bound, mark_sense, stationarity
from .whitening import cholesky_factor

#: Quantum of the normals in a ZMP row's key (rows of one polygon differ by far more).
NORMAL_STEPS = 8192


@njit(cache=True, nogil=True)
def row_keys(sample, zmp_steps, zmp_normals, period_samples, period_count, total,
             keys):  # pragma: no cover - compiled
    """Key of every row that can be recognised in the next cycle (else -1) into ``keys``.

    ZMP rows: the absolute fine sample and the quantised outward normal; acceleration rows:
    the absolute MPC sample and the axis (the side is the multiplier's sign). Kinematic and
    capture rows get no key (their variables are renumbered when a footstep is fixed).
    """
    count = zmp_steps.shape[0]
    span = 2 * NORMAL_STEPS + 1
    for r in range(count):
        nx = int(np.round(zmp_normals[r, 0] * NORMAL_STEPS)) + NORMAL_STEPS
        ny = int(np.round(zmp_normals[r, 1] * NORMAL_STEPS)) + NORMAL_STEPS
        keys[r] = ((sample + zmp_steps[r]) * span + nx) * span + ny
    for axis in range(2):
        for i in range(period_count):
            keys[count + axis * period_count + i] = -2 - 2 * (sample + (i + 1) * period_samples) - axis
    for r in range(count + 2 * period_count, total):
        keys[r] = -1


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def _forward(factor, source, out):  # pragma: no cover - compiled
    """``out = L^{-1} source`` (forward substitution)."""
    n = factor.shape[0]
    for i in range(n):
        value = source[i]
        for k in range(i):
            value -= factor[i, k] * out[k]
        out[i] = value / factor[i, i]


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def _backward(factor, source, out):  # pragma: no cover - compiled
    """``out = L^{-T} source`` (back substitution, by columns: rows of ``L`` read in order)."""
    n = factor.shape[0]
    for i in range(n):
        out[i] = source[i]
    for j in range(n - 1, -1, -1):
        value = out[j] / factor[j, j]
        out[j] = value
        for i in range(j):
            out[i] -= factor[j, i] * value


@njit(cache=True, nogil=True)
def _append(r, size, rows, lower, upper, values, factor, member, working, sense, sub_rows,
            sub_lower, sub_upper, flag):  # pragma: no cover - compiled
    """Append row ``r`` whitened (``L^{-1} C_r^T``), its bounds relative to ``C z0``."""
    member[r] = 1
    working[size], sense[size] = r, flag
    sub_upper[size] = upper[r] - values[r]
    sub_lower[size] = lower[r] - values[r]
    _forward(factor, rows[r], sub_rows[size])
    return size + 1


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def start(hessian, gradient, rows, lower, upper, tolerance, previous_keys, previous_signs, keys,
          factor, z0, values, member, working, sense, sub_rows, sub_lower, sub_upper, sample,
          zmp_steps, zmp_normals, period_samples, period_count):  # pragma: no cover - compiled
    """Factor ``H``, the unconstrained ``z0``, ``C z0`` and the first working subset.

    ``previous_keys`` (sorted) and ``previous_signs`` are the keys and multiplier signs of the
    previous cycle's active rows; ``keys`` receives this cycle's (:func:`row_keys` of the
    cycle at ``sample``, its ZMP rows' steps and normals).

    Returns:
        The subset's size, or -1 if ``H`` is not positive definite.
    """
    n = hessian.shape[0]
    total = rows.shape[0]
    row_keys(sample, zmp_steps, zmp_normals, period_samples, period_count, total, keys)
    if not cholesky_factor(hessian, factor):
        return -1
    white = np.empty(n)  # w0 = -L^{-1} g, then z0 = L^{-T} w0
    _forward(factor, gradient, white)
    for i in range(n):
        white[i] = -white[i]
    _backward(factor, white, z0)
    for r in range(total):
        value = 0.0
        for j in range(n):
            value += rows[r, j] * z0[j]
        values[r] = value
        member[r] = 0
    size = 0
    known = previous_keys.shape[0]
    if known:
        for r in range(total):
            key = keys[r]
            if key == -1:
                continue
            low = lower_bound(previous_keys, known, key)
            if low == known or previous_keys[low] != key:
                continue
            if previous_signs[low] > 0 and upper[r] < np.inf:
                flag = ACTIVE
            elif previous_signs[low] < 0 and lower[r] > -np.inf:
                flag = ACTIVE | LOWER
            else:
                continue
            size = _append(r, size, rows, lower, upper, values, factor, member, working, sense,
                           sub_rows, sub_lower, sub_upper, flag)
    for r in range(total):
        if not member[r] and (values[r] > upper[r] + tolerance or values[r] < lower[r] - tolerance):
            size = _append(r, size, rows, lower, upper, values, factor, member, working, sense,
                           sub_rows, sub_lower, sub_upper, 0)
    return size


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def grow(x, lam, size, rows, lower, upper, tolerance, check_tolerance, keys, factor, z0, values,
         member, working, sense, sub_rows, sub_lower, sub_upper, z, residuals, active_keys,
         active_signs):  # pragma: no cover - compiled
    """After a DAQP solve of the subset: append the violated rows, or check the result.

    Returns:
        The new size of the subset. If it did not grow, ``z`` holds the solution, ``residuals``
        ``(largest violation, relative stationarity residual, complementarity gap, active
        rows, active rows with a key)`` and the first ``residuals[4]`` entries of
        ``active_keys`` (sorted) and ``active_signs`` the keys and multiplier signs of the
        active rows that have one (keyless rows left out). A stationarity residual above
        ``check_tolerance`` ends the loop at once (violation and gap NaN: not evaluated).
    """
    n = factor.shape[0]
    total = rows.shape[0]
    deviation = np.empty(n)
    dual, scale = stationarity(x, lam, size, sub_rows, deviation)
    if not dual <= check_tolerance * scale:
        residuals[0], residuals[1], residuals[2], residuals[3] = np.nan, dual / scale, np.nan, 0.0
        return size
    _backward(factor, deviation, z)  # z = z0 + L^{-T} d
    for j in range(n):
        z[j] += z0[j]
    mark_sense(lam, size, sense)
    grown = size
    primal = 0.0
    current = np.empty(total)
    for r in range(total):
        value = 0.0
        for j in range(n):
            value += rows[r, j] * z[j]
        current[r] = value
        excess = max(value - upper[r], lower[r] - value)
        primal = max(primal, excess)
        if excess > tolerance and not member[r]:
            grown = _append(r, grown, rows, lower, upper, values, factor, member, working, sense,
                            sub_rows, sub_lower, sub_upper, 0)
    if grown > size:
        return grown
    gap = 0.0
    active = 0
    keyed = 0
    for p in range(size):
        if lam[p] == 0.0:
            continue
        r = working[p]
        active += 1
        if lam[p] > 0.0:
            gap = max(gap, abs(upper[r] - current[r]))
        else:
            gap = max(gap, abs(current[r] - lower[r]))
        key = keys[r]
        if key == -1:
            continue
        insert_sorted(active_keys, active_signs, keyed, key, 1.0 if lam[p] > 0.0 else -1.0)
        keyed += 1
    residuals[0], residuals[1], residuals[2], residuals[3] = primal, dual / scale, gap, active
    residuals[4] = keyed
    return size


#: Status of a cycle whose unconstrained minimiser satisfies every row (DAQP not called).
UNCONSTRAINED = "unconstrained"
#: DAQP's status of exit flag 1.
SOLVED = daqp_status(1)


class Buffers:
    """The loop's buffers for one number of variables and up to ``total`` rows."""

    def __init__(self, variables: int, total: int):
        self.total = total
        self.keys = np.empty(total, dtype=np.int64)
        self.factor = np.empty((variables, variables))
        self.z0, self.z, self.values = np.empty(variables), np.empty(variables), np.empty(total)
        self.member = np.empty(total, dtype=np.int32)
        self.working = np.empty(total, dtype=np.int64)
        self.sense = np.zeros(total, dtype=np.int32)
        self.sub_rows = np.empty((total, variables))
        self.sub_lower, self.sub_upper = np.empty(total), np.empty(total)
        self.found_keys, self.found_signs = np.empty(total, dtype=np.int64), np.empty(total)
        self.residuals = np.zeros(5)


class WorkingSet:
    """Buffers of the loop and the previous cycle's active rows, kept from cycle to cycle.

    Args:
        primal_tolerance: A row is violated beyond it [m] (DAQP's ``primal_tol`` too).
    """

    def __init__(self, primal_tolerance: float = 1e-10):
        self.tolerance = primal_tolerance
        self.active_keys = np.zeros(0, dtype=np.int64)
        self.active_signs = np.zeros(0)
        self._sets: dict[int, Buffers] = {}  # by number of variables

    def copy(self) -> WorkingSet:
        """A copy with the same previous active rows and buffers (scratch within one solve)."""
        other = WorkingSet(self.tolerance)
        other.active_keys, other.active_signs = self.active_keys, self.active_signs
        other._sets = self._sets
        return other

    def _buffers(self, variables: int, total: int) -> Buffers:
        """Buffers for ``variables`` and at least ``total`` rows (the kernels read ``total`` rows).

        One set per number of variables (a footstep variable appears and is fixed every step),
        each kept at twice the largest row count seen.
        """
        held = self._sets.get(variables)
        if held is None or held.total < total:
            held = self._sets[variables] = Buffers(
                variables, total if held is None else max(total, 2 * held.total))
        return held

    def solve(self, problem, cycle, period_samples: int, period_count: int,
              check_tolerance: float, solve_function):
        """Run the loop (module docstring) on ``problem``, the QP of ``cycle``.

        Args:
            problem: The physical QP (rows: ZMP, acceleration, kinematic, capture).
            cycle: Its :class:`~mpcwalk.com.velocity.problem.VelocityCycle` (the rows' keys).
            period_samples: Samples per MPC period.
            period_count: MPC periods of the horizon.
            check_tolerance: Largest violation, stationarity residual and complementarity gap.
            solve_function: ``daqp.solve``.

        Returns:
            ``(ok, z, status, reason, iterations, active rows, primal, dual)``; on success the
            active rows' keys become the next cycle's warm start.
        """
        rows, lower, upper = problem.C, problem.l, problem.u
        variables, total = rows.shape[1], rows.shape[0]
        b = self._buffers(variables, total)
        size = start(problem.H, problem.g, rows, lower, upper, self.tolerance, self.active_keys,
                     self.active_signs, b.keys, b.factor, b.z0, b.values, b.member, b.working,
                     b.sense, b.sub_rows, b.sub_lower, b.sub_upper, cycle.sample, cycle.zmp_steps,
                     cycle.zmp_normals, period_samples, period_count)
        return self.finish(b, size, rows, lower, upper, check_tolerance, solve_function)

    def finish(self, b: Buffers, size: int, rows: np.ndarray, lower: np.ndarray, upper: np.ndarray,
               check_tolerance: float, solve_function, regrow=None):
        """The loop after :func:`start` gave the first subset of ``size`` rows into ``b``.

        ``regrow(x, lam, size)``: :func:`grow` on these rows and buffers (the call below if None).

        Returns:
            As :meth:`solve`.
        """
        if size < 0:
            return False, None, "NOT_CONVEX", "the Hessian is not positive definite", 0, 0, np.inf, np.inf
        if size == 0:
            self.active_keys, self.active_signs = self.active_keys[:0], self.active_signs[:0]
            return True, b.z0.copy(), UNCONSTRAINED, "", 0, 0, 0.0, 0.0
        total = rows.shape[0]
        iterations, residuals = 0, b.residuals
        for _ in range(total + 1):
            x, _, exitflag, info = solve_function(
                None, None, b.sub_rows[:size], b.sub_upper[:size], b.sub_lower[:size],
                b.sense[:size], primal_tol=self.tolerance)
            iterations += int(info["iterations"])
            if exitflag != 1:
                return False, None, daqp_status(exitflag), f"daqp exit flag {exitflag} on {size} rows", \
                    iterations, 0, np.inf, np.inf
            if regrow is None:
                grown = grow(x, info["lam"], size, rows, lower, upper, self.tolerance, check_tolerance,
                             b.keys, b.factor, b.z0, b.values, b.member, b.working, b.sense,
                             b.sub_rows, b.sub_lower, b.sub_upper, b.z, residuals, b.found_keys,
                             b.found_signs)
            else:
                grown = regrow(x, info["lam"], size)
            if grown == size:
                break
            size = grown
        else:
            return False, None, "DAQP_SUBSET_LIMIT", "constraint generation did not settle", \
                iterations, 0, np.inf, np.inf
        primal, dual, gap, active = (float(residuals[0]), float(residuals[1]), float(residuals[2]),
                                     int(residuals[3]))
        reason = kkt_rejection(primal, dual, gap, check_tolerance)
        if reason:
            return False, None, SOLVED, reason, iterations, active, primal, dual
        keyed = int(residuals[4])
        self.active_keys = b.found_keys[:keyed].copy()
        self.active_signs = b.found_signs[:keyed].copy()
        return True, b.z.copy(), SOLVED, "", iterations, active, primal, dual
