"""Stabilizer: DCM feedback with the ZMP kept inside the support polygon (Englsberger 2015, Caron 2019).

With :math:`\\omega = \\sqrt{g / z_c}`, the divergent component of motion (DCM, capture point)
:math:`\\xi = c + \\dot c / \\omega` obeys :math:`\\dot \\xi = \\omega (\\xi - p)` on the cart-table
(linear inverted pendulum), :math:`p` the ZMP. The DCM tracking law of Englsberger, Ott and
Albu-Schaeffer (2015, "Three-dimensional bipedal walking control based on divergent component of
motion", IEEE T-RO 31(2)), as used by Caron's ``lipm_walking_controller`` (Caron et al. 2019,
"Stair climbing stabilization of the HRP-4 humanoid robot using whole-body admittance control",
ICRA), commands the ZMP

.. math::

    p^d = \\mathrm{clamp}_{S_\\delta}\\Big(p^{ref} + \\big(1 + \\tfrac{k_\\xi}{\\omega}\\big)
          (\\xi - \\xi^{ref}) + k_i \\textstyle\\int (\\xi - \\xi^{ref})\\Big),

so that the DCM error decays as :math:`\\dot e = -k_\\xi e` while the ZMP stays in the support
polygon :math:`S` shrunk by the margin :math:`\\delta` (the clamp is the projection onto the
polygon, Caron's wrench distribution in the single-contact case).

**On a position-controlled robot** the commanded ZMP is realised through the CoM motion: the
stabilizer keeps an offset :math:`(\\Delta c, \\Delta \\dot c)` to the CoM generator's plan, driven
by the cart-table whose ZMP is the correction :math:`\\Delta p = p^d - p^{ref}`,
:math:`\\Delta \\ddot c = \\omega^2 (\\Delta c - \\Delta p) - \\Delta c / \\tau^2 - 2 \\Delta \\dot c / \\tau`
(the last two terms, a critically damped leak of time constant :math:`\\tau`, bring the offset back
to the plan once the error is gone). The CoM target is the plan plus the offset, and the
generator replans from the measured state minus the offset (so the offset is not counted twice).
The reference :math:`(c^{ref}, \\dot c^{ref}, p^{ref})` is the generator's plan for the current
sample made in the previous cycle: the DCM error is what happened since, which the generator
takes into its next plan and the stabilizer answers at once.

``kind = "none"`` turns it off (the CoM target is the generator's plan).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..geometry import halfplanes

#: Stabilizer kinds.
STABILIZERS = ("dcm", "none")


@dataclass(frozen=True)
class StabilizerParameters:
    """Gains of the DCM stabilizer (module docstring).

    Attributes:
        kind: ``"dcm"`` or ``"none"``.
        dcm_gain: DCM error decay rate :math:`k_\\xi` [1/s].
        dcm_integral_gain: Integral gain :math:`k_i` [1/s].
        polygon_margin: Margin :math:`\\delta` of the ZMP clamp inside the support polygon [m].
        leak_time: Time constant :math:`\\tau` of the offset's return to the plan [s].
        max_offset: Largest CoM offset to the plan [m] (per axis).
    """

    kind: str = "none"
    dcm_gain: float = 2.0
    dcm_integral_gain: float = 0.0
    polygon_margin: float = 0.01
    leak_time: float = 0.5
    max_offset: float = 0.05

    def __post_init__(self) -> None:
        if self.kind not in STABILIZERS:
            raise ParameterError("stabilizer kind", self.kind, " or ".join(STABILIZERS))
        for name in ("dcm_gain", "dcm_integral_gain", "polygon_margin", "leak_time", "max_offset"):
            value = getattr(self, name)
            if not math.isfinite(value) or value < 0.0:
                raise ParameterError(name, value, "a finite number >= 0")
        if self.leak_time <= 0.0:
            raise ParameterError("leak_time", self.leak_time, "> 0 s")


def clamp_to_polygon(point: np.ndarray, polygon: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """The point of ``polygon`` shrunk by ``margin`` nearest to ``point`` (itself if inside).

    Args:
        point: ``(2,)`` point [m].
        polygon: ``(M, 2)`` convex polygon, counter-clockwise [m].
        margin: Inward shrink of every edge [m].
    """
    normals, offsets = halfplanes(polygon)
    offsets = offsets - margin
    point = np.asarray(point, dtype=float)
    if np.all(normals @ point <= offsets + 1e-12):
        return point
    # Few edges: project on every shrunk edge line, keep the feasible candidate nearest to point.
    best, best_distance = point, np.inf
    candidates = [point - (normals[e] @ point - offsets[e]) * normals[e] for e in range(len(offsets))]
    for a in range(len(offsets)):  # shrunk vertices
        for b in range(a + 1, len(offsets)):
            matrix = normals[[a, b]]
            if abs(np.linalg.det(matrix)) > 1e-12:
                candidates.append(np.linalg.solve(matrix, offsets[[a, b]]))
    for candidate in candidates:
        if np.all(normals @ candidate <= offsets + 1e-9):
            distance = float(np.linalg.norm(candidate - point))
            if distance < best_distance:
                best, best_distance = candidate, distance
    return best


class DcmStabilizer:
    """The stabilizer of the module docstring, one control cycle at a time.

    Args:
        params: Its gains.
        omega: Natural frequency :math:`\\sqrt{g / z_c}` of the pendulum [1/s].
        period: Control period [s].
    """

    def __init__(self, params: StabilizerParameters, omega: float, period: float):
        self.params = params
        self.omega = omega
        self.period = period
        self.offset = np.zeros((2, 2))  # rows: position, velocity offsets (x, y)
        self.integral = np.zeros(2)
        self.last_zmp_command = np.full(2, np.nan)

    @property
    def active(self) -> bool:
        """Whether it changes anything (kind ``dcm``)."""
        return self.params.kind == "dcm"

    def update(self, com: np.ndarray, com_velocity: np.ndarray, reference_com: np.ndarray,
               reference_velocity: np.ndarray, reference_zmp: np.ndarray,
               polygon: np.ndarray) -> np.ndarray:
        """One cycle: the CoM offset ``(2, 2)`` (position, velocity) to add to the plan.

        Args:
            com: ``(2,)`` measured CoM [m].
            com_velocity: ``(2,)`` measured CoM velocity [m/s].
            reference_com: ``(2,)`` planned CoM of this sample (plan plus current offset) [m].
            reference_velocity: ``(2,)`` planned CoM velocity (plus offset) [m/s].
            reference_zmp: ``(2,)`` the generator's ZMP for this sample [m].
            polygon: ``(M, 2)`` support polygon of this sample [m].
        """
        p, w, dt = self.params, self.omega, self.period
        if not self.active:
            self.last_zmp_command = np.asarray(reference_zmp, dtype=float)
            return self.offset
        error = (com + com_velocity / w) - (reference_com + reference_velocity / w)
        self.integral += error * dt
        zmp = reference_zmp + (1.0 + p.dcm_gain / w) * error + p.dcm_integral_gain * self.integral
        zmp = clamp_to_polygon(zmp, polygon, p.polygon_margin)
        self.last_zmp_command = zmp
        correction = zmp - reference_zmp
        position, velocity = self.offset
        tau = p.leak_time
        acceleration = w**2 * (position - correction) - position / tau**2 - 2.0 * velocity / tau
        velocity = velocity + acceleration * dt
        position = np.clip(position + velocity * dt, -p.max_offset, p.max_offset)
        self.offset = np.array([position, velocity])
        return self.offset
