"""The walker's default cycle before DAQP in one compiled call, on preallocated arrays.

The default path (compiled builder, DAQP, the default key samples) describes, assembles and
starts the working set of a cycle with the same compiled kernels as the per-stage path
(:func:`~mpcwalk.com.velocity.reference_kernels.references`,
:func:`~mpcwalk.com.velocity.cycle_kernels.describe`,
:func:`~mpcwalk.com.velocity.kernels.assemble`, :func:`~mpcwalk.com.velocity.working_set.start`),
called in that order by :func:`prepare`, one crossing into compiled code instead of four:

- the constants (prediction, weights, window matrices) and every buffer of a cycle (references,
  ZMP rows, centres, the QP, the working subset) live in a :class:`Workspace` (a numba
  structref: passing it costs one argument, not sixty), one per number of footstep variables,
  made with the walker, sized once for the most rows a cycle can have;
- no :class:`~mpcwalk.com.velocity.problem.VelocityCycle` nor
  :class:`~mpcwalk.com.qp.condensed.QpProblem` is made: DAQP reads the working subset's rows in
  place, and the QP is wrapped only when the working set fails and DAQP is run on all its rows.

The per-stage path (``walker.fused = False``; also the finer key samples, the other back ends
and :meth:`~mpcwalk.com.velocity.walker.VelocityWalker.describe`) stays the reference: a test
checks that the fused call gives its QP bit for bit on every cycle of several walks, and the
same walks. The arrays are overwritten by the next cycle: what outlives it is copied (the
solution, the centres recorded), and a stop probe (:mod:`~mpcwalk.com.velocity.fallback`) runs on
a workspace of its own.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from numba import njit, types
from numba.experimental import structref

from ...errors import MpcwalkError
from ...steps.footsteps import Side
from ..qp.condensed import QpProblem
from .cycle_kernels import describe, key_capacity
from .horizon_kernels import BLEND_ROWS, plan_arrays
from .kernels import assemble
from .kinematic import kinematic_rows
from .reference_kernels import references
from .solvers import VelocitySolution, working_solution
from .working_set import Buffers, grow, start

_F1, _F2, _F3 = types.float64[::1], types.float64[:, ::1], types.float64[:, :, ::1]
_I1, _B2, _I32 = types.int64[::1], types.boolean[:, ::1], types.int32[::1]
#: Fields of a :class:`Workspace`: constants, then buffers.
FIELDS = (
    ("m", types.int64), ("n", types.int64), ("period", types.float64), ("key_period", types.float64),
    ("lengths", _I1), ("grid", _I1), ("bounds", types.boolean), ("max_acceleration", types.float64),
    ("margin", types.float64), ("tolerance", types.float64),
    ("walk_alpha", types.float64), ("walk_beta", types.float64), ("stop_alpha", types.float64),
    ("stop_beta", types.float64), ("rest_weight", types.float64), ("jerk_hessian", _F2),
    ("stop_hessian", _F2), ("zmp_input", _F2), ("zmp_state", _F2), ("velocity_input", _F2),
    ("velocity_state", _F2), ("mean_inputs", _F3), ("mean_states", _F3), ("mean_scales", _F1),
    ("in_horizon", _B2), ("forwards", _F1), ("laterals", _F1), ("none_inputs", _F3),
    ("none_states", _F3), ("none_scales", _F1), ("none_in_horizon", _B2), ("none_references", _F3),
    ("none_headings", _F2), ("position_input", _F2), ("position_state", _F2),
    ("zmp_from_input", _F2), ("zmp_from_state", _F2), ("acceleration_input", _F2),
    ("acceleration_state", _F2), ("capture_input", _F1), ("capture_state", _F1), ("no_rest", _F1),
    ("means", _F3), ("known", _F3), ("headings", _F2), ("instant", _F2), ("current", _F2),
    ("key_buffer", _I1), ("coefficient_buffer", _F1), ("out_steps", _I1), ("out_normals", _F2),
    ("out_offsets", _F1), ("out_weights", _F2), ("centre_constant", _F2), ("centre_weights", _F2),
    ("rest_weights", _F1), ("rest_position", _F1), ("capture_normals", _F2), ("capture_offsets", _F1),
    ("hessian", _F2), ("gradient", _F1), ("rows", _F2), ("lower", _F1), ("upper", _F1),
    ("keys", _I1), ("factor", _F2), ("z0", _F1), ("values", _F1), ("member", _I32),
    ("working", _I1), ("sense", _I32), ("sub_rows", _F2), ("sub_lower", _F1), ("sub_upper", _F1),
    ("z", _F1), ("found_keys", _I1), ("found_signs", _F1), ("residuals", _F1),
)


@structref.register
class WorkspaceType(types.StructRef):
    """The numba type of a :class:`Workspace`."""

    def preprocess_fields(self, fields):
        """Plain field types (no literals)."""
        return tuple((name, types.unliteral(kind)) for name, kind in fields)


class Workspace(structref.StructRefProxy):
    """Constants and buffers of the fused cycle (fields :data:`FIELDS`), read by compiled code."""


structref.define_boxing(WorkspaceType, Workspace)
_WORKSPACE = WorkspaceType(list(FIELDS))


@njit(cache=True, nogil=True)
def new_workspace(m, n, period, key_period, lengths, grid, bounds, max_acceleration, margin, tolerance,
                  walk_alpha, walk_beta, stop_alpha, stop_beta, rest_weight, jerk_hessian, stop_hessian,
                  zmp_input, zmp_state, velocity_input, velocity_state, mean_inputs, mean_states,
                  mean_scales, in_horizon, forwards, laterals, none_inputs, none_states, none_scales,
                  none_in_horizon, none_references, none_headings, position_input, position_state,
                  zmp_from_input, zmp_from_state, acceleration_input, acceleration_state, capture_input,
                  capture_state, no_rest, means, known, headings, instant, current, key_buffer,
                  coefficient_buffer, out_steps, out_normals, out_offsets, out_weights, centre_constant,
                  centre_weights, rest_weights, rest_position, capture_normals, capture_offsets,
                  hessian, gradient, rows, lower, upper, keys, factor, z0, values, member, working,
                  sense, sub_rows, sub_lower, sub_upper, z, found_keys, found_signs,
                  residuals):  # pragma: no cover
    """A :class:`Workspace` of every field, in the order of :data:`FIELDS`."""
    work = structref.new(_WORKSPACE)
    work.m, work.n, work.period = m, n, period
    work.key_period, work.lengths, work.grid = key_period, lengths, grid
    work.bounds, work.max_acceleration, work.margin = bounds, max_acceleration, margin
    work.tolerance, work.walk_alpha, work.walk_beta = tolerance, walk_alpha, walk_beta
    work.stop_alpha, work.stop_beta, work.rest_weight = stop_alpha, stop_beta, rest_weight
    work.jerk_hessian, work.stop_hessian, work.zmp_input = jerk_hessian, stop_hessian, zmp_input
    work.zmp_state, work.velocity_input, work.velocity_state = zmp_state, velocity_input, velocity_state
    work.mean_inputs, work.mean_states, work.mean_scales = mean_inputs, mean_states, mean_scales
    work.in_horizon, work.forwards, work.laterals = in_horizon, forwards, laterals
    work.none_inputs, work.none_states, work.none_scales = none_inputs, none_states, none_scales
    work.none_in_horizon, work.none_references = none_in_horizon, none_references
    work.none_headings, work.position_input = none_headings, position_input
    work.position_state, work.zmp_from_input = position_state, zmp_from_input
    work.zmp_from_state, work.acceleration_input = zmp_from_state, acceleration_input
    work.acceleration_state, work.capture_input = acceleration_state, capture_input
    work.capture_state, work.no_rest, work.means = capture_state, no_rest, means
    work.known, work.headings, work.instant = known, headings, instant
    work.current, work.key_buffer, work.coefficient_buffer = current, key_buffer, coefficient_buffer
    work.out_steps, work.out_normals, work.out_offsets = out_steps, out_normals, out_offsets
    work.out_weights, work.centre_constant, work.centre_weights = out_weights, centre_constant, centre_weights
    work.rest_weights, work.rest_position, work.capture_normals = rest_weights, rest_position, capture_normals
    work.capture_offsets, work.hessian, work.gradient = capture_offsets, hessian, gradient
    work.rows, work.lower, work.upper = rows, lower, upper
    work.keys, work.factor, work.z0 = keys, factor, z0
    work.values, work.member, work.working = values, member, working
    work.sense, work.sub_rows, work.sub_lower = sense, sub_rows, sub_lower
    work.sub_upper, work.z, work.found_keys = sub_upper, z, found_keys
    work.found_signs, work.residuals = found_signs, residuals
    return work


@njit(cache=True, nogil=True)
def prepare(ws, sample, com_state, heading, rate, origin, ramp_start, ramp_samples,  # pragma: no cover
            from_x, from_y, command_x, command_y, past_positions, past_references, past_headings,
            count, offset, walking, double, single, start_sample, final, base, feet, yaws,
            positions, slots, half_length, half_width, hull_normals, hull_offsets, hull_first,
            hull_size, final_hull, double_hulls, standing_centre, kinematic_normals,
            kinematic_offsets, kinematic_slot, kinematic_previous, previous_keys, previous_signs):
    """References, ZMP rows, QP and first working subset of one cycle, into ``ws``.

    Returns:
        ``(ZMP rows, capture rows, acceleration bound, rows, subset size)``; a size of -1: the
        Hessian is not positive definite.
    """
    m, n = ws.m, ws.n
    stopping = not walking
    references(sample, m, n, ws.lengths, com_state[0], heading, rate, origin, ws.period,
               ramp_start, ramp_samples, from_x, from_y, command_x, command_y, past_positions,
               past_references, past_headings, count, offset, walking, ws.means, ws.known,
               ws.headings, ws.instant, ws.current)
    zmp, captured, limit = describe(
        sample, m, n, ws.key_period, ws.grid, ws.bounds, ws.max_acceleration, ws.margin, stopping,
        com_state, double, single, start_sample, final, base, feet, yaws, positions, slots,
        half_length, half_width, hull_normals, hull_offsets, hull_first, hull_size, final_hull,
        double_hulls, standing_centre, ws.key_buffer, ws.coefficient_buffer, ws.out_steps,
        ws.out_normals, ws.out_offsets, ws.out_weights, ws.centre_constant, ws.centre_weights,
        ws.rest_weights, ws.rest_position, ws.capture_normals, ws.capture_offsets)
    total = zmp + 2 * n + kinematic_offsets.shape[0] + captured
    rows, lower, upper = ws.rows[:total], ws.lower[:total], ws.upper[:total]
    steps, normals = ws.out_steps[:zmp], ws.out_normals[:zmp]
    if stopping:
        assemble(ws.stop_hessian, ws.stop_alpha, ws.stop_beta, ws.zmp_input, ws.zmp_state,
                 ws.velocity_input, ws.velocity_state, com_state, ws.centre_constant[m:],
                 ws.centre_weights[m:], ws.instant, ws.none_inputs, ws.none_states,
                 ws.none_scales, ws.none_in_horizon, ws.none_scales, ws.none_scales,
                 ws.none_references, ws.none_references, ws.none_headings, ws.rest_weight,
                 ws.rest_weights, ws.rest_position, ws.position_input, ws.position_state, steps,
                 normals, ws.zmp_from_input, ws.zmp_from_state, ws.out_weights[:zmp],
                 ws.out_offsets[:zmp], ws.acceleration_input, ws.acceleration_state, limit,
                 kinematic_normals, kinematic_offsets, kinematic_slot, kinematic_previous,
                 ws.capture_input, ws.capture_state, ws.capture_normals[:captured],
                 ws.capture_offsets[:captured], ws.hessian, ws.gradient, rows, lower, upper)
    else:
        assemble(ws.jerk_hessian, ws.walk_alpha, ws.walk_beta, ws.zmp_input, ws.zmp_state,
                 ws.velocity_input, ws.velocity_state, com_state, ws.centre_constant[m:],
                 ws.centre_weights[m:], ws.instant, ws.mean_inputs, ws.mean_states,
                 ws.mean_scales, ws.in_horizon, ws.forwards, ws.laterals, ws.means, ws.known,
                 ws.headings, 0.0, ws.no_rest, ws.no_rest[:2], ws.position_input,
                 ws.position_state, steps, normals, ws.zmp_from_input, ws.zmp_from_state,
                 ws.out_weights[:zmp], ws.out_offsets[:zmp], ws.acceleration_input,
                 ws.acceleration_state, limit, kinematic_normals, kinematic_offsets,
                 kinematic_slot, kinematic_previous, ws.capture_input, ws.capture_state,
                 ws.capture_normals[:captured], ws.capture_offsets[:captured], ws.hessian,
                 ws.gradient, rows, lower, upper)
    size = start(ws.hessian, ws.gradient, rows, lower, upper, ws.tolerance, previous_keys,
                 previous_signs, ws.keys, ws.factor, ws.z0, ws.values, ws.member, ws.working,
                 ws.sense, ws.sub_rows, ws.sub_lower, ws.sub_upper, sample, steps, normals, m, n)
    return zmp, captured, limit, total, size


@njit(cache=True, nogil=True)
def regrow(ws, x, lam, size, total, check_tolerance):  # pragma: no cover - compiled
    """:func:`~mpcwalk.com.velocity.working_set.grow` on the workspace's rows and subset."""
    return grow(x, lam, size, ws.rows[:total], ws.lower[:total], ws.upper[:total], ws.tolerance,
                check_tolerance, ws.keys, ws.factor, ws.z0, ws.values, ws.member, ws.working,
                ws.sense, ws.sub_rows, ws.sub_lower, ws.sub_upper, ws.z, ws.residuals,
                ws.found_keys, ws.found_signs)


def _contiguous(array: np.ndarray, dtype: Any = float) -> np.ndarray:
    return np.ascontiguousarray(array, dtype=dtype)


class FusedCycle:
    """The workspaces of one walker (one per number of footstep variables), made on first use.

    Args:
        walker: The :class:`~mpcwalk.com.velocity.walker.VelocityWalker` (its prediction,
            builder, sampler, settings and region are read).
    """

    def __init__(self, walker: Any):
        builder, pred, qp, sampler = walker.builder, walker.pred, walker.qp, walker.sampler
        windows = len(walker.windows)
        lengths = np.array([window // walker.m for window, _, _ in walker.windows], dtype=np.int64)
        inputs, states, scales, in_horizon, forwards, laterals = builder.mean_stack
        self.constants = (
            walker.m, walker.n, float(walker.params.sampling_period), float(sampler.sampling_period),
            lengths, _contiguous(sampler.fixed_steps(), np.int64), bool(sampler.bounds_acceleration),
            float(qp.max_com_acceleration), float(qp.zmp_margin), float(walker.working.tolerance),
            float(qp.velocity_weight), float(qp.zmp_centering_weight), float(builder.stop_weight),
            float(builder.stop_centering), float(qp.stop_position_weight),
            *[_contiguous(a) for a in (builder.jerk_hessian, builder.stop_hessian, builder.zmp_input,
                                       builder.zmp_state, builder.velocity_input,
                                       builder.velocity_state, inputs, states, scales)],
            _contiguous(in_horizon, bool), _contiguous(forwards), _contiguous(laterals),
            np.zeros((0, 1, 1)), np.zeros((0, 1, 3)), np.zeros(0), np.zeros((0, 1), dtype=np.bool_),
            np.zeros((0, 1, 2)), np.zeros((0, 1)),
            *[_contiguous(a) for a in (builder.position_input, builder.position_state,
                                       pred.zmp_from_input, pred.zmp_from_state,
                                       builder.acceleration_input, builder.acceleration_state,
                                       builder.capture_input, builder.capture_state,
                                       builder.no_rest)])
        self.walker_shape = (walker.m, walker.n, windows)
        self.capacity = (key_capacity(walker.sampler, walker.double, walker.single),
                         len(walker.region.halfplanes(Side.LEFT)[1]))
        self._sets: dict[int, tuple[Workspace, dict, Buffers]] = {}
        self.last_plan = None  # the last cycle's plan, kept while its feet and timing stay
        self.probe = self._sibling()  # the stop probe's: arrays of its own
        for fused in (self, self.probe):  # every number of variables a horizon can hold
            for footsteps in range(walker.m * walker.n // (walker.double + walker.single) + 2):
                fused.workspace(footsteps)

    def _sibling(self) -> FusedCycle:
        """The same constants, arrays of its own."""
        other = FusedCycle.__new__(FusedCycle)
        other.constants, other.walker_shape, other.capacity = self.constants, self.walker_shape, self.capacity
        other._sets, other.probe, other.last_plan = {}, None, None
        return other

    def workspace(self, footsteps: int) -> tuple[Workspace, dict, Buffers]:
        """``(workspace, its buffers by field name, the working set's buffers)`` for ``footsteps``."""
        held = self._sets.get(footsteps)
        if held is None:
            held = self._sets[footsteps] = self._make(footsteps)
        return held

    def _make(self, footsteps: int) -> tuple[Workspace, dict, Buffers]:
        m, n, windows = self.walker_shape
        keys, kinematic = self.capacity
        zmp = BLEND_ROWS * keys  # a blend of two turned soles, a two-sole hull: at most 8 rows
        total = zmp + 2 * n + footsteps * kinematic + BLEND_ROWS  # acceleration, kinematic, capture
        size = 2 * n + 2 * footsteps
        working = Buffers(size, total)
        arrays = {
            "means": np.empty((windows, n, 2)), "known": np.empty((windows, n, 2)),
            "headings": np.empty((windows, n)), "instant": np.empty((n, 2)), "current": np.empty((m, 2)),
            "key_buffer": np.empty(keys, dtype=np.int64), "coefficient_buffer": np.empty(keys),
            "out_steps": np.empty(zmp, dtype=np.int64), "out_normals": np.empty((zmp, 2)),
            "out_offsets": np.empty(zmp), "out_weights": np.zeros((zmp, footsteps)),
            "centre_constant": np.empty((m + n, 2)), "centre_weights": np.empty((m + n, footsteps)),
            "rest_weights": np.empty(n), "rest_position": np.empty(2),
            "capture_normals": np.empty((BLEND_ROWS, 2)), "capture_offsets": np.empty(BLEND_ROWS),
            "hessian": np.empty((size, size)), "gradient": np.empty(size),
            "rows": np.empty((total, size)), "lower": np.empty(total), "upper": np.empty(total),
        }
        arrays.update({name: getattr(working, name) for name in (
            "keys", "factor", "z0", "values", "member", "working", "sense", "sub_rows",
            "sub_lower", "sub_upper", "z", "found_keys", "found_signs", "residuals")})
        for array in arrays.values():  # the pages touched now, not in a cycle
            array.fill(0)
        names = [name for name, _ in FIELDS]
        values = [*self.constants, *[arrays[name] for name in names[len(self.constants):]]]
        return new_workspace(*values), arrays, working

    def run(self, walker: Any) -> tuple:
        """Prepare the walker's current cycle (:func:`prepare`).

        Returns:
            ``(plan, (workspace, arrays, working), (ZMP rows, capture rows, bound, rows, subset
            size))``; the plan keeps the centres (views of the arrays: copy what outlives the
            cycle). A plan with the same feet (the same objects) and timing as the last one is
            that one, so that its arrays and kinematic rows are not looked up again.
        """
        plan, last = walker.horizon(), self.last_plan
        if (last is not None and last.first == plan.first and last.timing == plan.timing
                and len(last.feet) == len(plan.feet) and all(a is b for a, b in zip(last.feet, plan.feet))):
            plan = last  # the same feet: its arrays and kinematic rows are kept on it
        else:
            self.last_plan = plan
            plan.__dict__["_kinematic"] = kinematic_rows(plan, walker.region, plan.polygon_cache)
        walking = walker._walking(plan)
        heading = walker._heading_reference()
        sample, history, command = walker.sample, walker.history, walker.command
        kinematic = plan.__dict__["_kinematic"]
        work, arrays, working = self.workspace(plan.slot_count)
        from_x, from_y = heading.ramp_from
        data = plan_arrays(plan, sample)
        if data["max_rows"] > BLEND_ROWS:  # compiled code does not check bounds: never write past
            raise MpcwalkError(f"a support polygon of {data['max_rows']} rows; the fused velocity "
                               f"cycle is sized for at most {BLEND_ROWS} (two rectangular soles)")
        counts = prepare(
            work, sample, walker.com_state, float(heading.heading), float(heading.rate),
            int(heading.origin), int(heading.ramp_start), int(heading.ramp_samples), float(from_x),
            float(from_y), float(command.vx), float(command.vy), history.positions,
            history.references, history.headings, int(history.count), int(history.offset),
            walking, *data["plan"], *kinematic, walker.working.active_keys,
            walker.working.active_signs)
        m, n = walker.m, walker.n
        constant, weights = arrays["centre_constant"], arrays["centre_weights"]
        plan.cycle_centres(sample, m, n, evaluate=lambda: (constant, weights))
        walker._current_reference = arrays["current"]
        return plan, (work, arrays, working), counts

    def solve(self, walker: Any) -> tuple[Any, int, VelocitySolution]:
        """``(plan, footstep variables, solution)`` of the walker's current cycle.

        The working-set loop of :meth:`~mpcwalk.com.velocity.working_set.WorkingSet.finish`
        from the prepared subset, then as
        :func:`~mpcwalk.com.velocity.solvers.solve_daqp_working`: DAQP on all the rows if it
        fails (the QP wrapped then), :class:`~mpcwalk.errors.NoSolutionFound` if that fails too.
        """
        import daqp

        begin = time.perf_counter()
        plan, (work, arrays, working), (_, _, _, total, size) = self.run(walker)
        prepared = time.perf_counter()
        qp = walker.qp
        tolerance = qp.residual_tolerance
        result = walker.working.finish(
            working, size, arrays["rows"][:total], arrays["lower"][:total], arrays["upper"][:total],
            tolerance, daqp.solve, lambda x, lam, size: regrow(work, x, lam, size, total, tolerance))
        solution = working_solution(result, total, lambda: whole_problem(arrays, total), qp,
                                    walker.cycle_count, prepared - begin, prepared)
        return plan, plan.slot_count, solution


def whole_problem(arrays: dict, total: int) -> QpProblem:
    """The QP of the cycle just prepared, for DAQP on all its rows (copies: an error keeps it)."""
    size = len(arrays["gradient"])
    return QpProblem(arrays["hessian"].copy(), arrays["gradient"].copy(), np.zeros((0, size)),
                     np.zeros(0), arrays["rows"][:total].copy(), arrays["lower"][:total].copy(),
                     arrays["upper"][:total].copy())
