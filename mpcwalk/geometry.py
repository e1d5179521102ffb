"""Planar geometry of soles and support polygons (world frame, x forward, y left).

Polygons are ``(M, 2)`` arrays of vertices in counter-clockwise order. A convex polygon is also
described by half-planes ``normals @ p <= offsets`` with unit outward normals, the form the QP
uses. Convex hulls come from :class:`scipy.spatial.ConvexHull`.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull

from .errors import FootstepError


def rotation_2d(yaw: float) -> np.ndarray:
    """Rotation matrix of angle ``yaw`` [rad] about the vertical axis, as a 2x2 array."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s], [s, c]])


def sole_rectangle(x: float, y: float, yaw: float, length: float, width: float) -> np.ndarray:
    """Corners of a sole rectangle centred at ``(x, y)`` and rotated by ``yaw``.

    Args:
        x: Centre abscissa in the world frame [m].
        y: Centre ordinate in the world frame [m].
        yaw: Heading of the foot [rad].
        length: Rectangle size along the foot x axis [m].
        width: Rectangle size along the foot y axis [m].

    Returns:
        ``(4, 2)`` corners in counter-clockwise order, world frame.
    """
    half = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]], dtype=float) * [length / 2, width / 2]
    return half @ rotation_2d(yaw).T + np.array([x, y])


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Vertices of the convex hull of ``points`` in counter-clockwise order (scipy Qhull)."""
    points = np.asarray(points, dtype=float)
    hull = ConvexHull(points)
    return points[hull.vertices]  # scipy returns 2-D hull vertices counter-clockwise


def halfplanes(polygon: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Half-plane form ``normals @ p <= offsets`` of a convex counter-clockwise polygon.

    Args:
        polygon: ``(M, 2)`` vertices, counter-clockwise.

    Returns:
        ``(normals, offsets)`` with unit outward normals ``(M, 2)`` and offsets ``(M,)`` [m].
    """
    polygon = np.asarray(polygon, dtype=float)
    edges = np.roll(polygon, -1, axis=0) - polygon
    normals = np.column_stack([edges[:, 1], -edges[:, 0]])
    lengths = np.linalg.norm(normals, axis=1)
    if np.any(lengths <= 1e-12):
        raise FootstepError(None, "degenerate polygon: two consecutive vertices coincide (a sole of zero "
                            "size, or footsteps so far away that their corners round together)")
    normals /= lengths[:, None]
    offsets = np.einsum("ij,ij->i", normals, polygon)
    return normals, offsets


def signed_distance_inside(point: np.ndarray, polygon: np.ndarray) -> float | np.ndarray:
    """Signed distance from point(s) to the boundary of a convex polygon, positive inside [m].

    Inside, it is the exact distance to the nearest edge. Outside, it is minus the largest
    half-plane violation, a lower bound on the true distance that is exact near an edge.

    Args:
        point: ``(2,)`` or ``(K, 2)`` points, world frame [m].
        polygon: ``(M, 2)`` counter-clockwise vertices [m].

    Returns:
        A float for one point, an ``(K,)`` array for several.
    """
    normals, offsets = halfplanes(polygon)
    point = np.asarray(point, dtype=float)
    margins = offsets - point @ normals.T
    return margins.min(axis=-1)


def polygons_overlap(first: np.ndarray, second: np.ndarray, tolerance: float = 0.0) -> bool:
    """Whether two convex polygons intersect (separating-axis test).

    Args:
        first: ``(M, 2)`` counter-clockwise vertices.
        second: ``(L, 2)`` counter-clockwise vertices.
        tolerance: Gap [m] below which the polygons count as overlapping.

    Returns:
        True if no edge normal of either polygon separates them by more than ``tolerance``.
    """
    for polygon in (first, second):
        normals, _ = halfplanes(polygon)
        a = np.asarray(first) @ normals.T
        b = np.asarray(second) @ normals.T
        separated = (a.max(axis=0) + tolerance <= b.min(axis=0)) | (
            b.max(axis=0) + tolerance <= a.min(axis=0)
        )
        if np.any(separated):
            return False
    return True
