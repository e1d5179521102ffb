"""The support polygon of two known soles: scipy's hull of their corners, in half-planes.

A double support with both feet down is the convex hull of the two sole rectangles. The hull is
scipy's Qhull (:func:`mpcwalk.geometry.convex_hull`); the corners and the half-plane form
(:func:`mpcwalk.geometry.halfplanes`: unit outward normal ``(e_y, -e_x) / |e|`` of every
counter-clockwise edge ``e``, offset ``n . v`` at its first vertex) are computed by small compiled
kernels, which on the walk's new-step cycles cost a few microseconds against about 80 (numpy's
per-call overhead on 8 points, caches cold).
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
