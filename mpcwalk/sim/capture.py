"""The fixed-stance capture-point limit of a push (Pratt 2006, Englsberger 2011).

On the linear inverted pendulum ``c'' = omega^2 (c - p)`` with ``omega = sqrt(g / z_c)`` and the
ZMP ``p`` free inside a fixed support polygon, the instantaneous capture point (the divergent
component of motion)

.. math::

    \\xi = c + \\dot c / \\omega, \\qquad \\dot \\xi = \\omega (\\xi - p)

can be brought to rest if and only if it lies inside the polygon: outside, every admissible ZMP
pushes it further out. An instantaneous impulse ``J`` [N s] along the unit direction ``u`` adds
``J / m`` to the CoM velocity and ``J / (m omega)`` to the capture point, so the largest impulse
survived without stepping is

.. math::

    J_{max} = m \\, \\omega \\, d,

with ``d`` the distance from the capture point to the polygon boundary along ``u``. For a CoM at
rest the capture point is the CoM itself: this is the issue's limit, ``d`` measured from the CoM
(:func:`capture_point_limit`). For a walking CoM the limit measured from the capture point
(:func:`capture_point_limit` with ``com_velocity``) is the exact fixed-stance bound.

A push of force ``F`` held for ``tau`` seconds, with the ZMP on the edge throughout, is survived
when ``F tau <= m omega d * omega tau / (1 - exp(-omega tau))`` (:func:`finite_push_factor`): the
capture point obeys ``(xi - e)' = omega (xi - e) + F / (m omega)`` along ``u``, which is
integrated in closed form.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError
from ..geometry import halfplanes, signed_distance_inside


def lipm_omega(com_height: float, gravity: float) -> float:
    """Natural frequency ``omega = sqrt(g / z_c)`` of the linear inverted pendulum [1/s].

    Args:
        com_height: CoM height above the ground ``z_c`` [m].
        gravity: Gravity acceleration ``g`` [m/s^2].
    """
    if com_height <= 0.0 or gravity <= 0.0:
        raise ParameterError("com_height/gravity", (com_height, gravity), "both must be > 0")
    return math.sqrt(gravity / com_height)


def unit_direction(direction: np.ndarray) -> np.ndarray:
    """``(2,)`` unit vector along a horizontal direction (raises on a zero vector)."""
    direction = np.asarray(direction, dtype=float)
    norm = float(np.linalg.norm(direction))
    if direction.shape != (2,) or not norm > 1e-12:
        raise ParameterError("direction", direction.tolist(), "a non-zero horizontal vector (2 values)")
    return direction / norm


def ray_exit_distance(point: np.ndarray, direction: np.ndarray, polygon: np.ndarray) -> float:
    """Distance [m] from a point inside a convex polygon to its boundary along a direction.

    Args:
        point: ``(2,)`` start point, world frame [m].
        direction: ``(2,)`` direction (normalised here).
        polygon: ``(M, 2)`` counter-clockwise vertices [m].

    Returns:
        The distance ``t >= 0`` with ``point + t u`` on the boundary. A point outside the polygon
        gives ``0.0``: a CoM at rest outside a fixed stance cannot be balanced at all.
    """
    point = np.asarray(point, dtype=float)
    if signed_distance_inside(point, polygon) < 0.0:
        return 0.0
    u = unit_direction(direction)
    normals, offsets = halfplanes(polygon)
    rates = normals @ u
    outward = rates > 1e-12
    gaps = offsets[outward] - normals[outward] @ point
    return float(max(0.0, np.min(gaps / rates[outward])))


def capture_point_limit(mass: float, omega: float, com_in_world: np.ndarray, direction: np.ndarray,
                        polygon: np.ndarray, com_velocity: np.ndarray | None = None) -> tuple[float, float]:
    """The fixed-stance limit ``m omega d`` of an instantaneous push, and the distance ``d``.

    Args:
        mass: Robot mass ``m`` [kg].
        omega: LIPM natural frequency [1/s] (:func:`lipm_omega`).
        com_in_world: ``(2,)`` CoM ground projection at the push time [m].
        direction: ``(2,)`` push direction.
        polygon: ``(M, 2)`` support polygon at the push time, counter-clockwise [m].
        com_velocity: ``(2,)`` CoM velocity [m/s]; None measures ``d`` from the CoM (a CoM at
            rest, the issue's definition), a value measures it from the capture point
            ``c + v / omega``.

    Returns:
        ``(limit, d)``: the largest impulse [N s] and the distance [m] to the edge along the push.
    """
    start = np.asarray(com_in_world, dtype=float)[:2]
    if com_velocity is not None:
        start = start + np.asarray(com_velocity, dtype=float)[:2] / omega
    distance = ray_exit_distance(start, direction, polygon)
    return mass * omega * distance, distance


def finite_push_factor(omega: float, duration: float) -> float:
    """Ratio ``omega tau / (1 - exp(-omega tau))`` of the impulse survivable over ``tau`` to ``m omega d``.

    It is 1 for an instantaneous push (``tau = 0``) and grows with the duration: the ZMP acts on
    the capture point while the force does.

    Args:
        omega: LIPM natural frequency [1/s].
        duration: Push duration ``tau`` [s], ``>= 0``.
    """
    if duration < 0.0:
        raise ParameterError("duration", duration, "must be >= 0")
    x = omega * duration
    return 1.0 if x < 1e-12 else x / -math.expm1(-x)
