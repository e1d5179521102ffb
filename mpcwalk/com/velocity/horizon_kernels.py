"""The horizon's ZMP rows and centring references, compiled from small arrays of the feet.

:class:`~mpcwalk.com.velocity.horizon.HorizonPlan` (the numpy reference, kept and tested to
agree to 1e-12) builds one :class:`~mpcwalk.com.velocity.horizon.SupportRows` object per distinct
polygon and gathers them per key sample. Here one call walks the key samples: the phase of each
(:meth:`~mpcwalk.com.velocity.horizon.Timing.phase`), then its rows written straight into the
cycle's arrays, shrunk by the interpolation bound:

- single support on ``s_i``: the sole rectangle rotated by its (fixed) yaw, at ``f_i``;
- a double support towards a variable foot: the blend ``(1 - s) A + s B`` of the two soles
  (normals of both soles, support functions blended);
- a convex hull (standing feet, both feet known, the final double support): its rows are given
  (:func:`plan_arrays` takes them from the plan's polygon cache).

Feet are given as arrays: yaw, position (NaN when a variable), slot (-1 when known). The
centring references of the cycle's first period and MPC samples follow the same phases
(:meth:`~mpcwalk.com.velocity.horizon.HorizonPlan.centres`: the support centre, blended by the
reference's quintic in double support).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .horizon import HorizonPlan, foot_key

#: Largest number of rows of a sole or blend polygon (the fused workspace is sized with it).
BLEND_ROWS = 8


@njit(cache=True, nogil=True)
def phase_of(sample, double, single, start, final):  # pragma: no cover - compiled
    """``(kind code, step index, progress)`` of :meth:`Timing.phase` (codes of ``KINDS``)."""
    if start < 0 or sample < start:
        return 0, -1, 1.0
    step = double + single
    index = (sample - start) // step
    within = (sample - start) - index * step
    if final >= 0 and index >= final:
        rest = sample - (start + final * step)
        if rest < double:
            return 3, final, (rest + 1) / double
        return 4, final, 1.0
    if within < double:
        return 1, index, (within + 1) / double
    return 2, index, 1.0


@njit(cache=True, nogil=True)
def _pair(index, count):  # pragma: no cover - compiled
    """``(previous, this)`` foot indices of step ``index`` (-1: the standing feet's middle)."""
    if index == 0:
        return -1, 0
    if index >= count:
        return count - 1, count - 1
    return index - 1, index


@njit(cache=True, nogil=True)
def zmp_rows(sample, steps, coefficients, limit, margin, double, single, start, final,  # pragma: no cover
             base, count, yaws, positions, slots, half_length, half_width,
             hull_normals, hull_offsets, hull_first, hull_size, standing_hull, final_hull,
             double_hulls, out_steps, out_normals, out_offsets, out_weights):
    """Write the ZMP rows of the key ``steps``; returns their number.

    The feet arrays hold feet ``base .. count - 1``; ``double_hulls[i - base]``: hull of ``DS_i``
    when both its feet are known (-1 otherwise).
    """
    f = out_weights.shape[1]
    row = 0
    normals = np.empty((BLEND_ROWS, 2))
    for key in range(steps.shape[0]):
        step = steps[key]
        kind, index, progress = phase_of(sample + step, double, single, start, final)
        shrink = coefficients[key] * limit
        first = row
        hull = -1
        if kind == 0 or (kind == 1 and index == 0):
            hull = standing_hull
        elif kind >= 3:
            hull = final_hull
        elif kind == 1 and index < count and double_hulls[index - base] >= 0:
            hull = double_hulls[index - base]
        if hull >= 0:
            for e in range(hull_size[hull]):
                nx, ny = hull_normals[hull_first[hull] + e, 0], hull_normals[hull_first[hull] + e, 1]
                out_normals[row, 0], out_normals[row, 1] = nx, ny
                out_offsets[row] = hull_offsets[hull_first[hull] + e] - shrink * (abs(nx) + abs(ny)) - margin
                row += 1
        else:
            before, after = _pair(index, count)
            if kind == 2 or before == after:
                feet = (after if kind == 2 else before, after if kind == 2 else before)
                s = 1.0
            else:
                feet = (before, after)
                s = progress
            a, b = feet[0] - base, feet[1] - base
            cos_a, sin_a = math.cos(yaws[a]), math.sin(yaws[a])
            cos_b, sin_b = math.cos(yaws[b]), math.sin(yaws[b])
            edges = 4
            normals[0, 0], normals[0, 1] = cos_a, sin_a
            normals[1, 0], normals[1, 1] = -sin_a, cos_a
            normals[2, 0], normals[2, 1] = -cos_a, -sin_a
            normals[3, 0], normals[3, 1] = sin_a, -cos_a
            if a != b:
                turn = (yaws[a] - yaws[b] + np.pi) % (2 * np.pi) - np.pi
                if not abs(turn) < 1e-9:
                    edges = 8
                    normals[4, 0], normals[4, 1] = cos_b, sin_b
                    normals[5, 0], normals[5, 1] = -sin_b, cos_b
                    normals[6, 0], normals[6, 1] = -cos_b, -sin_b
                    normals[7, 0], normals[7, 1] = sin_b, -cos_b
            cx = 0.0
            cy = 0.0
            weight_a = 1.0 - s if a != b else 1.0
            if slots[a] < 0:
                cx += weight_a * positions[a, 0]
                cy += weight_a * positions[a, 1]
            if a != b and slots[b] < 0:
                cx += s * positions[b, 0]
                cy += s * positions[b, 1]
            for e in range(edges):
                nx, ny = normals[e, 0], normals[e, 1]
                h_a = half_length * abs(nx * cos_a + ny * sin_a) + half_width * abs(-nx * sin_a + ny * cos_a)
                offset = h_a
                if a != b:
                    h_b = (half_length * abs(nx * cos_b + ny * sin_b)
                           + half_width * abs(-nx * sin_b + ny * cos_b))
                    offset = (1.0 - s) * h_a + s * h_b
                out_normals[row, 0], out_normals[row, 1] = nx, ny
                out_offsets[row] = offset + (nx * cx + ny * cy) - shrink * (abs(nx) + abs(ny)) - margin
                for q in range(f):
                    out_weights[row, q] = 0.0
                if slots[a] >= 0:
                    out_weights[row, slots[a]] += weight_a
                if a != b and slots[b] >= 0:
                    out_weights[row, slots[b]] += s
                row += 1
        for r in range(first, row):
            out_steps[r] = step
            if hull >= 0:
                for q in range(f):
                    out_weights[r, q] = 0.0
    return row


@njit(cache=True, nogil=True)
def centres(samples, double, single, start, final, base, count, positions, slots,  # pragma: no cover
            standing_centre, out_constant, out_weights):
    """The centring references of :meth:`HorizonPlan.centres` at ``samples`` (feet ``base ..``)."""
    f = out_weights.shape[1]
    ends = np.zeros((2, 2 + f))
    for r in range(samples.shape[0]):
        kind, index, progress = phase_of(samples[r], double, single, start, final)
        ends[:, :] = 0.0
        if kind == 0:
            for end in range(2):
                ends[end, 0], ends[end, 1] = standing_centre[0], standing_centre[1]
        elif kind <= 2:
            before, after = _pair(index, count)
            for end in range(2):
                if end == 0 and kind == 1:
                    foot = before
                    if index == 0:
                        ends[0, 0], ends[0, 1] = standing_centre[0], standing_centre[1]
                        continue
                else:
                    foot = after
                if slots[foot - base] < 0:
                    ends[end, 0], ends[end, 1] = positions[foot - base, 0], positions[foot - base, 1]
                else:
                    ends[end, 2 + slots[foot - base]] = 1.0
        else:
            for end in range(2):
                if end == 0 and kind == 3:
                    terms = ((index - 1, 1.0), (index - 1, 0.0))
                else:
                    terms = ((index - 1, 0.5), (index, 0.5))
                for foot, weight in terms:
                    if weight == 0.0:
                        continue
                    if slots[foot - base] < 0:
                        ends[end, 0] += weight * positions[foot - base, 0]
                        ends[end, 1] += weight * positions[foot - base, 1]
                    else:
                        ends[end, 2 + slots[foot - base]] += weight
        sigma = progress ** 3 * (10.0 - 15.0 * progress + 6.0 * progress * progress)
        out_constant[r, 0] = ends[0, 0] + sigma * (ends[1, 0] - ends[0, 0])
        out_constant[r, 1] = ends[0, 1] + sigma * (ends[1, 1] - ends[0, 1])
        for q in range(f):
            out_weights[r, q] = ends[0, 2 + q] + sigma * (ends[1, 2 + q] - ends[0, 2 + q])


def plan_arrays(plan: HorizonPlan, sample: int) -> dict:
    """The feet of the plan's horizon from ``sample`` on as arrays, and its hull rows.

    Only the feet from the one before the support at ``sample`` (``base``) are taken, so that the
    cost does not grow with the walk. Kept in the plan's polygon cache under what they depend
    on (the timing, ``base``, the feet from ``base - 1`` on), so that the cycles of a step share
    them (read them only); the plan keeps the last ones (by ``base``).
    """
    feet, timing = plan.feet, plan.timing
    count = len(feet)
    base = min(max(0, timing.phase(sample)[1] - 1), count - 1)
    if timing.final is not None:
        base = min(base, timing.final - 1)
    cached = plan.__dict__.get("_arrays")
    if cached is not None and cached[0] == base:
        return cached[1]
    key = ("plan arrays", base, count, timing.double, timing.single, timing.start, timing.final,
           *[foot_key(foot) for foot in feet[max(0, base - 1):]])
    arrays = plan.polygon_cache.get(key)
    if arrays is None:
        arrays = plan.polygon_cache[key] = _feet_arrays(plan, base)
    plan.__dict__["_arrays"] = (base, arrays)
    return arrays


def _feet_arrays(plan: HorizonPlan, base: int) -> dict:
    """:func:`plan_arrays` made afresh."""
    feet, timing = plan.feet, plan.timing
    local = feet[base:]
    yaws = np.array([foot.yaw for foot in local], dtype=float)
    positions = np.full((len(local), 2), np.nan)
    slots = np.array([-1 if foot.slot is None else foot.slot for foot in local], dtype=np.int64)
    for index, foot in enumerate(local):
        if foot.slot is None:
            positions[index] = foot.position
    left, right = plan.standing
    params = plan.params
    arrays = {
        "timing": (timing.double, timing.single, -1 if timing.start is None else timing.start,
                   -1 if timing.final is None else timing.final, base, len(feet)),
        "yaws": yaws, "positions": positions, "slots": slots,
        "half": (params.foot_length / 2, params.foot_width / 2),
        "standing_centre": 0.5 * (left.position + right.position),
        **_hull_arrays(plan, base),
    }
    # All of it in the order of the compiled describe's arguments (cycle_kernels.describe).
    arrays["plan"] = (*arrays["timing"], yaws, positions, slots, *arrays["half"],
                      *[arrays[name] for name in ("hull_normals", "hull_offsets", "hull_first",
                                                  "hull_size", "final_hull", "double_hulls",
                                                  "standing_centre")])
    return arrays


def _hull_arrays(plan: HorizonPlan, base: int) -> dict:
    """The hulls of the plan from ``base`` on (standing, final, known pairs), stacked.

    Kept in the plan's polygon cache under what they depend on (the known feet from ``base - 1``
    on, the final index), so that the cycles of one step share them; each hull's rows are the
    plan's :meth:`~mpcwalk.com.velocity.horizon.HorizonPlan.hull_rows` (kept per pair of feet).
    """
    feet, final = plan.feet, plan.timing.final
    key = ("hull arrays", base, len(feet), final,
           *[None if foot.slot is not None else foot_key(foot) for foot in feet[max(0, base - 1):]])
    cached = plan.polygon_cache.get(key)
    if cached is not None:
        return cached
    hulls = [plan.hull_rows(*plan.standing)]
    final_hull = -1
    if final is not None:
        final_hull = len(hulls)
        hulls.append(plan.hull_rows(feet[final - 1], feet[final]))
    double_hulls = np.full(len(feet) - base, -1, dtype=np.int64)
    for index in range(max(1, base), len(feet)):
        if feet[index - 1].slot is None and feet[index].slot is None:
            double_hulls[index - base] = len(hulls)
            hulls.append(plan.hull_rows(feet[index - 1], feet[index]))
    sizes, firsts = [len(offsets) for _, offsets in hulls], [0]
    for size in sizes[:-1]:
        firsts.append(firsts[-1] + size)
    arrays = {
        "hull_normals": np.concatenate([normals for normals, _ in hulls]),
        "hull_offsets": np.concatenate([offsets for _, offsets in hulls]),
        "hull_first": np.array(firsts, dtype=np.int64), "hull_size": np.array(sizes, dtype=np.int64),
        "final_hull": final_hull, "double_hulls": double_hulls, "hull_rows": max(sizes),
        "max_rows": max(BLEND_ROWS, max(sizes)),
    }
    plan.polygon_cache[key] = arrays
    return arrays
