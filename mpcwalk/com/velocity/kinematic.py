"""The kinematic-region rows of a cycle's footstep variables, kept per pair of feet.

For every variable footstep ``q`` the region's half-planes ``nu^T d <= delta`` of the
displacement ``d = R(psi_q)^T (f_q - f_prev)`` from the previous support, in the NEW foot's frame
(:meth:`mpcwalk.steps.footsteps.Footstep.in_frame_of`; its yaw ``psi_q`` is fixed before the QP,
so the rows are linear in the footsteps): world-frame normals ``nu^T R(psi_q)^T``, offsets
``delta`` plus ``nu^T R^T f_prev`` when the previous foot is known.
"""

from __future__ import annotations

import math

import numpy as np

from .horizon import FootRef, HorizonPlan, foot_key
from .params import KinematicRegion


def kinematic_rows(plan: HorizonPlan, region: KinematicRegion, cache: dict) -> tuple:
    """``(normals, offsets, slot, previous)`` of the kinematic rows of the plan's variables.

    Per variable footstep the region's half-planes turned to the world (``nu^T R(psi)^T``), a
    known previous foot folded in; kept by the feet (read-only) in ``cache`` (one region's: the
    walker's polygon cache): a step shares them. The rows of each variable are kept too (those
    of the last rows made), so that a variable that appears or a footstep fixed makes only the
    rows of the one new pair of feet.
    """
    feet = plan.feet
    pairs = [(foot_key(feet[index]), foot_key(feet[index - 1]))
             for index in range(len(feet) - plan.slot_count, len(feet))]
    key = ("kinematic", *pairs)
    cached = cache.get(key)
    if cached is not None:
        return cached
    last = cache.get(("kinematic pairs",)) or {}  # the pieces of the last rows made
    pieces = [last.get(pair) for pair in pairs]  # the variables: the tail
    for offset, piece in enumerate(pieces):
        if piece is None:
            index = len(feet) - plan.slot_count + offset
            pieces[offset] = _kinematic_pair(feet[index], feet[index - 1], region)
    cache[("kinematic pairs",)] = dict(zip(pairs, pieces))
    if len(pieces) == 1:
        rows = pieces[0]
    elif pieces:
        rows = tuple(np.concatenate(items) for items in zip(*pieces))
        for array in rows:
            array.setflags(write=False)
    else:
        rows = (np.zeros((0, 2)), np.zeros(0), np.zeros(0, dtype=int), np.zeros(0, dtype=int))
    if len(cache) >= 4096:
        cache.clear()
    cache[key] = rows
    return rows


def _kinematic_pair(foot: FootRef, previous: FootRef, region: KinematicRegion) -> tuple:
    """The rows of one variable ``foot`` after ``previous``: normals, offsets, slot, previous slot."""
    local_normals, local_offsets = region.halfplanes(foot.side)
    cos, sin = math.cos(foot.yaw), math.sin(foot.yaw)  # displacement in the new foot's frame
    world = local_normals @ np.array([[cos, sin], [-sin, cos]])
    if previous.slot is None:
        local_offsets = local_offsets + world @ previous.position
    count = len(local_offsets)
    rows = (world, np.array(local_offsets, dtype=float), np.full(count, foot.slot, dtype=int),
            np.full(count, -1 if previous.slot is None else previous.slot, dtype=int))
    for array in rows:
        array.setflags(write=False)
    return rows
