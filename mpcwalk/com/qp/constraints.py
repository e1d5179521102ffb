"""Support-polygon constraints on the predicted ZMP, and terminal conditions.

Every support polygon is turned into half-planes ``n_e^T p <= d_e`` with unit outward normals
(:func:`mpcwalk.geometry.halfplanes`): the support foot's rectangle rotated by its yaw in single
support, the convex hull of both soles in double support. Shrinking a polygon by a margin
``delta`` replaces ``d_e`` by ``d_e - delta``. At a constrained fine step ``j`` the ZMP of both
axes is linear in the jerks, so each edge gives one row coupling x and y:

.. math::

    n_{e,x} (C\\Gamma_j) u_x + n_{e,y} (C\\Gamma_j) u_y
        \\le d_e - \\delta - n_e^T (C A_T^j) x(k)

Polygons are padded to ``E`` edges with rows ``0 <= +inf`` so that the number of rows does not
depend on the phase, and the solver workspace keeps its size from cycle to cycle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...errors import NoSolutionFound
from ...geometry import halfplanes
from ...steps.reference import ZmpReference
from .params import TerminalCondition
from .problem import CycleData, Prediction

#: Largest number of edges of a support polygon (hull of two rectangles).
MAX_EDGES = 8


def phase_halfplanes(polygon: np.ndarray, index: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Unit outward normals ``(e, 2)`` and offsets ``(e,)`` [m] of one phase's polygon.

    Args:
        polygon: ``(e, 2)`` counter-clockwise vertices [m].
        index: The phase's index, for the error.

    Raises:
        NoSolutionFound: With status ``DEGENERATE_POLYGON`` if the polygon has coincident
            vertices or no area.
    """
    polygon = np.asarray(polygon, dtype=float)
    try:
        normals, offsets = halfplanes(polygon)
    except ValueError as error:
        raise NoSolutionFound("DEGENERATE_POLYGON", None, polygon, f"phase {index}: {error}") from error
    area = 0.5 * np.sum(polygon[:, 0] * np.roll(polygon[:, 1], -1)
                        - np.roll(polygon[:, 0], -1) * polygon[:, 1])
    if len(polygon) < 3 or area <= 1e-12:
        raise NoSolutionFound("DEGENERATE_POLYGON", None, polygon,
                              f"phase {index}: support polygon has no area or is not "
                              f"counter-clockwise (area {area:.3g} m^2)")
    return normals, offsets


@dataclass(frozen=True)
class PolygonTable:
    """Half-planes of the support polygon of every sample of a reference.

    Attributes:
        normals: ``(P, E, 2)`` unit outward normals of every phase's polygon (zero when unused).
        offsets: ``(P, E)`` offsets [m] (``+inf`` when unused), not shrunk.
        phase_index: ``(K,)`` phase of every sample.
    """

    normals: np.ndarray
    offsets: np.ndarray
    phase_index: np.ndarray

    @property
    def edge_count(self) -> int:
        """Number ``E`` of rows per polygon."""
        return self.normals.shape[1]

    @classmethod
    def from_reference(cls, reference: ZmpReference, edge_count: int | None = None) -> PolygonTable:
        """Half-planes of every phase of ``reference``.

        Args:
            reference: The ZMP reference and its schedule.
            edge_count: Rows per polygon; the largest vertex count of the schedule if None.

        Raises:
            NoSolutionFound: With status ``DEGENERATE_POLYGON`` if a polygon has coincident
                vertices, no area, or more than ``edge_count`` edges.
        """
        phases = reference.schedule.phases
        planes = [phase_halfplanes(phase.polygon, index) for index, phase in enumerate(phases)]
        return cls.from_planes(planes, reference.phase_index, edge_count,
                               [phase.polygon for phase in phases])

    @classmethod
    def from_planes(cls, planes: list[tuple[np.ndarray, np.ndarray]], phase_index: np.ndarray,
                    edge_count: int | None = None,
                    polygons: list[np.ndarray] | None = None) -> PolygonTable:
        """The table of per-phase half-planes ``(normals (e, 2), offsets (e,))``, padded to ``E``.

        Raises:
            NoSolutionFound: With status ``DEGENERATE_POLYGON`` if a polygon has more than
                ``edge_count`` edges.
        """
        count = edge_count or max(len(o) for _, o in planes)
        all_normals = np.zeros((len(planes), count, 2))
        all_offsets = np.full((len(planes), count), np.inf)
        for index, (normals, offsets) in enumerate(planes):
            if len(offsets) > count:
                polygon = None if polygons is None else polygons[index]
                raise NoSolutionFound("DEGENERATE_POLYGON", None, polygon,
                                      f"phase {index}: {len(offsets)} edges > {count}")
            all_normals[index, : len(offsets)] = normals
            all_offsets[index, : len(offsets)] = offsets
        return cls(all_normals, all_offsets, np.asarray(phase_index))

    def at(self, samples: np.ndarray, margin: float) -> tuple[np.ndarray, np.ndarray]:
        """Normals ``(S, E, 2)`` and offsets ``(S, E)`` shrunk by ``margin`` [m] at ``samples``.

        Samples past the end of the reference get the last polygon.
        """
        phases = self.phase_index[np.minimum(samples, len(self.phase_index) - 1)]
        return self.normals[phases], self.offsets[phases] - margin


@dataclass(frozen=True)
class ConstraintMaps:
    """The prediction in terms of the decision variables ``v`` (``u = T v + t_0 u_{-1}``).

    Attributes:
        zmp_state: ``(N m, 3)`` ``C A_T^j``.
        zmp_input: ``(N m, N)`` ``C Gamma_j T``.
        zmp_previous: ``(N m,)`` ``C Gamma_j t_0``.
        end_state: ``(3, 3)`` ``A_T^{N m}``.
        end_input: ``(3, N)`` ``Gamma_{N m} T``.
        end_previous: ``(3,)`` ``Gamma_{N m} t_0``.
        acceleration_state: ``(N, 3)`` CoM acceleration row of ``A_T^{i m}``, ``i = 1 .. N``.
        acceleration_input: ``(N, N)`` the same of ``Gamma_{i m} T``.
        acceleration_previous: ``(N,)`` the same of ``Gamma_{i m} t_0``.
    """

    zmp_state: np.ndarray
    zmp_input: np.ndarray
    zmp_previous: np.ndarray
    end_state: np.ndarray
    end_input: np.ndarray
    end_previous: np.ndarray
    acceleration_state: np.ndarray
    acceleration_input: np.ndarray
    acceleration_previous: np.ndarray

    @classmethod
    def build(cls, pred: Prediction, input_matrix: np.ndarray, previous_input: np.ndarray):
        """From the prediction and the change of variables ``(T, t_0)``."""
        gamma_end = pred.state_from_input[-1]
        rows = pred.mpc_steps - 1
        acc_gamma = pred.state_from_input[rows, 2, :]
        return cls(pred.zmp_from_state, pred.zmp_from_input @ input_matrix,
                   pred.zmp_from_input @ previous_input, pred.state_from_state[-1],
                   gamma_end @ input_matrix, gamma_end @ previous_input,
                   pred.state_from_state[rows, 2, :], acc_gamma @ input_matrix,
                   acc_gamma @ previous_input)

    def free_state(self, cycle: CycleData) -> np.ndarray:
        """``(3, 2)`` end state with ``v = 0``."""
        return self.end_state @ cycle.com_state + (self.end_previous[:, None] * cycle.previous_jerk)


def zmp_rows(maps: ConstraintMaps, cycle: CycleData) -> tuple[np.ndarray, np.ndarray]:
    """Rows ``C z <= u`` keeping the predicted ZMP inside the polygons at ``constraint_steps``.

    Returns:
        ``C`` of shape ``(S E, 2 N)`` and ``u`` of shape ``(S E,)``.
    """
    rows = cycle.constraint_steps - 1
    zmp_input = maps.zmp_input[rows]  # (S, N)
    free_zmp = (maps.zmp_state[rows] @ cycle.com_state
                + (maps.zmp_previous[rows][:, None] * cycle.previous_jerk))  # (S, 2)
    normals = cycle.normals
    matrix = np.concatenate(
        [normals[:, :, 0, None] * zmp_input[:, None, :], normals[:, :, 1, None] * zmp_input[:, None, :]],
        axis=2,
    ).reshape(-1, 2 * zmp_input.shape[1])
    bound = cycle.offsets - np.einsum("sed,sd->se", normals, free_zmp)
    return matrix, bound.reshape(-1)


def acceleration_rows(maps: ConstraintMaps, cycle: CycleData):
    """Rows ``l <= C z <= u`` bounding ``|c''|`` of both axes at the MPC samples.

    Returns:
        ``C`` of shape ``(2 N, 2 N)`` (x rows, then y rows), ``l`` and ``u`` of shape ``(2 N,)``.
    """
    n = maps.acceleration_input.shape[1]
    matrix = np.zeros((2 * n, 2 * n))
    matrix[:n, :n] = matrix[n:, n:] = maps.acceleration_input
    free = (maps.acceleration_state @ cycle.com_state
            + (maps.acceleration_previous[:, None] * cycle.previous_jerk)).T.reshape(-1)
    limit = cycle.acceleration_limit
    return matrix, -limit - free, limit - free


def terminal_rows(maps: ConstraintMaps, cycle: CycleData, terminal: TerminalCondition,
                  omega: float):
    """Terminal condition on the state at the end of the horizon.

    Args:
        maps: Prediction in the decision variables.
        cycle: The cycle data.
        terminal: Which condition.
        omega: ``sqrt(g / z_c)`` [1/s] of the capture point ``c + c' / omega``.

    Returns:
        ``(A, b, C, u)``: equality rows ``A z = b`` and inequality rows ``C z <= u``.
    """
    n = maps.end_input.shape[1]
    gamma, free = maps.end_input, maps.free_state(cycle)
    empty = (np.zeros((0, 2 * n)), np.zeros(0))
    if terminal is TerminalCondition.STOP:
        rows = np.zeros((4, 2 * n))
        rows[0:2, :n] = gamma[1:3]
        rows[2:4, n:] = gamma[1:3]
        return rows, -free[1:3].T.reshape(-1), *empty
    if terminal is TerminalCondition.CAPTURE_POINT:
        dcm = np.array([1.0, 1.0 / omega, 0.0])
        row, free_dcm = dcm @ gamma, dcm @ free
        normals = cycle.terminal_normals
        matrix = np.hstack([normals[:, :1] * row, normals[:, 1:] * row])
        return *empty, matrix, cycle.terminal_offsets - normals @ free_dcm
    return *empty, *empty

