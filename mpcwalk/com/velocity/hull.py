"""Half-planes of the convex hull of two sole rectangles, compiled (a double support's polygon).

:func:`sole_pair_hull` gives the same polygon as ``halfplanes(convex_hull(corners))`` of
:mod:`mpcwalk.geometry` (scipy's Qhull), about 40 times faster: a new known pair of feet appears
once a step, and at 50-80 us that hull was the slowest part of those cycles. Andrew's monotone
chain on the eight corners, counter-clockwise from the lowest-``x`` (then lowest-``y``) corner,
collinear corners dropped (the edges of two soles side by side); then the unit outward normals
``(e_y, -e_x) / |e|`` of the edges and the offsets ``n . v`` of their first vertices.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ...errors import FootstepError


@njit(cache=True, nogil=True)
def _cross(o, a, b):  # pragma: no cover - compiled
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


@njit(cache=True, nogil=True)
def hull_rows(points, normals, offsets):  # pragma: no cover - compiled
    """Write the hull's half-planes of ``points`` ``(P, 2)``; returns their number (-1: degenerate)."""
    count = points.shape[0]
    # Sorted by x then y (a stable sort on y, then on x).
    by_y = np.argsort(points[:, 1], kind="mergesort")
    order = by_y[np.argsort(points[by_y, 0], kind="mergesort")]
    chain = np.empty((2 * count, 2))
    size = 0
    for i in range(count):  # lower hull
        p = points[order[i]]
        while size >= 2 and _cross(chain[size - 2], chain[size - 1], p) <= 1e-12:
            size -= 1
        chain[size] = p
        size += 1
    lower = size + 1
    for i in range(count - 2, -1, -1):  # upper hull
        p = points[order[i]]
        while size >= lower and _cross(chain[size - 2], chain[size - 1], p) <= 1e-12:
            size -= 1
        chain[size] = p
        size += 1
    size -= 1  # the last point is the first
    for e in range(size):
        a, b = chain[e], chain[(e + 1) % size]
        nx, ny = b[1] - a[1], -(b[0] - a[0])
        length = math.sqrt(nx * nx + ny * ny)
        if length <= 1e-12:
            return -1
        nx, ny = nx / length, ny / length
        normals[e, 0], normals[e, 1] = nx, ny
        offsets[e] = nx * a[0] + ny * a[1]
    return size


def sole_corners(x: float, y: float, yaw: float, length: float, width: float) -> np.ndarray:
    """``(4, 2)`` corners of a sole rectangle (as :func:`mpcwalk.geometry.sole_rectangle`)."""
    cos, sin = math.cos(yaw), math.sin(yaw)
    half = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]]) * [length / 2, width / 2]
    return half @ np.array([[cos, sin], [-sin, cos]]) + np.array([x, y])


def sole_pair_hull(first: tuple[float, float, float], second: tuple[float, float, float],
                   length: float, width: float) -> tuple[np.ndarray, np.ndarray]:
    """``(normals, offsets)`` of the hull of two soles ``(x, y, yaw)`` of ``length`` x ``width``.

    Raises:
        FootstepError: If the hull is degenerate (soles of zero size).
    """
    points = np.vstack([sole_corners(*first, length, width), sole_corners(*second, length, width)])
    normals, offsets = np.empty((len(points), 2)), np.empty(len(points))
    size = hull_rows(points, normals, offsets)
    if size < 3:
        raise FootstepError(None, "degenerate polygon: the soles' hull has no area (a sole of zero size)")
    return normals[:size], offsets[:size]
