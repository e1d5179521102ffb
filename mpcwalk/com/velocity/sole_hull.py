"""The support polygon of two known soles: the hull of their corners, in half-planes.

A double support with both feet down is the convex hull of the two sole rectangles, in the
half-plane form of :func:`mpcwalk.geometry.halfplanes` (unit outward normal ``(e_y, -e_x) / |e|``
of every counter-clockwise edge ``e``, offset ``n . v`` at its first vertex).

- :func:`two_sole_hull`: scipy's Qhull (:func:`mpcwalk.geometry.convex_hull`) of the corners, the
  reference.
- :func:`two_sole_hull_compiled` (the walker's, :class:`~mpcwalk.com.velocity.horizon.HorizonPlan`):
  Andrew's monotone chain on the eight corners, compiled (:func:`monotone_hull`), counter-clockwise
  from the lowest-``x`` (then lowest-``y``) corner, corners on an edge (cross product within
  1e-12 m^2: two soles side by side) and repeated corners dropped. A new pair of known feet
  appears once a step; Qhull took 90-200 us of that cycle in the walk, this a few. Tested
  against :func:`two_sole_hull` on random pairs and on soles side by side: the same edges in the
  same counter-clockwise order (Qhull's first vertex is its own: the cycle may start elsewhere).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ...errors import FootstepError
from ...geometry import convex_hull


@njit(cache=True, nogil=True)
def sole_corners(feet, length, width, out):  # pragma: no cover - compiled
    """Corners of the soles ``feet`` (rows ``x, y, yaw``) into ``out`` ``(4 len(feet), 2)``.

    The same order as :func:`mpcwalk.geometry.sole_rectangle`: ``(+, +), (-, +), (-, -), (+, -)``
    half extents along the foot's ``x`` and ``y`` axes, counter-clockwise.
    """
    signs = ((1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0))
    for f in range(feet.shape[0]):
        c, s = np.cos(feet[f, 2]), np.sin(feet[f, 2])
        for corner in range(4):
            a, b = signs[corner][0] * length / 2, signs[corner][1] * width / 2
            out[4 * f + corner, 0] = a * c - b * s + feet[f, 0]
            out[4 * f + corner, 1] = a * s + b * c + feet[f, 1]


@njit(cache=True, nogil=True)
def polygon_halfplanes(polygon, normals, offsets):  # pragma: no cover - compiled
    """:func:`mpcwalk.geometry.halfplanes` into ``normals``, ``offsets``; False if an edge is null."""
    count = polygon.shape[0]
    for i in range(count):
        j = (i + 1) % count
        nx, ny = polygon[j, 1] - polygon[i, 1], -(polygon[j, 0] - polygon[i, 0])
        length = np.sqrt(nx * nx + ny * ny)
        if length <= 1e-12:
            return False
        nx, ny = nx / length, ny / length
        normals[i, 0], normals[i, 1] = nx, ny
        offsets[i] = nx * polygon[i, 0] + ny * polygon[i, 1]
    return True


@njit(cache=True, nogil=True)
def _cross(ox, oy, ax, ay, bx, by):  # pragma: no cover - compiled
    return (ax - ox) * (by - oy) - (ay - oy) * (bx - ox)


@njit(cache=True, nogil=True)
def monotone_hull(points, out):  # pragma: no cover - compiled
    """Hull vertices of ``points`` ``(P, 2)`` into ``out`` ``(P + 1, 2)``, counter-clockwise.

    Returns their number (below 3: no area).
    """
    count = points.shape[0]
    order = np.argsort(points[:, 1], kind="mergesort")  # by x, then y: stable sorts
    order = order[np.argsort(points[order, 0], kind="mergesort")]
    size = 0
    for i in range(count):  # lower chain, left to right
        x, y = points[order[i], 0], points[order[i], 1]
        while size >= 2 and _cross(out[size - 2, 0], out[size - 2, 1], out[size - 1, 0],
                                   out[size - 1, 1], x, y) <= 1e-12:
            size -= 1
        out[size, 0], out[size, 1] = x, y
        size += 1
    lower = size + 1
    for i in range(count - 2, -1, -1):  # upper chain, right to left
        x, y = points[order[i], 0], points[order[i], 1]
        while size >= lower and _cross(out[size - 2, 0], out[size - 2, 1], out[size - 1, 0],
                                       out[size - 1, 1], x, y) <= 1e-12:
            size -= 1
        out[size, 0], out[size, 1] = x, y
        size += 1
    return size - 1  # the last vertex is the first


def two_sole_hull_compiled(feet: np.ndarray, length: float, width: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`two_sole_hull` by :func:`monotone_hull` (see the module docstring).

    Raises:
        FootstepError: If the hull has no area or two coinciding vertices.
    """
    corners = np.empty((4 * len(feet), 2))
    sole_corners(np.ascontiguousarray(feet, dtype=float), float(length), float(width), corners)
    chain = np.empty((len(corners) + 1, 2))
    size = monotone_hull(corners, chain)
    polygon = chain[:size]
    normals, offsets = np.empty((max(size, 0), 2)), np.empty(max(size, 0))
    if size < 3 or not polygon_halfplanes(polygon, normals, offsets):
        raise FootstepError(None, "degenerate polygon: two consecutive vertices coincide (a sole of zero "
                            "size, or footsteps so far away that their corners round together)")
    return normals, offsets


def two_sole_hull(feet: np.ndarray, length: float, width: float) -> tuple[np.ndarray, np.ndarray]:
    """``(normals, offsets)`` of the hull of the soles ``feet`` (rows ``x, y, yaw``) [m].

    Raises:
        FootstepError: If the hull has two coinciding vertices.
    """
    corners = np.empty((4 * len(feet), 2))
    sole_corners(np.ascontiguousarray(feet, dtype=float), float(length), float(width), corners)
    polygon = np.ascontiguousarray(convex_hull(corners))
    normals, offsets = np.empty((len(polygon), 2)), np.empty(len(polygon))
    if not polygon_halfplanes(polygon, normals, offsets):
        raise FootstepError(None, "degenerate polygon: two consecutive vertices coincide (a sole of zero "
                            "size, or footsteps so far away that their corners round together)")
    return normals, offsets
