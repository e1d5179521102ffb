"""The data of one velocity cycle in one compiled call: key samples, ZMP rows, centres, rest.

:func:`~mpcwalk.com.velocity.problem.describe_cycle` with ``compiled=False`` is the reference
(kept, and tested to agree to 1e-12 on every cycle of several walks): it asks the plan's
:class:`~mpcwalk.com.velocity.horizon.Timing` for the phase starts, the
:class:`~mpcwalk.com.qp.sampling.KeySampler` for the key samples and their interpolation
coefficients, the plan for the ZMP rows, centres and rest samples, each a few numpy calls.
:func:`describe` does all of it from the plan's arrays
(:func:`~mpcwalk.com.velocity.horizon_kernels.plan_arrays`) in one call:

1. the phase starts in ``(k, k + N m]`` (:meth:`Timing.phase_starts`);
2. the key samples (:meth:`KeySampler.steps`): the fixed grid (MPC samples and inner points)
   and the last and first sample of every phase, sorted without repeats, and their
   coefficients ``dt^2 / 8`` of the longer of their two gaps with samples inside
   (:meth:`KeySampler.margin_coefficients`);
3. the acceleration bound ``max(a_max, |c''_now|)``, the ZMP rows at the key samples
   (:func:`~mpcwalk.com.velocity.horizon_kernels.zmp_rows`), the centring references of the
   first period's samples and of the MPC samples
   (:func:`~mpcwalk.com.velocity.horizon_kernels.centres`);
4. when stopping, the rest weights and position
   (:func:`~mpcwalk.com.velocity.problem.rest_samples`) and, if the robot is to stand at the
   horizon's end, the capture rows: that sample's hull (the standing or the final one), less
   the margin.

No cache is needed: a new phase pattern (the key sampler's cache misses of a walk's first
cycles) costs what any other does.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..qp.kernels import rollout_fine
from ..qp.params import ConstraintSampling
from ..qp.sampling import KeySampler
from .horizon import HorizonPlan
from .horizon_kernels import centres, phase_of, plan_arrays, zmp_rows


@njit(cache=True, nogil=True)
def key_steps(sample, fine, double, single, start, final, grid, period, bounds, out_steps,
              out_coefficients):  # pragma: no cover - compiled
    """Key steps ``j`` (1-based, sorted) and their coefficients [s^2]; returns their number.

    ``start < 0``: standing (no phase boundary); ``final < 0``: no final step; ``bounds``:
    whether the acceleration is bounded (else the grid alone, coefficients zero: ``m = 1``).
    """
    marked = np.zeros(fine + 1, dtype=np.bool_)
    for j in range(grid.shape[0]):
        marked[grid[j]] = True
    if bounds and start >= 0:
        step = double + single
        index = max(0, (sample - start) // step - 1)
        while True:
            ds = start + index * step
            if ds > sample + fine:
                break
            for boundary in (ds, ds + double):
                if sample < boundary <= sample + fine:
                    relative = boundary - sample
                    marked[relative] = True
                    if relative - 1 >= 1:
                        marked[relative - 1] = True
            if final >= 0 and index >= final:
                break
            index += 1
    count = 0
    for j in range(1, fine + 1):
        if marked[j]:
            out_steps[count] = j
            count += 1
    previous = 0
    for key in range(count):  # the gap to the previous key sample, with samples inside
        gap = out_steps[key] - previous
        previous = out_steps[key]
        out_coefficients[key] = gap if gap >= 2 else 0
    if not bounds:
        out_coefficients[:count] = 0.0
        return count
    for key in range(count):  # the longer of its two gaps (the next one not yet overwritten)
        right = out_coefficients[key + 1] if key + 1 < count else 0.0
        longest = max(out_coefficients[key], right) * period
        out_coefficients[key] = longest ** 2 / 8.0
    return count


@njit(cache=True, nogil=True)
def describe(sample, m, n, period, grid, bounds, max_acceleration, margin,  # pragma: no cover
             stopping, com_state, double, single, start, final, base, count, yaws, positions,
             slots, half_length, half_width, hull_normals, hull_offsets, hull_first, hull_size, final_hull,
             double_hulls, standing_centre, key_buffer, coefficient_buffer, out_steps,
             out_normals, out_offsets, out_weights, centre_constant, centre_weights, rest_weights,
             rest_position, capture_normals, capture_offsets):
    """Fill one cycle's arrays (module docstring); returns ``(ZMP rows, capture rows, limit)``."""
    fine = m * n
    keys = key_steps(sample, fine, double, single, start, final, grid, period, bounds,
                     key_buffer, coefficient_buffer)
    limit = max_acceleration
    for a in range(2):
        limit = max(limit, abs(com_state[2, a]))
    rows = zmp_rows(sample, key_buffer[:keys], coefficient_buffer[:keys], limit, margin, double,
                    single, start, final, base, count, yaws, positions, slots, half_length,
                    half_width, hull_normals, hull_offsets, hull_first, hull_size, 0, final_hull,
                    double_hulls, out_steps, out_normals, out_offsets, out_weights)
    samples = np.empty(m + n, dtype=np.int64)
    for s in range(m):
        samples[s] = sample + s
    for i in range(n):
        samples[m + i] = sample + m * (i + 1)
    centres(samples, double, single, start, final, base, count, positions, slots,
            standing_centre, centre_constant, centre_weights)
    for i in range(n):
        rest_weights[i] = 0.0
    rest_position[0] = rest_position[1] = 0.0
    captured = 0
    if stopping:
        if start < 0:
            for i in range(n):
                rest_weights[i] = 1.0
            rest_position[0], rest_position[1] = standing_centre[0], standing_centre[1]
        elif final >= 0:
            landing = start + final * (double + single)
            for i in range(n):
                if samples[m + i] >= landing:
                    rest_weights[i] = 1.0
            last, previous = final - base, final - 1 - base
            rest_position[0] = 0.5 * (positions[last, 0] + positions[previous, 0])
            rest_position[1] = 0.5 * (positions[last, 1] + positions[previous, 1])
        if rest_weights[n - 1] != 0.0:  # the hull of the horizon's last sample: standing or final
            kind, index, _ = phase_of(sample + fine, double, single, start, final)
            hull = final_hull if kind >= 3 else 0
            for e in range(hull_size[hull]):
                capture_normals[e, 0] = hull_normals[hull_first[hull] + e, 0]
                capture_normals[e, 1] = hull_normals[hull_first[hull] + e, 1]
                capture_offsets[e] = hull_offsets[hull_first[hull] + e] - margin
            captured = hull_size[hull]
    return rows, captured, limit


def compiles(sampler: KeySampler) -> bool:
    """Whether :func:`describe` applies to ``sampler`` (key samples, the walker's)."""
    return sampler.strategy is ConstraintSampling.KEY_SAMPLES


def key_capacity(sampler: KeySampler, double: int, single: int) -> int:
    """Most key samples of a cycle: the fixed grid and two per phase start in the horizon."""
    return len(sampler.fixed_steps()) + 2 * (sampler.fine_count // max(1, min(double, single)) + 2)


def describe_arrays(plan: HorizonPlan, sample: int, com_state: np.ndarray, sampler: KeySampler,
                    max_acceleration: float, margin: float, stopping: bool) -> tuple:
    """The arrays of :func:`describe` for a plan (``compiles(sampler)`` must hold).

    The plan keeps the centres (:meth:`HorizonPlan.cycle_centres`), as the numpy path does.

    Returns:
        ``(zmp_steps, zmp_normals, zmp_offsets, zmp_weights, centre_constant, centre_weights,
        rest_weights, rest_position, capture_normals, capture_offsets, limit)``, the centres
        those of the MPC samples.
    """
    arrays = plan_arrays(plan, sample)
    m, n, f = sampler.m, sampler.n, plan.slot_count
    keys = key_capacity(sampler, *arrays["timing"][:2])
    total = keys * arrays["max_rows"]
    key_buffer, coefficient_buffer = np.empty(keys, dtype=np.int64), np.empty(keys)
    out_steps, out_normals = np.empty(total, dtype=np.int64), np.empty((total, 2))
    out_offsets, out_weights = np.empty(total), np.zeros((total, f))
    constant, weights = np.empty((m + n, 2)), np.empty((m + n, f))
    rest_weights, rest_position = np.empty(n), np.empty(2)
    hull_rows = arrays["hull_rows"]
    capture_normals, capture_offsets = np.empty((hull_rows, 2)), np.empty(hull_rows)
    rows, captured, limit = describe(
        sample, m, n, sampler.sampling_period, sampler.fixed_steps(), sampler.bounds_acceleration,
        float(max_acceleration), float(margin), bool(stopping), com_state, *arrays["plan"],
        key_buffer, coefficient_buffer, out_steps, out_normals, out_offsets, out_weights, constant,
        weights, rest_weights, rest_position, capture_normals, capture_offsets)
    centre_constant, centre_weights = plan.cycle_centres(sample, m, n,
                                                         evaluate=lambda: (constant, weights))[2:]
    return (out_steps[:rows], out_normals[:rows], out_offsets[:rows], out_weights[:rows],
            centre_constant, centre_weights, rest_weights, rest_position,
            capture_normals[:captured], capture_offsets[:captured], limit)


@njit(cache=True, nogil=True)
def advance_samples(fine_from_state, fine_from_jerk, com_state, jerk, heading, rate, period,
                    origin, sample, fine, states, headings):  # pragma: no cover - compiled
    """One period applied, into ``fine``, ``states`` and ``headings``.

    ``fine``: the states after each sample (:func:`~mpcwalk.com.qp.kernels.rollout_fine`);
    ``states``: those at the period's samples (``com_state`` first); ``headings``: the heading
    reference there (:meth:`~mpcwalk.com.velocity.reference.HeadingReference.at`).
    """
    rollout_fine(fine_from_state, fine_from_jerk, com_state, jerk, fine)
    m = fine.shape[0]
    for a in range(3):
        for axis in range(2):
            states[0, a, axis] = com_state[a, axis]
            for j in range(1, m):
                states[j, a, axis] = fine[j - 1, a, axis]
    for j in range(m):
        headings[j] = heading + rate * period * max(sample + j - origin, 0)


@njit(cache=True, nogil=True)
def advance_recorded(fine_from_state, fine_from_jerk, com_state, jerk, heading, rate,  # pragma: no cover
                     period, origin, sample, fine, states, headings, jerks, reference, positions,
                     references, past_headings, held):
    """:func:`advance_samples`, the period's ``jerks`` and the walk's history written.

    The history's arrays (:class:`~mpcwalk.com.velocity.reference.WalkHistory`) receive the
    period's CoM positions, velocity ``reference`` and headings from row ``held`` on.
    """
    advance_samples(fine_from_state, fine_from_jerk, com_state, jerk, heading, rate, period,
                    origin, sample, fine, states, headings)
    for j in range(fine.shape[0]):
        for axis in range(2):
            jerks[j, axis] = jerk[0, axis]
            positions[held + j, axis] = states[j, 0, axis]
            references[held + j, axis] = reference[j, axis]
        past_headings[held + j] = headings[j]
