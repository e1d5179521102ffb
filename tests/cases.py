"""Named reference cases shared by the tests (plans built from absolute footsteps)."""

from __future__ import annotations

import math

from mpcwalk.steps.footsteps import Footstep, FootstepPlan, Side, standing_feet


def relative_plan(triples, x=0.0, y=0.0, yaw=0.0, spacing=0.19, first=Side.LEFT):
    """Plan from (dx, dy, dtheta_deg) steps relative to the previous support, left first."""
    left, right = standing_feet(x, y, yaw, spacing)
    supports = [left if first is Side.LEFT else right]
    for dx, dy, dtheta in triples:
        supports.append(supports[-1].relative(dx, dy, math.radians(dtheta), supports[-1].side.other))
    return FootstepPlan(left, right, tuple(supports))


def seed_corrected_plan():
    """The seed's Figure 1.2 sequence with the second step on the right side, then feet together."""
    return relative_plan([(0.2, -0.19, 0.0), (0.2, 0.19, 10.0), (0.2, -0.19, 10.0), (0.0, 0.19, 0.0)])


def straight_plan(steps=3, length=0.2, x=0.0, y=0.0):
    """``steps`` forward steps of ``length`` then the feet brought together."""
    triples = []
    for index in range(steps):
        triples.append((length, -0.19 if index % 2 == 0 else 0.19, 0.0))
    if steps:
        triples.append((0.0, -0.19 if steps % 2 == 0 else 0.19, 0.0))
    return relative_plan(triples, x=x, y=y)


def turning_plan():
    """Three steps with a turn, then the feet brought together."""
    return relative_plan([(0.15, -0.19, -15.0), (0.15, 0.19, 15.0), (0.15, -0.19, 15.0), (0.0, 0.19, 0.0)])


__all__ = ["Footstep", "Side", "relative_plan", "seed_corrected_plan", "straight_plan", "turning_plan"]
