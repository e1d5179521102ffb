"""Plausibility of a footstep plan: bounds that catch nonsense the robot's step limits miss.

:func:`check_plausible` is called by :func:`~mpcwalk.steps.footsteps.check_feasibility` on every
plan (see :class:`~mpcwalk.params.FeasibilityLimits` for the bounds and how to widen them).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import FootstepError
from ..params import FeasibilityLimits


def check_plausible(plan: Any, limits: FeasibilityLimits) -> None:
    """Reject nonsense plans: too many supports, or (if ``limits.enabled``) feet too far apart.

    Args:
        plan: A :class:`~mpcwalk.steps.footsteps.FootstepPlan`.
        limits: The plausibility bounds (``max_steps``, ``plausible_distance``).

    Raises:
        FootstepError: If the plan has more than ``limits.max_steps`` supports, or two consecutive
            supports (or the standing feet) are more than ``limits.plausible_distance`` apart.
    """
    if len(plan.supports) > limits.max_steps:
        raise FootstepError(None, f"{len(plan.supports)} supports; at most max_steps={limits.max_steps} "
                            "(FeasibilityLimits(max_steps=...) widens it)")
    if not limits.enabled:
        return
    pairs = [(0, plan.left_start, plan.right_start)]
    pairs += [(k, plan.supports[k - 1], plan.supports[k]) for k in range(1, len(plan.supports))]
    for index, first, second in pairs:
        distance = float(np.hypot(*(second.position - first.position)))
        if distance > limits.plausible_distance:
            what = "the standing feet are" if index == 0 else "the support is"
            raise FootstepError(index, f"{what} {distance:.4g} m from the previous foot; plausible at most "
                                f"{limits.plausible_distance:g} m (FeasibilityLimits.plausible_distance)")
