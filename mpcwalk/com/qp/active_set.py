"""The default back end: a stateless ``daqp.solve`` on the deviation QP, in preallocated buffers.

When the unconstrained optimum ``w*`` violates a row (:mod:`mpcwalk.com.qp.affine`), the cycle's QP
is solved in the deviation ``d = w - w*``:

.. math::

    \\min_d \\tfrac12 |d|^2 \\quad \\text{s.t.} \\quad l_r - C_r w^* \\le C_r d \\le u_r - C_r w^*

(the Hessian is the identity, the linear term zero; the bounds are the rows' slacks). Every
finite row is written once into buffers sized for the reference (:func:`fill_rows_numpy`; the
compiled path writes only the bounds, :func:`~mpcwalk.com.qp.kernels.fill_bounds`, and runs
the loop below in :mod:`mpcwalk.com.qp.working_set`). DAQP is handed only a *working subset*: the
rows violated or active at ``d = 0`` (plus, warm, the rows active in the previous cycle, with
DAQP's ``sense`` marking them active). After each solve every row is evaluated at ``d``; rows
it violates join the subset and DAQP solves again (constraint generation). The result is the
exact solution of the whole QP: it satisfies every row, and its KKT conditions with the subset's
multipliers (zero elsewhere) are those of the whole problem. Each is checked: primal
feasibility of every row, stationarity ``d + C_W^T lambda = 0``, the multipliers' signs and
complementarity.

A solve that fails (DAQP's exit flag, or the check) is reported in the attempt list; the cycle
then tries again cold (no previous active set), then another back end
(:meth:`~mpcwalk.com.mpc.QpWalkingMpc.solve`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...optional import import_optional
from .affine import AffineCycle, CycleBuffers
from .daqp_backend import daqp_status

_NO_KEYS = np.zeros(0, dtype=np.int64)
#: Compiled path: a polygon row violated after a solve brings the same edge at every other
#: constrained sample of its support phase into the subset (a reach of that many samples).
REACH = 1 << 20
#: Compiled path: up to this many variables, a row violated at ``d = 0`` does so too. Measured
#: on the constrained walks of :mod:`mpcwalk.bench.walks`: with 32 variables (the pushed walk,
#: about 14 samples a phase) it saves DAQP rounds after a push (worst cycle 126 -> 90 us);
#: with 160 (the seed-timing walk, 60 samples a phase, rows five times dearer) the larger
#: subsets cost more than the rounds they save (constrained median 54 -> 83 us).
WHOLE_PHASE_START_VARIABLES = 64

#: DAQP's ``sense`` bits: active (used as warm start), and the lower bound for two-sided rows.
ACTIVE, LOWER = 1, 2


def kkt_rejection(primal: float, dual: float, complementarity: float, tolerance: float) -> str:
    """Why a working-set answer fails its KKT check ("" when it passes; NaN residuals fail).

    Args:
        primal: Largest constraint violation.
        dual: Relative stationarity residual.
        complementarity: Largest distance of an active row from its bound.
        tolerance: The bound on each of them.
    """
    if not dual <= tolerance:
        return f"stationarity residual {dual:.3g} > {tolerance:g}"
    if not primal <= tolerance:
        return f"constraint violation {primal:.3g} > {tolerance:g}"
    if not complementarity <= tolerance:
        return f"active row off its bound by {complementarity:.3g} > {tolerance:g}"
    return ""
#: Key of the capture-point rows (``-(1 << 40) - edge``): the terminal rows keep their key.
CAPTURE_KEY = -(1 << 40)


def fill_rows_numpy(affine: AffineCycle, sample: int, out: CycleBuffers, normals: np.ndarray,
                    rows: np.ndarray, upper: np.ndarray, lower: np.ndarray, keys: np.ndarray) -> int:
    """Write every row of the deviation QP (reference implementation); return their count.

    The *row index space*, in order: the ZMP rows ``s E + e`` of the ``S`` constrained samples
    (padding edges included, with ``+inf`` bounds: never violated, never in a working subset;
    key ``(k + j_s) * 16 + e``), the acceleration rows of the x then y axis at the MPC samples
    (two-sided; key ``-((k + i m) * 2 + axis) - 1``), the capture-point rows (key
    ``-(1 << 40) - e``). The compiled kernels (:mod:`mpcwalk.com.qp.kernels`) never form these
    rows: they write the bounds, evaluate ``C d`` and copy out a working subset.
    """
    n, edges = affine.period_count, out.slack.shape[1]
    count, _, end_phase = (int(v) for v in out.scalars)
    total = count * edges
    steps, phases = out.steps[:count], out.phases[:count]
    zmp_rows = affine.zmp_input[steps - 1]  # (S, N)
    row_normals = normals[phases]  # (S, E, 2)
    block = rows[:total].reshape(count, edges, 2 * n)
    block[:, :, :n] = row_normals[:, :, :1] * zmp_rows[:, None, :]
    block[:, :, n:] = row_normals[:, :, 1:] * zmp_rows[:, None, :]
    upper[:total], lower[:total] = out.slack[:count].reshape(-1), -np.inf
    keys[:total] = ((sample + steps)[:, None] * 16 + np.arange(edges)).reshape(-1)
    if affine.bounds_acceleration:
        block = rows[total: total + 2 * n]
        block[:] = 0.0
        block[:n, :n] = block[n:, n:] = affine.acceleration_input
        upper[total: total + 2 * n] = out.acceleration_slack[0].T.reshape(-1)
        lower[total: total + 2 * n] = -out.acceleration_slack[1].T.reshape(-1)
        mpc = sample + affine.samples_per_period * np.arange(1, n + 1)
        keys[total: total + 2 * n] = -(np.concatenate([mpc * 2, mpc * 2 + 1])) - 1
        total += 2 * n
    if affine.capture_point:
        edge_normals = normals[end_phase]
        rows[total: total + edges, :n] = edge_normals[:, :1] * affine.capture_input
        rows[total: total + edges, n: 2 * n] = edge_normals[:, 1:] * affine.capture_input
        upper[total: total + edges], lower[total: total + edges] = out.capture_slack, -np.inf
        keys[total: total + edges] = CAPTURE_KEY - np.arange(edges)
        total += edges
    return total


@dataclass
class RowBuffers:
    """The deviation QP's rows and DAQP's arrays, allocated once per reference (grown if needed)."""

    rows: np.ndarray
    upper: np.ndarray
    lower: np.ndarray
    keys: np.ndarray
    values: np.ndarray
    sub_rows: np.ndarray
    sub_upper: np.ndarray
    sub_lower: np.ndarray
    sense: np.ndarray
    hessian: np.ndarray
    linear: np.ndarray
    working: np.ndarray
    member: np.ndarray
    deviation: np.ndarray
    active_keys: np.ndarray
    active_signs: np.ndarray

    @classmethod
    def allocate(cls, capacity: int, variables: int) -> RowBuffers:
        """Buffers for ``capacity`` rows on ``variables`` decision variables."""
        hessian = np.eye(variables)
        return cls(np.zeros((capacity, variables)), np.zeros(capacity), np.zeros(capacity),
                   np.zeros(capacity, dtype=np.int64), np.zeros(capacity),
                   np.zeros((capacity, variables)), np.zeros(capacity), np.zeros(capacity),
                   np.zeros(capacity, dtype=np.int32), hessian, np.zeros(variables),
                   np.zeros(capacity, dtype=np.int64), np.zeros(capacity, dtype=np.int8),
                   np.zeros(variables), np.zeros(capacity, dtype=np.int64), np.zeros(capacity))

    @property
    def capacity(self) -> int:
        """Rows the buffers hold."""
        return len(self.upper)


@dataclass(frozen=True)
class Attempt:
    """One solve of the chain: which back end and start, its status, whether it was kept."""

    solver: str
    start: str
    status: str
    ok: bool
    reason: str = ""

    def __str__(self) -> str:
        text = f"{self.solver} {self.start}: {self.status}"
        return text + (f" ({self.reason})" if self.reason and not self.ok else "")


@dataclass(frozen=True)
class DeviationResult:
    """A checked deviation ``d`` (``(2 N,)``, x then y) and its diagnostics."""

    ok: bool
    deviation: np.ndarray | None
    status: str
    reason: str
    iterations: int
    active_keys: np.ndarray
    active_signs: np.ndarray
    primal_residual: float
    dual_residual: float


class DeviationSolver:
    """Constraint generation over DAQP's stateless ``solve`` (module docstring).

    DAQP is called without a Hessian nor a linear term (``H = f = None``): it then solves the
    least-distance problem ``min 1/2 |d|^2`` s.t. ``l <= A d <= u`` directly, without the
    Cholesky factorisation of an identity Hessian (15 us of a 20 us call at 160 variables).
    The result is checked independently of DAQP all the same.

    Args:
        eps_abs: DAQP's primal tolerance, and the violation above which a row joins the subset.
        max_iter: DAQP's iteration limit per solve.
        residual_tolerance: Tolerance of the independent check (violation [m], stationarity).
        reach: Compiled path: a polygon row violated after a solve brings the same edge at up
            to this many neighbouring constrained samples of its phase into the subset
            (:func:`~mpcwalk.com.qp.working_set.grow`).
        start_reach: The same for the rows violated at ``d = 0`` (None: :data:`REACH` up to
            :data:`WHOLE_PHASE_START_VARIABLES` variables, else 0).
    """

    name = "daqp"

    def __init__(self, eps_abs: float, max_iter: int, residual_tolerance: float,
                 reach: int = REACH, start_reach: int | None = None):
        #: ``daqp.solve`` (imported at the first solve; replaced in tests to inject failures).
        self.solve_function = None
        self.eps_abs, self.max_iter, self.tolerance = eps_abs, max_iter, residual_tolerance
        self.reach, self._start_reach = reach, start_reach
        self.active_keys = np.zeros(0, dtype=np.int64)
        self.active_signs = np.zeros(0)
        self._residuals = np.zeros(4)

    def start_reach(self, variables: int) -> int:
        """The reach of the rows violated at ``d = 0`` on ``variables`` decision variables."""
        if self._start_reach is not None:
            return self._start_reach
        return self.reach if variables <= WHOLE_PHASE_START_VARIABLES else 0

    def reset(self) -> None:
        """Forget the previous active set."""
        self.active_keys = np.zeros(0, dtype=np.int64)
        self.active_signs = np.zeros(0)

    def _daqp(self, buffers: RowBuffers, size: int):
        """One DAQP solve of the subset's first ``size`` rows: ``(d, lam, exit flag, iterations)``."""
        if self.solve_function is None:
            self.solve_function = import_optional("daqp", "daqp", "solvers").solve
        hessian, linear = (None, None) if size else (buffers.hessian, buffers.linear)
        x, _, exitflag, info = self.solve_function(
            hessian, linear, buffers.sub_rows[:size], buffers.sub_upper[:size],
            buffers.sub_lower[:size], buffers.sense[:size], primal_tol=self.eps_abs,
            iter_limit=self.max_iter)
        return x, info["lam"], exitflag, int(info["iterations"])

    def solve(self, buffers: RowBuffers, total: int, warm: bool, ops=None) -> DeviationResult:
        """Solve the deviation QP of the ``total`` rows of the index space in ``buffers``.

        ``ops`` is the compiled row operator (:class:`~mpcwalk.com.qp.fast.FastCycle`: its
        :meth:`operator` arrays, ``C`` never formed), used by the compiled loop of
        :mod:`mpcwalk.com.qp.working_set`; None runs the numpy reference loop on the rows written
        in ``buffers.rows``.
        """
        if ops is not None:
            return self._solve_compiled(buffers, total, warm, ops)
        rows, upper, lower = buffers.rows[:total], buffers.upper[:total], buffers.lower[:total]
        tolerance = self.eps_abs
        subset = (upper < tolerance) | (lower > -tolerance)
        sense_of = {}
        if warm and len(self.active_keys):
            keys = buffers.keys[:total]
            previous = np.isin(keys, self.active_keys)
            if previous.any():
                subset |= previous
                where = np.searchsorted(self.active_keys, keys[previous])
                signs = self.active_signs[np.minimum(where, len(self.active_keys) - 1)]
                sense_of = dict(zip(np.flatnonzero(previous).tolist(), signs.tolist()))
        working = np.flatnonzero(subset)
        iterations = 0
        values = buffers.values[:total]
        for _ in range(total + 1):
            size = len(working)
            np.take(buffers.rows, working, axis=0, out=buffers.sub_rows[:size])
            np.take(buffers.upper, working, out=buffers.sub_upper[:size])
            np.take(buffers.lower, working, out=buffers.sub_lower[:size])
            sense = buffers.sense[:size]
            sense[:] = 0
            for position, row in enumerate(working.tolist()):
                sign = sense_of.get(row)
                if sign is not None:
                    sense[position] = ACTIVE | (LOWER if sign < 0 else 0)
            x, lam, exitflag, used = self._daqp(buffers, size)
            iterations += used
            d = np.asarray(x, dtype=float)
            status = daqp_status(exitflag)
            if exitflag != 1:
                return self._failed(status, f"status {status}", iterations)
            np.dot(rows, d, out=values)
            violated = np.flatnonzero((values - upper > tolerance) | (lower - values > tolerance))
            if not len(violated):
                return self._check(buffers, total, working, d, np.asarray(lam, float),
                                   status, iterations)
            sense_of = {row: sign for row, sign in zip(working.tolist(), np.sign(lam).tolist())
                        if sign}
            working = np.union1d(working, violated)
        return self._failed("DAQP_SUBSET_LIMIT", "constraint generation did not settle", iterations)

    def _solve_compiled(self, buffers: RowBuffers, total: int, warm: bool, ops) -> DeviationResult:
        """The loop of :mod:`mpcwalk.com.qp.working_set`: one compiled call per round."""
        working_set = ops.working_set
        b = buffers
        active = self.active_keys if warm else _NO_KEYS
        operator = ops.operator()
        size = working_set.start_working(total, b.upper, b.lower, self.eps_abs, active,
                                         self.active_signs, ops.sample,
                                         ops.affine.samples_per_period,
                                         self.start_reach(len(b.deviation)), b.member, b.working,
                                         b.sense, b.sub_upper, b.sub_lower, b.sub_rows,
                                         *operator[:-1])
        iterations, residuals = 0, self._residuals
        for _ in range(total + 1):
            x, lam, exitflag, used = self._daqp(b, size)
            iterations += used
            if exitflag != 1:
                status = daqp_status(exitflag)
                return self._failed(status, f"status {status}", iterations)
            grown = working_set.grow(x, lam, size, total, b.values, b.upper, b.lower, self.eps_abs,
                                     self.tolerance, self.reach, b.member, b.working, b.sense,
                                     b.sub_upper, b.sub_lower, b.sub_rows, *operator, ops.gram,
                                     ops.along, b.deviation, b.keys, b.active_keys,
                                     b.active_signs, residuals)
            if grown == size:
                active = int(residuals[3])
                return self._result(b.deviation.copy(), float(residuals[0]), float(residuals[1]),
                                    float(residuals[2]), iterations, b.active_keys[:active].copy(),
                                    b.active_signs[:active].copy())
            size = grown
        return self._failed("DAQP_SUBSET_LIMIT", "constraint generation did not settle", iterations)

    def _failed(self, status: str, reason: str, iterations: int) -> DeviationResult:
        empty = np.zeros(0)
        return DeviationResult(False, None, status, reason, iterations, empty.astype(np.int64), empty,
                               np.inf, np.inf)

    def _check(self, buffers: RowBuffers, total: int, working: np.ndarray, d: np.ndarray,
               lam: np.ndarray, status: str, iterations: int) -> DeviationResult:
        """Primal feasibility of every row, stationarity, multiplier signs, complementarity."""
        values, upper, lower = buffers.values[:total], buffers.upper[:total], buffers.lower[:total]
        primal = float(max(np.max(values - upper, initial=0.0), np.max(lower - values, initial=0.0)))
        sub_rows = buffers.sub_rows[: len(working)]
        stationarity = d + sub_rows.T @ lam
        scale = max(1.0, float(np.abs(d).max(initial=0.0)), float(np.abs(lam).max(initial=0.0)))
        dual = float(np.abs(stationarity).max(initial=0.0)) / scale
        value = values[working]
        gap_upper = np.where(lam > 0, np.abs(upper[working] - value), 0.0)
        gap_lower = np.where(lam < 0, np.abs(value - lower[working]), 0.0)
        complementarity = float(max(gap_upper.max(initial=0.0), gap_lower.max(initial=0.0)))
        active = np.flatnonzero(lam)
        keys = buffers.keys[working[active]]
        order = np.argsort(keys)
        return self._result(d, primal, dual, complementarity, iterations, keys[order],
                            np.sign(lam[active])[order])

    def _result(self, d: np.ndarray, primal: float, dual: float, complementarity: float,
                iterations: int, keys: np.ndarray, signs: np.ndarray) -> DeviationResult:
        """The checked result (active keys sorted): rejected if a residual exceeds the tolerance."""
        reason = kkt_rejection(primal, dual, complementarity, self.tolerance)
        return DeviationResult(not reason, d, "DAQP_SOLVED", reason, iterations, keys, signs,
                               primal, dual)

    def keep(self, result: DeviationResult) -> None:
        """Remember the active set of a kept result for the next warm start (sorted keys)."""
        self.active_keys, self.active_signs = result.active_keys, result.active_signs

