"""What the QP controller derives from a reference once, updated only where the reference changed.

A controller reads a new reference object after every change of the footsteps (and, with an
online walker, whenever a phase is over and dropped from the window). Rebuilding the
half-planes of every phase and the bound on the constraining rows over the whole reference
would cost as much as the walk is long. :func:`update_layout` instead

- reuses the half-planes of every phase the previous reference already had (phases are
  immutable and a :class:`~mpcwalk.steps.rolling.RollingReference` keeps the same objects),
  computing them only for the new phases (:attr:`ReferenceLayout.rebuilt_phases`);
- evaluates the row bound only for the cycles whose horizon sees a new phase
  (:attr:`ReferenceLayout.bound_cycles`), the bound of the others being already known;
- keeps the polygon row count ``E`` and the constraint-sample capacity from growing smaller,
  so that the QP keeps its dimensions from one reference to the next.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...steps.reference import ZmpReference
from .constraints import PolygonTable, phase_halfplanes
from .sampling import KeySampler


@dataclass
class ReferenceLayout:
    """What a controller derives once from a reference and reuses at every cycle.

    Attributes:
        reference: The reference it was derived from (compared by identity).
        table: Half-planes of every phase's support polygon.
        starts: ``(P,)`` first sample (walk index) of every phase.
        norm_sums: ``(P, E)`` ``|n_x| + |n_y|`` of every phase's rows, for the interpolation shrink.
        capacity: Constraint samples of the longest cycle so far; grows, never shrinks, so that
            the QP keeps its dimensions.
        planes: Half-planes by phase identity, ``id(phase) -> (phase, normals, offsets)``.
        rebuilt_phases: Phases whose half-planes were computed for this reference.
        bound_cycles: Cycles the row bound was evaluated for, for this reference.
        edge_rows: Bound on the ZMP rows (finite polygon edges) of any cycle so far.
    """

    reference: ZmpReference
    table: PolygonTable
    starts: np.ndarray
    norm_sums: np.ndarray
    capacity: int
    planes: dict[int, tuple]
    rebuilt_phases: int = 0
    bound_cycles: int = 0
    edge_rows: int = 0


def update_layout(previous: ReferenceLayout | None, reference: ZmpReference, sampler: KeySampler,
                  fine_count: int) -> ReferenceLayout:
    """The layout of ``reference``, reusing what ``previous`` computed for the same phases.

    Args:
        previous: The layout of the previous reference, or None.
        reference: The new reference.
        sampler: The controller's key sampler (constraint steps of a cycle).
        fine_count: Samples in the horizon, ``N m``.

    Raises:
        NoSolutionFound: With status ``DEGENERATE_POLYGON`` for a degenerate new polygon.
    """
    known = previous.planes if previous is not None else {}
    phases = reference.schedule.phases
    planes: dict[int, tuple] = {}
    rebuilt, changed_from = 0, None
    for index, phase in enumerate(phases):
        entry = known.get(id(phase))
        if entry is None or entry[0] is not phase:
            entry = (phase, *phase_halfplanes(phase.polygon, index))
            rebuilt += 1
            if changed_from is None:
                changed_from = phase.start_sample
        planes[id(phase)] = entry
    needed = max(len(entry[2]) for entry in planes.values())
    edge_count = max(needed, previous.table.edge_count if previous is not None else 0)
    table = PolygonTable.from_planes([planes[id(phase)][1:] for phase in phases],
                                     reference.phase_index, edge_count,
                                     [phase.polygon for phase in phases])
    starts = np.array([phase.start_sample for phase in phases])
    norm_sums = np.abs(table.normals).sum(axis=2)
    capacity = sampler.capacity(starts)
    edge_rows, cycles = 0, 0
    if previous is not None:
        capacity = max(capacity, previous.capacity)
        edge_rows = previous.edge_rows
    if changed_from is not None:
        first_cycle = max(0, changed_from - fine_count - reference.first_sample)
        rows, cycles = edge_row_bound(table, starts - reference.first_sample, sampler, fine_count,
                                      first_cycle)
        edge_rows = max(edge_rows, rows)
    return ReferenceLayout(reference, table, starts, norm_sums, capacity, planes, rebuilt, cycles,
                           edge_rows)


def edge_row_bound(table: PolygonTable, starts: np.ndarray, sampler: KeySampler, fine_count: int,
                   first_cycle: int = 0) -> tuple[int, int]:
    """Upper bound on the finite polygon rows of the cycles at rows ``first_cycle ..`` of a table.

    A cycle at ``k`` constrains the polygon edges of ``k + j`` for ``j`` in the sampler's fixed
    steps, plus the last and first samples of the phases starting in ``(k, k + N m]``
    (:meth:`KeySampler.steps`); the bound counts both sets for every ``k``.

    Args:
        table: The half-planes, rows indexed like the reference's samples.
        starts: ``(P,)`` first row of every phase.
        sampler: The key sampler.
        fine_count: ``N m``.
        first_cycle: First cycle row evaluated.

    Returns:
        ``(bound, cycles evaluated)``.
    """
    edges = np.isfinite(table.offsets).sum(axis=1)[table.phase_index]  # (K,) per sample
    count = len(edges)
    keyed = sampler.bounds_acceleration
    fixed = sampler.fixed_steps() if keyed else sampler.steps(0, np.zeros(0, dtype=int))
    samples = np.arange(min(first_cycle, count), count)
    total = edges[np.minimum(samples[:, None] + fixed[None, :], count - 1)].sum(axis=1)
    if keyed:
        boundary = np.zeros(count + fine_count + 1, dtype=np.int64)
        inside = starts[(starts > 0) & (starts < count)]
        boundary[inside] = edges[inside - 1] + edges[inside]
        cumulative = np.concatenate([[0], np.cumsum(boundary)])
        total = total + cumulative[samples + fine_count + 1] - cumulative[samples + 1]
    return int(total.max(initial=0)), len(samples)
