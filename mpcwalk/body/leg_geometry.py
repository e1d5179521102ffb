"""Dimensions of one leg, as the closed-form leg IK (:mod:`mpcwalk.body.leg_ik`) needs them."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError


@dataclass(frozen=True)
class LegGeometry:
    """Dimensions of one leg for the closed-form inverse kinematics.

    Attributes:
        hip_offset_in_waist: Hip centre (where the three hip axes meet) in the waist (floating
            base) frame [m].
        knee_offset: Offset of the leg plane from the hip centre along the hip pitch axis [m];
            positive to the left (so positive on a left leg, negative on a right leg).
        thigh_length: Hip centre to knee, in the leg plane [m].
        shank_length: Knee to ankle centre [m].
        sole_offset_in_ankle: Sole frame origin in the ankle frame (the frame of the ankle roll
            body, same axes as the sole) [m].
    """

    hip_offset_in_waist: tuple[float, float, float]
    knee_offset: float
    thigh_length: float
    shank_length: float
    sole_offset_in_ankle: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        for name in ("thigh_length", "shank_length"):
            value = getattr(self, name)
            if not np.isfinite(value) or value <= 0.0:
                raise ParameterError(name, value, "must be a finite length > 0 m")
        for name in ("hip_offset_in_waist", "sole_offset_in_ankle"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (3,) or not np.all(np.isfinite(value)):
                raise ParameterError(name, getattr(self, name), "must be 3 finite numbers [m]")
            object.__setattr__(self, name, tuple(float(v) for v in value))
        if not np.isfinite(self.knee_offset):
            raise ParameterError("knee_offset", self.knee_offset, "must be finite")

    @property
    def ankle_height(self) -> float:
        """Height of the ankle centre above the sole [m]."""
        return -self.sole_offset_in_ankle[2]

    @property
    def max_reach(self) -> float:
        """Largest hip-to-ankle distance in the leg plane, legs stretched [m]."""
        return self.thigh_length + self.shank_length

    def mirrored(self) -> LegGeometry:
        """The same leg reflected about the sagittal (x-z) plane: left <-> right."""
        hx, hy, hz = self.hip_offset_in_waist
        sx, sy, sz = self.sole_offset_in_ankle
        return LegGeometry((hx, -hy, hz), -self.knee_offset, self.thigh_length,
                           self.shank_length, (sx, -sy, sz))
