"""Checks that a trajectory, gains or a controller belong with the reference they are given.

A trajectory and a reference belong together when they cover the same samples (same count,
same first time) of the same cart-table model (sampling period, CoM height, gravity). Gains
and a reference belong together when the gains were computed for the reference's model.
Every check raises :class:`~mpcwalk.errors.ReferenceMismatch` naming the quantity that
differs; none of them costs more than a few comparisons.
"""

from __future__ import annotations

import math
from typing import Any

from ..errors import ReferenceMismatch
from ..steps.reference import ZmpReference
from ..trajectory import WalkTrajectory

#: The quantities of the cart-table model that two values must share.
MODEL_QUANTITIES = ("sampling_period", "com_height", "gravity")


def check_model_matches(model: Any, reference: ZmpReference, what: str = "the reference") -> None:
    """Raise unless ``model`` has the reference's sampling period, CoM height and gravity.

    Args:
        model: Anything with ``sampling_period`` [s], ``com_height`` [m] and ``gravity``
            [m/s^2] attributes (walking parameters, preview gains).
        reference: The ZMP reference.
        what: How the message names the reference.

    Raises:
        ReferenceMismatch: For the first quantity that differs (relative tolerance 1e-9).
    """
    theirs = reference.params
    for name in MODEL_QUANTITIES:
        mine, other = getattr(model, name), getattr(theirs, name)
        if not math.isclose(mine, other, rel_tol=1e-9, abs_tol=1e-12):
            raise ReferenceMismatch(name, mine, other, what)


def check_trajectory_matches(trajectory: WalkTrajectory, reference: ZmpReference) -> None:
    """Raise unless ``trajectory`` was sampled on ``reference``: same samples, same model.

    Raises:
        ReferenceMismatch: If the sample counts, the first sample times or the models differ.
    """
    if trajectory.sample_count != reference.sample_count:
        raise ReferenceMismatch("sample_count", trajectory.sample_count, reference.sample_count)
    check_model_matches(trajectory.params, reference)
    if trajectory.sample_count:
        first, other = float(trajectory.time[0]), float(reference.time[0])
        if not math.isclose(first, other, abs_tol=1e-9):
            raise ReferenceMismatch("first sample time [s]", first, other)


def check_gains_match(gains: Any, reference: ZmpReference) -> None:
    """Raise unless preview ``gains`` were computed for the reference's model.

    Raises:
        ReferenceMismatch: If the sampling period, CoM height or gravity differ.
    """
    check_model_matches(gains, reference, "the reference (for these preview gains)")
