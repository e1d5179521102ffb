"""The unconstrained cycle as one affine map, and the slack of every row at its optimum.

In whitened variables the QP's Hessian is the identity (:mod:`mpcwalk.com.qp.problem`), so the
unconstrained minimiser of one axis is ``w* = -g`` with ``g`` affine in the cycle's inputs

.. math::

    q = (c, c', c'', u_{-1}, p_{ref}(k), p_{ref}(k + m), .., p_{ref}(k + N m)) \\in R^{N + 5}

(one column per axis). Everything the rows depend on is then affine in ``q`` too, and is
precomputed once per controller as one matrix per quantity (:class:`AffineCycle`): ``w*`` itself,
the ZMP at every fine step of the horizon, the CoM acceleration at the MPC samples, the capture
point at the end of the horizon, the jerks, and the cart-table state at the ``m`` samples of
the cycle (the rollout). A cycle evaluates the rows it constrains at ``w*`` and gets every row's
*slack* ``b_r = u_r - C_r w*`` (and ``C_r w* - l_r`` for two-sided rows).

**The exact shortcut.** When every slack is ``>= -tolerance``, ``w*`` satisfies every row and,
the Hessian being the identity, it *is* the solution of the QP (its KKT conditions hold with
zero multipliers): no solver is called. Otherwise the QP is solved in the deviation
``d = w - w*``: ``min 1/2 |d|^2`` s.t. ``C d <= b`` (and ``l - C w* <= C d``), whose data are
the slacks (:mod:`mpcwalk.com.qp.active_set`).

:func:`evaluate_numpy` is the reference implementation; :mod:`mpcwalk.com.qp.kernels` has the
same kernel compiled by numba (tested to agree to 1e-12).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .condensed import CondensedQp
from .constraints import PolygonTable
from .params import TerminalCondition
from .sampling import KeySampler

#: Largest number of constrained samples in one cycle handled by the preallocated buffers when
#: the sampler's own bound is not known yet (the buffers grow when needed).
INITIAL_STEPS = 64


@dataclass(frozen=True)
class AffineCycle:
    """Affine maps of ``q`` (``(N + 5, 2)``, one column per axis) for one controller.

    Attributes:
        variables: ``(N, N + 5)`` and ``variables_constant`` ``(N, 2)``: ``w* = M q + c``.
        zmp: ``(N m, N + 5)``, ``zmp_constant`` ``(N m, 2)``: ZMP at fine step ``j`` (row ``j - 1``)
            with ``w = w*``.
        acceleration: ``(N, N + 5)``, ``acceleration_constant`` ``(N, 2)``: CoM acceleration at the
            MPC samples ``i m``, ``i = 1 .. N``.
        capture: ``(N + 5,)``, ``capture_constant`` ``(2,)``: capture point ``c + c'/omega`` at
            the end of the horizon.
        jerks: ``(N, N + 5)``, ``jerks_constant`` ``(N, 2)``: the jerks of the horizon.
        zmp_input: ``(N m, N)``: ZMP at fine step ``j`` per unit of ``w`` (rows of the QP).
        acceleration_input: ``(N, N)``: acceleration at the MPC samples per unit of ``w``.
        capture_input: ``(N,)``: capture point per unit of ``w``.
        jerk_input: ``(N, N)``: jerks per unit of ``w`` (``T L^{-T}``).
        fine_from_state: ``(m, 3, 3)``: ``A_T^j`` for ``j = 1 .. m``.
        fine_from_jerk: ``(m, 3)``: the state at ``j`` per unit of the first jerk.
        grid: Constrained fine steps present in every cycle (sorted, 1-based).
        add_boundaries: Whether the last and first sample of every phase starting in the
            horizon are constrained too (key samples with ``m > 1``).
        bounds_acceleration: Whether ``|c''|`` is bounded at the MPC samples.
        capture_point: Whether the capture-point terminal rows are imposed.
        has_equalities: Whether the QP has equality rows (then the shortcut does not apply).
        constrained: Whether the QP has any row at all.
        samples_per_period: ``m``.
        period_count: ``N``.
        sampling_period: ``T`` [s].
        max_com_acceleration: ``a_max`` [m/s^2].
        margin: ZMP margin [m].
    """

    variables: np.ndarray
    variables_constant: np.ndarray
    zmp: np.ndarray
    zmp_constant: np.ndarray
    acceleration: np.ndarray
    acceleration_constant: np.ndarray
    capture: np.ndarray
    capture_constant: np.ndarray
    jerks: np.ndarray
    jerks_constant: np.ndarray
    zmp_input: np.ndarray
    acceleration_input: np.ndarray
    capture_input: np.ndarray
    jerk_input: np.ndarray
    fine_from_state: np.ndarray
    fine_from_jerk: np.ndarray
    grid: np.ndarray
    add_boundaries: bool
    bounds_acceleration: bool
    capture_point: bool
    has_equalities: bool
    constrained: bool
    samples_per_period: int
    period_count: int
    sampling_period: float
    max_com_acceleration: float
    margin: float

    @classmethod
    def build(cls, condensed: CondensedQp, sampler: KeySampler, margin: float) -> AffineCycle:
        """The maps of a controller's condensed QP and constraint sampler."""
        pred, cost, maps = condensed.pred, condensed.cost, condensed.maps
        n, m = pred.period_count, pred.samples_per_period
        from_state, from_previous, from_reference, constant = (
            np.asarray(t, dtype=float) for t in cost.gradient_terms())
        inputs = n + 5

        def stack(state, previous):  # the part of a map that does not go through w*
            out = np.zeros((len(state), inputs))
            out[:, :3], out[:, 3] = state, previous
            return out

        variables = -np.hstack([from_state, from_previous[:, None], from_reference])
        variables_constant = -constant
        zmp = stack(maps.zmp_state, maps.zmp_previous) + maps.zmp_input @ variables
        acceleration = (stack(maps.acceleration_state, maps.acceleration_previous)
                        + maps.acceleration_input @ variables)
        dcm = np.array([1.0, 1.0 / condensed.omega, 0.0])
        capture_input = dcm @ maps.end_input
        capture = stack((dcm @ maps.end_state)[None], [dcm @ maps.end_previous])[0] + (
            capture_input @ variables)
        jerks = stack(np.zeros((n, 3)), cost.previous_input) + cost.input_matrix @ variables
        arrays = {
            "variables": variables, "variables_constant": variables_constant,
            "zmp": zmp, "zmp_constant": maps.zmp_input @ variables_constant,
            "acceleration": acceleration,
            "acceleration_constant": maps.acceleration_input @ variables_constant,
            "capture": capture, "capture_constant": capture_input @ variables_constant,
            "jerks": jerks, "jerks_constant": cost.input_matrix @ variables_constant,
            "zmp_input": maps.zmp_input, "acceleration_input": maps.acceleration_input,
            "capture_input": capture_input, "jerk_input": cost.input_matrix,
            "fine_from_state": pred.state_from_state[:m],
            "fine_from_jerk": pred.state_from_input[:m, :, 0],
            "grid": sampler.grid.astype(np.int64),
        }
        arrays = {key: np.ascontiguousarray(value, dtype=arrays[key].dtype if key == "grid" else float)
                  for key, value in arrays.items()}
        for value in arrays.values():
            value.setflags(write=False)
        terminal = condensed.terminal
        return cls(**arrays, add_boundaries=sampler.adds_phase_boundaries,
                   bounds_acceleration=condensed.bounds_acceleration,
                   capture_point=terminal is TerminalCondition.CAPTURE_POINT,
                   has_equalities=terminal is TerminalCondition.STOP,
                   constrained=condensed.constrained, samples_per_period=m, period_count=n,
                   sampling_period=pred.model.sampling_period,
                   max_com_acceleration=sampler.max_com_acceleration, margin=margin)

    def step_capacity(self, sampler: KeySampler, starts: np.ndarray) -> int:
        """Most constrained samples of one cycle on a reference with phases at ``starts``."""
        return max(sampler.capacity(starts), len(self.grid), 1)


@dataclass
class CycleBuffers:
    """Arrays one cycle writes into, allocated once per controller (grown with the reference).

    Attributes:
        inputs: ``(N + 5, 2)`` ``q``.
        variables: ``(N, 2)`` ``w*`` (then the solution).
        jerks: ``(N, 2)`` the jerks.
        fine: ``(m, 3, 2)`` the state at the cycle's ``m`` samples after ``k``.
        steps: ``(S_max,)`` constrained fine steps of the cycle (the first ``count`` are used).
        phases: ``(S_max,)`` their phases.
        zmp: ``(S_max, 2)`` the ZMP there at ``w*``.
        slack: ``(S_max, E)`` slack of every ZMP row (``+inf`` for padding).
        acceleration_slack: ``(2, N, 2)`` slack of the upper and lower acceleration rows.
        capture_slack: ``(E,)`` slack of the capture-point rows.
        scalars: ``(3,)`` ``(constrained samples, acceleration limit [m/s^2], end phase)``.
    """

    inputs: np.ndarray
    variables: np.ndarray
    jerks: np.ndarray
    fine: np.ndarray
    steps: np.ndarray
    phases: np.ndarray
    zmp: np.ndarray
    slack: np.ndarray
    acceleration_slack: np.ndarray
    capture_slack: np.ndarray
    scalars: np.ndarray

    @classmethod
    def allocate(cls, affine: AffineCycle, steps: int, edges: int) -> CycleBuffers:
        """Buffers for ``steps`` constrained samples of ``edges`` rows each."""
        n, m = affine.period_count, affine.samples_per_period
        return cls(np.zeros((n + 5, 2)), np.zeros((n, 2)), np.zeros((n, 2)), np.zeros((m, 3, 2)),
                   np.zeros(steps, dtype=np.int64), np.zeros(steps, dtype=np.int64),
                   np.zeros((steps, 2)), np.zeros((steps, edges)), np.zeros((2, n, 2)),
                   np.zeros(edges), np.zeros(3))


def evaluate_numpy(affine: AffineCycle, sample: int, com_state: np.ndarray, previous_jerk: np.ndarray,
                   zmp_reference: np.ndarray, table: PolygonTable, starts: np.ndarray,
                   norm_sums: np.ndarray, out: CycleBuffers) -> float:
    """The unconstrained cycle at ``sample`` and its smallest slack (reference implementation).

    Args:
        affine: The controller's maps.
        sample: ``k``.
        com_state: ``(3, 2)`` state.
        previous_jerk: ``(2,)`` jerk of the previous period [m/s^3].
        zmp_reference: ``(K, 2)`` the whole reference (held past its end).
        table: The reference's half-planes.
        starts: ``(P,)`` first sample of every phase.
        norm_sums: ``(P, E)`` ``|n_x| + |n_y|`` of every row.
        out: Buffers written in place (see :class:`CycleBuffers`).

    Returns:
        The smallest slack of every row [m or m/s^2] (``+inf`` without rows).
    """
    n, m = affine.period_count, affine.samples_per_period
    last = len(zmp_reference) - 1
    q = out.inputs
    q[:3], q[3] = com_state, previous_jerk
    q[4:] = zmp_reference[np.minimum(sample + m * np.arange(n + 1), last)]
    out.variables[:] = affine.variables @ q + affine.variables_constant
    out.jerks[:] = affine.jerks @ q + affine.jerks_constant
    out.fine[:] = (np.einsum("jab,bd->jad", affine.fine_from_state, com_state)
                   + affine.fine_from_jerk[:, :, None] * out.jerks[0])
    if not affine.constrained:
        out.scalars[:] = (0, np.inf, 0)
        return np.inf
    steps = affine.grid
    if affine.add_boundaries:
        fine_count = n * m
        boundaries = starts[(starts > sample) & (starts <= sample + fine_count)] - sample
        ends = np.concatenate([boundaries - 1, boundaries])
        steps = np.union1d(steps, ends[(ends >= 1) & (ends <= fine_count)])
    count = len(steps)
    limit = np.inf
    coefficients = np.zeros(count)
    if affine.bounds_acceleration:
        limit = max(affine.max_com_acceleration, float(np.abs(com_state[2]).max()))
        gaps = np.diff(np.concatenate([[0], steps]))
        inside = np.where(gaps >= 2, gaps, 0)
        longest = np.maximum(inside, np.concatenate([inside[1:], [0]])) * affine.sampling_period
        coefficients = longest**2 / 8.0
    final = len(table.phase_index) - 1
    phases = table.phase_index[np.minimum(sample + steps, final)]
    zmp = affine.zmp[steps - 1] @ q + affine.zmp_constant[steps - 1]
    normals = table.normals[phases]
    shrink = (coefficients[:, None] * limit) * norm_sums[phases] if affine.bounds_acceleration else 0.0
    slack = table.offsets[phases] - affine.margin - shrink - np.einsum("sed,sd->se", normals, zmp)
    out.steps[:count], out.phases[:count], out.zmp[:count], out.slack[:count] = steps, phases, zmp, slack
    smallest = float(slack.min(initial=np.inf))
    if affine.bounds_acceleration:
        acceleration = affine.acceleration @ q + affine.acceleration_constant
        out.acceleration_slack[0] = limit - acceleration
        out.acceleration_slack[1] = acceleration + limit
        smallest = min(smallest, float(out.acceleration_slack.min()))
    end_phase = int(table.phase_index[min(sample + n * m, final)])
    if affine.capture_point:
        capture = affine.capture @ q + affine.capture_constant
        out.capture_slack[:] = (table.offsets[end_phase] - affine.margin
                                - table.normals[end_phase] @ capture)
        smallest = min(smallest, float(out.capture_slack.min()))
    out.scalars[:] = (count, limit, end_phase)
    return smallest
