"""One cycle of the QP on preallocated buffers: the exact shortcut, then the deviation QP.

:class:`FastCycle` evaluates the unconstrained optimum and every row's slack
(:mod:`mpcwalk.com.qp.affine`, compiled by :mod:`mpcwalk.com.qp.kernels`). If every slack is at
least ``-eps_abs`` the optimum is the solution: status :data:`UNCONSTRAINED`, no solver called.
Otherwise the rows are written into the buffers and the deviation QP is solved by DAQP
(:class:`~mpcwalk.com.qp.active_set.DeviationSolver`). The controller
(:class:`~mpcwalk.com.mpc.QpWalkingMpc`) runs the fallback chain around it.
"""

from __future__ import annotations

import time

import numpy as np

from .active_set import DeviationResult, DeviationSolver, RowBuffers, fill_rows_numpy
from .affine import INITIAL_STEPS, AffineCycle, CycleBuffers, evaluate_numpy
from .condensed import CondensedQp
from .params import QpParameters
from .sampling import KeySampler
from .solution import QpSolution

#: Status of a cycle solved by the exact unconstrained shortcut (no solver called).
UNCONSTRAINED = "unconstrained"
_EMPTY = np.zeros(0)
_EMPTY.setflags(write=False)


class FastCycle:
    """The unconstrained shortcut and the deviation QP of one controller.

    Args:
        condensed: The controller's condensed QP (costs, maps, which rows).
        sampler: Its constraint sampler.
        qp_params: Settings (``unconstrained_shortcut``, ``kernel``, tolerances).
    """

    def __init__(self, condensed: CondensedQp, sampler: KeySampler, qp_params: QpParameters):
        self.affine = affine = AffineCycle.build(condensed, sampler, qp_params.zmp_margin)
        self.sampler = sampler
        self.kernel = qp_params.kernel
        if qp_params.kernel == "numba":
            from . import kernels, working_set

            self._compiled, self._kernels = kernels.CompiledEvaluator(affine), kernels
            #: The compiled constraint-generation kernels (:mod:`mpcwalk.com.qp.working_set`).
            self.working_set = working_set
        else:
            self._compiled, self._kernels, self.working_set = None, None, None
        #: Gram matrix ``B B^T`` of the rows' basis (ZMP at every fine step, accelerations, capture
        #: point), for the check of :func:`~mpcwalk.com.qp.working_set.grow` when ``N > m + 1``
        #: (then it can cost less than ``C d``); empty otherwise.
        self.gram = np.zeros((0, 0))
        if self._kernels is not None and affine.period_count > affine.samples_per_period + 1:
            basis = np.vstack([affine.zmp_input, affine.acceleration_input,
                               affine.capture_input[None]])
            self.gram = np.ascontiguousarray(basis @ basis.T)
        #: ``(2, len(gram))`` scratch of the Gram-matrix evaluation.
        self.along = np.zeros((2, len(self.gram)))
        #: Whether a cycle whose unconstrained optimum satisfies every row skips the solver.
        self.shortcut = qp_params.unconstrained_shortcut and not affine.has_equalities
        self.tolerance = qp_params.eps_abs
        self.solver = DeviationSolver(qp_params.eps_abs, qp_params.max_iter,
                                      qp_params.residual_tolerance)
        self.buffers: CycleBuffers | None = None
        self.rows: RowBuffers | None = None
        self._edges = 0
        self._total = 0  # rows written by the last fill_rows (0: not yet this cycle)

    def prepare(self, starts: np.ndarray, edges: int) -> None:
        """Size the buffers for a reference with phases at rows ``starts``, ``edges`` rows per polygon."""
        #: ``(P,)`` first row of every phase in the reference's own rows (a window may not start at 0).
        self.starts_rows = np.ascontiguousarray(starts, dtype=np.int64)
        steps = max(self.affine.step_capacity(self.sampler, starts), INITIAL_STEPS)
        n = self.affine.period_count
        buffers = self.buffers
        if buffers is None or len(buffers.steps) < steps or self._edges != edges:
            self.buffers = CycleBuffers.allocate(self.affine, steps, edges)
            self._edges = edges
        capacity = steps * edges + 2 * n + edges
        if self.rows is None or self.rows.capacity < capacity:
            self.rows = RowBuffers.allocate(capacity, 2 * n)

    def evaluate(self, sample: int, com_state: np.ndarray, previous_jerk: np.ndarray,
                 zmp_reference: np.ndarray, table, starts: np.ndarray, norm_sums: np.ndarray) -> float:
        """Fill the buffers for the cycle at row ``sample`` of the reference; return the smallest slack."""
        self._total = 0
        if self._compiled is not None:
            return self._compiled(sample, com_state, previous_jerk, zmp_reference, table.phase_index,
                                  starts, table.normals, table.offsets, norm_sums, self.buffers)
        return evaluate_numpy(self.affine, sample, com_state, previous_jerk, zmp_reference, table,
                              starts, norm_sums, self.buffers)

    def unconstrained_solution(self, start: float) -> QpSolution:
        """The optimum in the buffers as the cycle's solution (status :data:`UNCONSTRAINED`)."""
        b = self.buffers
        x = b.variables.T.reshape(-1)
        elapsed = time.perf_counter() - start
        return QpSolution(True, x, _EMPTY, _EMPTY, b.jerks.copy(), UNCONSTRAINED, UNCONSTRAINED,
                          elapsed, 0.0)

    def fill_rows(self, sample: int, normals: np.ndarray) -> int:
        """Write the deviation QP's bounds (numpy: and rows) of the evaluated cycle, once per cycle.

        Returns:
            The size of the row index space (:func:`~mpcwalk.com.qp.active_set.fill_rows_numpy`).
        """
        if self._total:
            return self._total
        a, b, r = self.affine, self.buffers, self.rows
        self._normals = normals
        #: The cycle's first sample (the row keys are absolute: ``sample + step``).
        self.sample = sample
        if self._kernels is not None:
            self._total = int(self._kernels.fill_bounds(
                sample, b.steps, b.slack, b.acceleration_slack, b.capture_slack, int(b.scalars[0]),
                a.samples_per_period, a.bounds_acceleration, a.capture_point, r.upper, r.lower,
                r.keys))
        else:
            self._total = fill_rows_numpy(a, sample, b, normals, r.rows, r.upper, r.lower, r.keys)
        return self._total

    def values(self, d: np.ndarray, out: np.ndarray) -> None:
        """``C d`` of every row of the index space into ``out`` (compiled, ``C`` never formed)."""
        a, b = self.affine, self.buffers
        self._kernels.row_values(d, b.steps, b.phases, int(b.scalars[0]), int(b.scalars[2]),
                                 self._normals, a.zmp_input, a.acceleration_input, a.capture_input,
                                 a.bounds_acceleration, a.capture_point, out)

    def subset(self, indices: np.ndarray, out: np.ndarray) -> None:
        """The rows ``indices`` of the index space into ``out`` (compiled)."""
        a, b = self.affine, self.buffers
        self._kernels.fill_subset(indices, len(indices), b.steps, b.phases, int(b.scalars[0]),
                                  int(b.scalars[2]), self._normals, a.zmp_input,
                                  a.acceleration_input, a.capture_input, a.bounds_acceleration,
                                  out)

    def operator(self) -> tuple:
        """The arrays of the compiled row operator of the evaluated cycle (``C`` never formed).

        ``(steps, phases, count, end_phase, normals, zmp_input, acceleration_input,
        capture_input, with_acceleration, with_capture)``, as
        :func:`~mpcwalk.com.qp.working_set.grow` takes them.
        """
        a, b = self.affine, self.buffers
        return (b.steps, b.phases, int(b.scalars[0]), int(b.scalars[2]), self._normals,
                a.zmp_input, a.acceleration_input, a.capture_input, a.bounds_acceleration,
                a.capture_point)

    def solve_rows(self, sample: int, normals: np.ndarray, warm: bool) -> DeviationResult:
        """The deviation QP of the evaluated cycle, solved by DAQP (warm or cold)."""
        total = self.fill_rows(sample, normals)
        return self.solver.solve(self.rows, total, warm, None if self._kernels is None else self)

    def apply(self, result: DeviationResult, com_state: np.ndarray, previous_jerk: np.ndarray) -> None:
        """Move the buffers' optimum by a solved deviation (variables, jerks, rollout)."""
        b, a = self.buffers, self.affine
        if self._kernels is not None:
            self.working_set.apply_deviation(result.deviation, a.jerk_input, a.fine_from_state,
                                             a.fine_from_jerk, com_state, b.variables, b.jerks,
                                             b.fine)
            return
        n = a.period_count
        d = result.deviation.reshape(2, n).T  # (N, 2)
        b.variables += d
        b.jerks += a.jerk_input @ d
        self.rollout(com_state)

    def set_jerks(self, jerks: np.ndarray, com_state: np.ndarray) -> None:
        """Take another back end's jerks into the buffers (for the rollout)."""
        self.buffers.jerks[:] = jerks
        self.rollout(com_state)

    def rollout(self, com_state: np.ndarray) -> None:
        """The state at the cycle's ``m`` samples under the buffers' first jerk."""
        a, b = self.affine, self.buffers
        b.fine[:] = (np.einsum("jab,bd->jad", a.fine_from_state, com_state)
                     + a.fine_from_jerk[:, :, None] * b.jerks[0])

    def constrained_solution(self, result: DeviationResult, attempts: tuple[str, ...], start: float,
                             build_time: float) -> QpSolution:
        """The kept deviation as the cycle's solution."""
        b = self.buffers
        elapsed = time.perf_counter() - start
        return QpSolution(True, b.variables.T.reshape(-1), _EMPTY, _EMPTY, b.jerks.copy(),
                          result.status, self.solver.name, build_time, elapsed - build_time,
                          len(attempts) > 1, "; ".join(attempts[:-1]), result.iterations,
                          result.primal_residual, result.dual_residual, attempts,
                          len(result.active_keys))
