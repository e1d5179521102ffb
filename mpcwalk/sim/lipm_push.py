"""A cheap, independent push model: the linear inverted pendulum on a fixed stance.

The CoM obeys the LIPM with a horizontal push force ``F`` [N] on the mass ``m``:

.. math::

    \\ddot c = \\omega^2 (c - p) + F / m, \\qquad \\omega = \\sqrt{g / z_c},

and the ZMP ``p`` is chosen by capture-point (DCM) feedback saturated at the support polygon
(Englsberger 2011, with the saturation of Pratt 2006's capturability analysis):

.. math::

    p = \\Pi_{S}\\left(\\xi + k (\\xi - \\xi_{ref})\\right), \\qquad \\xi = c + \\dot c / \\omega,

with ``Pi_S`` the Euclidean projection onto the (fixed) support polygon ``S`` and ``xi_ref`` the
capture point before the push, projected into ``S``. With a large gain ``k`` the ZMP reaches the
support edge as soon as the push starts, so this model survives exactly the pushes that the
capture-point analysis of :mod:`mpcwalk.sim.capture` allows: it is the stand-in against which
the push study and its bisection are tested, and a baseline for the simulated robot.

Integration is exact for a ZMP and a force held over each time step (the pendulum's
``cosh / sinh`` transition about the shifted equilibrium ``p + F / (m omega^2)``). The robot falls
when its CoM ground projection gets more than ``fall_distance`` outside the polygon within the
horizon: outside the polygon no admissible ZMP brings it back.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..geometry import halfplanes
from ..params import check_finite


class PolygonProjector:
    """Euclidean projection onto a convex polygon, its half-planes computed once.

    Args:
        polygon: ``(M, 2)`` counter-clockwise vertices, world frame [m].
    """

    def __init__(self, polygon: np.ndarray):
        self.starts = np.asarray(polygon, dtype=float)
        self.edges = np.roll(self.starts, -1, axis=0) - self.starts
        self.squared_lengths = np.einsum("ij,ij->i", self.edges, self.edges)
        self.normals, self.offsets = halfplanes(self.starts)

    def margin(self, point: np.ndarray) -> float:
        """Signed distance inside the polygon [m] (as :func:`mpcwalk.geometry.signed_distance_inside`)."""
        return float(np.min(self.offsets - self.normals @ point))

    def __call__(self, point: np.ndarray) -> np.ndarray:
        """Nearest point of the polygon to ``point`` (the point itself when inside) [m]."""
        if self.margin(point) >= 0.0:
            return point
        along = ((point - self.starts) * self.edges).sum(axis=1) / self.squared_lengths
        candidates = self.starts + np.clip(along, 0.0, 1.0)[:, None] * self.edges
        gaps = candidates - point
        return candidates[np.argmin((gaps * gaps).sum(axis=1))]


def project_onto_polygon(point: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Nearest point of a convex polygon (the point itself when inside) [m].

    Args:
        point: ``(2,)`` point, world frame [m].
        polygon: ``(M, 2)`` counter-clockwise vertices [m].
    """
    return PolygonProjector(polygon)(np.asarray(point, dtype=float)).copy()


@dataclass(frozen=True)
class PushOutcome:
    """What one push did to the pendulum.

    Attributes:
        survived: True if the CoM stayed within ``fall_distance`` of the polygon until the horizon.
        fall_time: Time [s] after the push start at which it fell, or None.
        final_com: ``(2,)`` CoM ground projection at the end of the run [m].
    """

    survived: bool
    fall_time: float | None
    final_com: np.ndarray


@dataclass(frozen=True)
class FixedStanceLipm:
    """The LIPM on a fixed support polygon, with a saturated capture-point stabilizer.

    Attributes:
        mass: Mass ``m`` [kg].
        omega: Natural frequency ``sqrt(g / z_c)`` [1/s].
        polygon: ``(M, 2)`` support polygon, counter-clockwise, world frame [m].
        com_position: ``(2,)`` CoM ground projection at the push start [m].
        com_velocity: ``(2,)`` CoM velocity at the push start [m/s].
        gain: Capture-point feedback gain ``k`` (dimensionless, > 0).
        time_step: Largest integration step [s].
        horizon: Simulated time after the push start [s].
        fall_distance: Distance [m] of the CoM outside the polygon that counts as a fall.
        settled_tolerance: Once the push is over, the run stops (survived) when the capture point
            is back on its reference to within this distance [m].
    """

    mass: float
    omega: float
    polygon: np.ndarray
    com_position: np.ndarray
    com_velocity: np.ndarray
    gain: float = 200.0
    time_step: float = 1e-3
    horizon: float = 4.0
    fall_distance: float = 0.1
    settled_tolerance: float = 1e-9

    def __post_init__(self) -> None:
        check_finite(self)
        for name in ("mass", "omega", "gain", "time_step", "horizon", "fall_distance",
                     "settled_tolerance"):
            if not getattr(self, name) > 0.0:
                raise ParameterError(name, getattr(self, name), "must be > 0")
        if np.asarray(self.polygon).ndim != 2 or np.asarray(self.polygon).shape[1] != 2:
            raise ParameterError("polygon", np.shape(self.polygon), "an (M, 2) array of vertices")

    def simulate(self, force: np.ndarray, duration: float) -> PushOutcome:
        """Run the pendulum through one push.

        Args:
            force: ``(2,)`` horizontal push force [N], world frame, held from ``t = 0``.
            duration: How long it is held [s]; ``0`` applies the impulse ``force`` [N s]
                instantaneously (a velocity jump of ``force / mass``).

        Returns:
            The outcome.
        """
        force = np.asarray(force, dtype=float)
        com = np.array(self.com_position, dtype=float)
        velocity = np.array(self.com_velocity, dtype=float)
        project = PolygonProjector(self.polygon)
        capture_reference = project(com + velocity / self.omega).copy()
        segments: list[tuple[float, int, np.ndarray]] = []
        if duration <= 0.0:
            velocity = velocity + force / self.mass
        else:
            count = max(1, math.ceil(duration / self.time_step - 1e-9))
            segments.append((duration / count, count, force))
        rest = max(self.horizon - max(duration, 0.0), 0.0)
        if rest > 0.0:
            count = max(1, math.ceil(rest / self.time_step - 1e-9))
            segments.append((rest / count, count, np.zeros(2)))
        elapsed = 0.0
        for step, count, applied in segments:
            cosh, sinh = math.cosh(self.omega * step), math.sinh(self.omega * step)
            # c'' = omega^2 (c - q) about the equilibrium q = p - F / (m omega^2).
            shift = -applied / (self.mass * self.omega**2)
            for _ in range(count):
                capture = com + velocity / self.omega
                zmp = project(capture + self.gain * (capture - capture_reference))
                offset = com - zmp - shift
                com, velocity = (zmp + shift + cosh * offset + sinh / self.omega * velocity,
                                 self.omega * sinh * offset + cosh * velocity)
                elapsed += step
                if project.margin(com) < -self.fall_distance:
                    return PushOutcome(False, elapsed, com)
                if not applied.any() and np.abs(capture - capture_reference).max() < self.settled_tolerance:
                    break  # at rest on its reference: the CoM converges to it, nothing moves it again
        return PushOutcome(True, None, com)
