"""Plausible ranges of physical parameters, and checks that name the offending value.

A value outside its plausible range is nonsense for a humanoid walk (a CoM 1 nm high, a gravity
of 1e308 m/s^2, a preview of three hours): it is rejected with a
:class:`~mpcwalk.errors.ParameterError` naming the parameter and its range, instead of crashing,
hanging or producing a silent wrong trajectory. Every range can be widened by the caller.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from .errors import ParameterError

#: Largest number of sampling periods in one duration (a guard against overflow, far above
#: :class:`PlausibleRanges`).
MAX_SAMPLES = 1e7


def check_range(name: str, value: float, low: float, high: float, unit: str, where: str) -> None:
    """Raise :class:`ParameterError` unless ``low <= value <= high`` (and finite).

    Args:
        name: Parameter name, for the message.
        value: The value given.
        low: Smallest plausible value.
        high: Largest plausible value.
        unit: Unit of the bounds, for the message (``"m"``, ``"s"``).
        where: What the user can change to widen the range, for the message.
    """
    if not (math.isfinite(value) and low <= value <= high):
        raise ParameterError(name, value, f"plausible range {low:g} to {high:g} {unit} ({where} widens it)")


def require_finite(name: str, value: object) -> np.ndarray:
    """``value`` as a float array; raise :class:`ParameterError` naming it if it holds NaN or inf.

    Raises:
        ParameterError: If the value is not numeric or not finite.
    """
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(name, value, "must be numbers") from None
    if not np.all(np.isfinite(array)):
        bad = np.argwhere(~np.isfinite(array))
        first = tuple(int(i) for i in bad[0]) if array.ndim else ()
        shown = array[first] if array.ndim else float(array)
        raise ParameterError(name, f"{shown} at index {first}" if array.ndim else shown,
                             "must be finite (no NaN or infinity)")
    return array


@dataclass(frozen=True)
class PlausibleRanges:
    """Plausible ranges of the walking parameters; values outside are rejected as nonsense.

    Each range is ``(low, high)`` in SI units, inclusive. They are wide enough for humanoids from
    a toy to a full-size robot; widen them (``WalkingParameters(ranges=PlausibleRanges(...))``)
    for anything else. :class:`WalkingParameters` checks them after the positivity rules.

    Attributes:
        single_support_time: [s].
        double_support_time: [s].
        step_height: Swing apex height [m].
        com_height: CoM height [m].
        sampling_period: [s]; below 0.1 ms a walk holds millions of samples.
        preview_time: [s]; the preview gains and the QP grow with it.
        gravity: [m/s^2].
        max_arc_step: [m].
        feet_spacing: [m].
        foot_length: [m].
        foot_width: [m].
        initial_phase_time: [s].
        final_phase_time: [s].
        min_single_support_samples: Fewest sampling periods in one single support.
    """

    single_support_time: tuple[float, float] = (0.0, 10.0)
    double_support_time: tuple[float, float] = (0.0, 10.0)
    step_height: tuple[float, float] = (0.0, 0.5)
    com_height: tuple[float, float] = (0.2, 2.0)
    sampling_period: tuple[float, float] = (1e-4, 0.1)
    preview_time: tuple[float, float] = (0.0, 10.0)
    gravity: tuple[float, float] = (1.0, 30.0)
    max_arc_step: tuple[float, float] = (0.0, 1.0)
    feet_spacing: tuple[float, float] = (0.0, 1.0)
    foot_length: tuple[float, float] = (0.0, 0.6)
    foot_width: tuple[float, float] = (0.0, 0.4)
    initial_phase_time: tuple[float, float] = (0.0, 60.0)
    final_phase_time: tuple[float, float] = (0.0, 60.0)
    min_single_support_samples: int = 20

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "min_single_support_samples":
                if not isinstance(value, int) or value < 1:
                    raise ParameterError(f.name, value, "an integer >= 1")
                continue
            if len(value) != 2 or not all(math.isfinite(v) for v in value) or value[0] > value[1]:
                raise ParameterError(f"ranges.{f.name}", value, "a finite (low, high) pair, low <= high")

    def check(self, name: str, value: float) -> None:
        """Raise :class:`ParameterError` unless ``value`` is in the range of ``name``."""
        low, high = getattr(self, name)
        unit = {"gravity": "m/s^2"}.get(name, "s" if name.endswith(("_time", "_period")) else "m")
        check_range(name, value, low, high, unit, f"WalkingParameters(ranges=PlausibleRanges({name}=...))")
