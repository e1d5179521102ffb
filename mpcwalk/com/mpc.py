"""Receding-horizon constrained QP walking controller on the cart-table (Wieber 2006, Herdt 2010).

Every MPC period ``m T`` the controller solves, for the jerks ``u_0 .. u_{N-1}`` of both axes,

.. math::

    \\min_u \\; J(u) \\quad \\text{s.t.} \\quad
    n_e^T p(k + j) \\le d_e(k + j) - \\delta \\quad \\forall j, e

where ``J`` is Kajita's preview-control cost with its Riccati terminal cost (default) or the
Herdt cost (:mod:`mpcwalk.com.qp.problem`), ``p(k + j)`` the cart-table ZMP ``j`` sampling periods
ahead, and ``(n_e, d_e)`` the half-planes of the support polygon of that sample shrunk by the
margin ``delta`` (:mod:`mpcwalk.com.qp.constraints`) at the key samples of
:mod:`mpcwalk.com.qp.sampling` (so that the ZMP is inside at every sample). The first jerk is
applied for ``m`` sampling periods, integrated exactly, and the problem is solved again from the
new state.

The timing rule (double support at least one MPC period) is :meth:`QpWalkingMpc.check_reference`'s.
Each cycle first tries the exact unconstrained shortcut, then the fallback chain of
:mod:`mpcwalk.com.qp.chain` (default back end: :mod:`mpcwalk.com.qp.active_set`).

**Where it equals preview control.** With ``period = T``, ``horizon_time = preview_time``, the
preview cost and no constraint, the QP's first input is Katayama's optimal increment (Kajita
2003) and the trajectories coincide with :class:`~mpcwalk.com.preview.PreviewController`'s (tested
to 1e-6 m). **Where it does better:** with constraints, the ZMP stays inside the support
polygons at every sample, where preview control's may leave them.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..bounds import require_finite
from ..errors import ParameterError
from ..params import PreviewWeights, WalkingParameters
from ..steps.reference import ZmpReference
from ..trajectory import WalkTrajectory
from .comparison import comparison_metrics, zmp_margin
from .online import CycleOutput, PreviewStreaming, run_generator
from .preview import PreviewController, compute_gains
from .qp.chain import DAQP, fallback_route, no_solution, solve_backend, solve_daqp
from .qp.condensed import CondensedQp
from .qp.constraints import PolygonTable
from .qp.examples import example_plan, example_violating_plan, example_violating_reference
from .qp.factory import make_backend
from .qp.fast import FastCycle
from .qp.layout import ReferenceLayout, update_layout
from .qp.params import ConstraintSampling, CostKind, QpParameters, TerminalCondition
from .qp.problem import CycleData, herdt_cost, prediction, preview_cost
from .qp.sampling import KeySampler
from .qp.solution import QpSolution

__all__ = [
    "ConstraintSampling",
    "CostKind",
    "QpParameters",
    "QpSolution",
    "QpState",
    "QpWalkingMpc",
    "TerminalCondition",
    "compare_generators",
    "comparison_metrics",
    "example_plan",
    "example_violating_plan",
    "example_violating_reference",
    "zmp_margin",
]


@dataclass(frozen=True)
class QpState:
    """State of the QP controller between two cycles.

    Attributes:
        com_state: ``(3, 2)`` cart-table state ``[c, c', c'']`` of the x and y axes.
        previous_jerk: ``(2,)`` jerk applied over the previous MPC period [m/s^3].
        sample: Index ``k`` of the sample the state is at.
        cycle: Number of cycles run so far.
    """

    com_state: np.ndarray
    previous_jerk: np.ndarray
    sample: int = 0
    cycle: int = 0


class QpWalkingMpc:
    """Constrained receding-horizon QP on the same cart-table and footsteps as preview control.

    Args:
        params: Walking parameters (sampling period, CoM height, gravity).
        qp_params: QP settings (period, horizon, cost, constraints, solver).
        weights: Preview-cost weights (the preview controller's defaults if None).

    Raises:
        ParameterError: If the MPC period is not a whole multiple of the sampling period, or the
            solver is unknown.

    Example:
        >>> from mpcwalk.steps.reference import zmp_reference
        >>> plan, params = example_violating_plan()
        >>> reference = zmp_reference(plan, params)
        >>> qp = QpWalkingMpc(params, QpParameters(period=0.02, horizon_time=0.8))
        >>> trajectory = qp.run(reference)  # doctest: +SKIP
        >>> bool(zmp_margin(trajectory, reference).min() >= -1e-6)  # doctest: +SKIP
        True
    """

    name = "qp"

    def __init__(self, params: WalkingParameters | None = None,
                 qp_params: QpParameters | None = None, weights: PreviewWeights | None = None):
        self.params = params = params or WalkingParameters()
        self.qp_params = qp_params = qp_params or QpParameters()
        self.weights = weights or PreviewWeights()
        self.cycle_samples = qp_params.samples_per_period(params.sampling_period)
        self.period_count = qp_params.period_count
        self.prediction = prediction(params.sampling_period, self.cycle_samples, self.period_count,
                                     params.com_height, params.gravity)
        riccati = None
        if qp_params.cost == CostKind.PREVIEW.value:
            gains = compute_gains(params.com_height, qp_params.period, qp_params.horizon_time,
                                  params.gravity, self.weights)
            riccati = gains.riccati
            cost = preview_cost(self.prediction, self.weights, riccati)
        else:
            cost = herdt_cost(self.prediction, qp_params)
        self.sampler = KeySampler(qp_params, self.cycle_samples, self.period_count,
                                  params.sampling_period)
        self.condensed = CondensedQp(self.prediction, cost, qp_params,
                                     math.sqrt(params.gravity / params.com_height),
                                     self.sampler.bounds_acceleration)
        self._riccati = riccati
        self._layout: ReferenceLayout | None = None
        self.fast = FastCycle(self.condensed, self.sampler, qp_params)
        #: The back ends of the fallback chain (:mod:`mpcwalk.com.qp.chain`), the solver first.
        self.route = fallback_route(qp_params.solver, qp_params.fallback_solver)
        self._backends: dict = {}
        #: The configured solver's back end object (None for ``'daqp'``, solved on the buffers).
        self.backend = None if qp_params.solver == DAQP else self._backend(qp_params.solver)
        self._mpc_offsets = self.cycle_samples * np.arange(self.period_count + 1)

    def describe(self) -> dict[str, Any]:
        """Settings recorded in the trajectory's diagnostics."""
        q = self.qp_params
        return {"solver": self.route[0] if self.backend is None else self.backend.name,
                "fallback_solvers": self.route[1:], "unconstrained_shortcut": self.fast.shortcut,
                "kernel": q.kernel, "period": q.period, "horizon_time": q.horizon_time,
                "cost": q.cost, "constrained": q.constrained, "zmp_margin": q.zmp_margin,
                "terminal": q.terminal, "constraint_sampling": q.constraint_sampling,
                "warm_start": q.warm_start}

    def twin(self) -> QpWalkingMpc:
        """A controller with the same parameters and its own warm starts and caches."""
        return type(self)(self.params, self.qp_params, self.weights)

    def reset(self) -> None:
        """Forget the previous solution: the next cycle is solved cold."""
        self.fast.solver.reset()
        for backend in self._backends.values():
            backend.reset()

    def _backend(self, name: str):
        """The back end object ``name`` of the chain (built once)."""
        backend = self._backends.get(name)
        if backend is None:
            backend = self._backends[name] = make_backend(name, self.condensed, self.qp_params)
            if hasattr(backend, "configure_preview"):
                backend.configure_preview(self.weights, self._riccati)
            if self._layout is not None:
                self._size_workspace(backend, self._layout)
        return backend

    def _size_workspace(self, backend, layout: ReferenceLayout) -> None:
        workspace = getattr(backend, "workspace", None)
        if workspace is not None and self.condensed.constrained:
            rows = self._row_bound(layout)
            workspace.row_capacity = max(workspace.row_capacity or 0, rows)

    def initial_state(self, com_xy: np.ndarray) -> QpState:
        """The robot at rest with its CoM above ``com_xy`` [m] (as the preview controller)."""
        state = np.zeros((3, 2))
        state[0] = require_finite("com_xy", com_xy)
        return QpState(state, np.zeros(2))

    def polygon_table(self, reference: ZmpReference) -> PolygonTable:
        """Half-planes of the reference's polygons (cached for the last reference)."""
        return self._reference_layout(reference).table

    def check_reference(self, reference: ZmpReference) -> None:
        """Raise :class:`ParameterError` unless the reference suits this controller.

        The reference must be sampled with the controller's model (sampling period, CoM height,
        gravity). With constraints and an MPC period of several samples, the double support
        must last at least one MPC period: a jerk held for ``m T`` cannot carry the ZMP from
        one foot to the other in a shorter double support and keep it inside both feet.
        """
        mine, theirs = self.params, reference.params
        for name in ("sampling_period", "com_height", "gravity"):
            if not math.isclose(getattr(mine, name), getattr(theirs, name), rel_tol=1e-12):
                raise ParameterError(name, getattr(theirs, name),
                                     f"the reference was sampled with {name}={getattr(theirs, name)}"
                                     f" but the QP model has {getattr(mine, name)}")
        period = self.qp_params.period
        if (self.qp_params.constrained and self.cycle_samples > 1
                and reference.schedule.plan.step_count > 0
                and theirs.double_support_time < period - 1e-9):
            raise ParameterError(
                "double_support_time", theirs.double_support_time,
                f">= the QP period {period:g} s when the ZMP is constrained (a jerk held for "
                f"{period:g} s cannot move the ZMP from one foot to the other in a shorter double "
                "support and keep it inside the feet); lengthen the double support (for example "
                "0.1 s with 0.7 s single support, as in Herdt 2010), use a QP period equal to the "
                "sampling period, or constrained=False",
            )

    def _reference_layout(self, reference: ZmpReference) -> ReferenceLayout:
        """The layout of ``reference``, updated from the previous one where it changed."""
        if self._layout is None or self._layout.reference is not reference:
            self.check_reference(reference)
            self._layout = update_layout(self._layout, reference, self.sampler,
                                         self.prediction.fine_count)
            layout = self._layout
            self.fast.prepare(layout.starts - reference.first_sample, layout.table.edge_count)
            for backend in self._backends.values():
                self._size_workspace(backend, layout)
        return self._layout

    def _row_bound(self, layout: ReferenceLayout) -> int:
        """Upper bound on the constraining (finite) inequality rows of any cycle so far.

        The polygon rows (:func:`~mpcwalk.com.qp.layout.edge_row_bound`), plus the
        acceleration and terminal rows.
        """
        rows = layout.edge_rows
        if self.condensed.bounds_acceleration:
            rows += self.condensed.variable_count
        if self.condensed.terminal is TerminalCondition.CAPTURE_POINT:
            rows += layout.table.edge_count
        return rows

    def cycle_data(self, state: QpState, reference: ZmpReference) -> CycleData:
        """The data of the cycle at ``state.sample`` (reference held past its end)."""
        k, last = state.sample, reference.sample_count - 1
        row = k - reference.first_sample  # the reference may be a window of the walk
        layout = self._reference_layout(reference)
        table, starts, norm_sums = layout.table, layout.starts, layout.norm_sums
        mpc_samples = np.minimum(row + self._mpc_offsets, last)
        steps, coefficients = self.sampler.steps_and_coefficients(k, starts)
        count = len(steps)
        layout.capacity = capacity = max(layout.capacity, count)
        margin = self.qp_params.zmp_margin
        phase_index = table.phase_index
        final = len(phase_index) - 1
        phases = phase_index[np.minimum(row + steps, final)]
        edges = table.normals.shape[1]
        all_steps = np.full(capacity, self.prediction.fine_count)
        all_steps[:count] = steps
        normals = np.zeros((capacity, edges, 2))
        normals[:count] = table.normals[phases]
        offsets = np.full((capacity, edges), np.inf)
        limit = np.inf
        if self.sampler.bounds_acceleration:
            limit = max(self.qp_params.max_com_acceleration, float(np.abs(state.com_state[2]).max()))
            shrink = coefficients[:, None] * limit
            offsets[:count] = (table.offsets[phases] - margin) - shrink * norm_sums[phases]
        else:
            offsets[:count] = table.offsets[phases] - margin
        end_phase = phase_index[min(row + self.prediction.fine_count, final)]
        return CycleData(k, state.com_state, state.previous_jerk, reference.zmp[mpc_samples],
                         all_steps, normals, offsets, table.normals[end_phase],
                         table.offsets[end_phase] - margin, limit)

    def solve(self, state: QpState, reference: ZmpReference) -> QpSolution:
        """Solve the QP of one cycle (without advancing).

        The exact shortcut first (status ``'unconstrained'``: the unconstrained optimum
        satisfies every row, so it is the solution), then the fallback chain of
        :mod:`mpcwalk.com.qp.chain`. The first jerk's rollout is left in ``self.fast.buffers``.

        Raises:
            NoSolutionFound: If every link of the chain failed (``error.attempts`` lists them).
        """
        start = time.perf_counter()
        layout = self._layout
        if layout is None or layout.reference is not reference:
            layout = self._reference_layout(reference)
        fast, table = self.fast, layout.table
        com_state, previous = state.com_state, state.previous_jerk
        # Rows of a windowed reference start at reference.first_sample (online walking).
        smallest = fast.evaluate(state.sample - reference.first_sample, com_state, previous,
                                 reference.zmp, table, fast.starts_rows, layout.norm_sums)
        if fast.shortcut and smallest >= -fast.tolerance:
            for backend in self._backends.values():  # their warm start would be stale
                backend.reset()
            fast.solver.reset()
            return fast.unconstrained_solution(start)
        attempts: list[str] = []
        data = None
        for position, name in enumerate(self.route):
            if name == DAQP:
                solution = solve_daqp(fast, state.sample, table.normals, com_state, previous,
                                      self.qp_params.warm_start, attempts, start)
            else:
                data = data or self.cycle_data(state, reference)
                solution = solve_backend(self._backend(name), data, state.cycle, position > 0,
                                         attempts)
                if solution is not None:
                    fast.set_jerks(solution.jerks, com_state)
            if solution is not None:
                return solution
        first = next(a for a in attempts if a.startswith(self.route[0]))
        status = first.split(": ", 1)[1].split(" ", 1)[0]
        problem = self.condensed.build(data or self.cycle_data(state, reference))
        raise no_solution(attempts, status, state.cycle, problem)

    def cycle(self, state: QpState, reference: ZmpReference) -> CycleOutput:
        """One control cycle: solve, then apply the first jerk for ``m`` sampling periods.

        Returns:
            The state ``m`` samples later, the states and jerks of those samples and the
            diagnostics.

        Raises:
            NoSolutionFound: If the QP of this cycle has no solution, even on the fallbacks.
        """
        if not np.isfinite(state.com_state).all():
            require_finite("state.com_state", state.com_state)
        solution = self.solve(state, reference)
        jerk = solution.jerks[0]
        m = self.cycle_samples
        fine = self.fast.buffers.fine
        states = np.empty((m, 3, 2))
        states[0] = state.com_state
        states[1:] = fine[:-1]
        jerks = np.empty((m, 2))
        jerks[:] = jerk
        next_state = QpState(fine[-1].copy(), jerk.copy(), state.sample + m, state.cycle + 1)
        return CycleOutput(next_state, states, jerks, solution.cycle_time, solution.status,
                           solution.fell_back, solution.build_time, solution.solve_time,
                           solution.iterations, solution.attempts, solution.active_rows)

    def run(self, reference: ZmpReference, initial: QpState | None = None) -> WalkTrajectory:
        """The whole walk: cycles from rest above ``reference.zmp[0]`` to the last sample.

        ``trajectory.diagnostics`` holds ``cycle_times``, ``build_times``, ``solve_times``
        (arrays [s]), ``statuses``, ``iterations``, ``fallbacks`` (``count`` and ``cycles``) and
        the settings (``solver``, ``period``, ...).
        """
        self.reset()
        require_finite("reference.zmp", reference.zmp)
        return run_generator(self, reference, initial)


def compare_generators(reference: ZmpReference,
                       preview: PreviewController | QpParameters | None = None,
                       qp: QpWalkingMpc | QpParameters | None = None, *,
                       weights: PreviewWeights | None = None,
                       return_trajectories: bool = False):
    """Run preview control and the QP on the same reference and compare them.

    Args:
        reference: The ZMP reference (its parameters give the preview time and the model).
        preview: The preview controller; built from ``reference.params`` and ``weights`` if None.
            A :class:`QpParameters` here is taken as ``qp`` (``compare_generators(ref, qp_params)``).
        qp: The QP controller, or its settings (defaults if None).
        weights: Cost weights of the controllers built here (defaults if None).
        return_trajectories: Also return the two trajectories.

    Returns:
        ``{"preview": M, "qp": M, "com_max_difference": m, "zmp_max_difference": m}`` where each
        ``M`` has ``zmp_tracking_max`` [m], ``zmp_margin_min`` [m] (signed distance from the ZMP
        to its polygon's boundary, positive inside), ``cycle_time_median`` and
        ``cycle_time_p99`` [s]; differences are the largest absolute coordinate differences [m].
        With ``return_trajectories``: ``(metrics, [preview_trajectory, qp_trajectory])``.
        Preview control is run one :meth:`~mpcwalk.com.preview.PreviewController.step` per sample
        so that its cycles are timed like the QP's.
    """
    if isinstance(preview, QpParameters):
        preview, qp = None, preview
    params = reference.params
    weights = weights or PreviewWeights()
    if preview is None:
        preview = PreviewController(compute_gains(params.com_height, params.sampling_period,
                                                  params.preview_time, params.gravity, weights))
    if qp is None or isinstance(qp, QpParameters):
        qp = QpWalkingMpc(params, qp, weights)
    preview_trajectory = run_generator(PreviewStreaming(preview), reference)
    qp_trajectory = qp.run(reference)
    metrics = comparison_metrics(preview_trajectory, qp_trajectory, reference)
    return (metrics, [preview_trajectory, qp_trajectory]) if return_trajectories else metrics
