"""Accumulates the control cycles of a simulation into a :class:`SimulationResult`."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..geometry import convex_hull, signed_distance_inside, sole_rectangle
from .measurement import CONTACT_FORCE_THRESHOLD, Measurement
from .model import SimModel, mujoco_module
from .result import SimulationResult


def support_polygon(left: np.ndarray | None, right: np.ndarray | None, length: float,
                    width: float) -> np.ndarray:
    """Convex hull of the sole rectangles of the feet given (``x, y, z, roll, pitch, yaw`` poses)."""
    corners = [sole_rectangle(foot[0], foot[1], foot[5], length, width)
               for foot in (left, right) if foot is not None]
    return corners[0] if len(corners) == 1 else convex_hull(np.vstack(corners))


def support_margins(cop: np.ndarray, force_left: np.ndarray, force_right: np.ndarray,
                    left_foot: np.ndarray, right_foot: np.ndarray, length: float,
                    width: float) -> np.ndarray:
    """Signed distance [m] of the CoP to the support polygon of the loaded feet at their planned poses.

    A foot is loaded when its vertical force exceeds :data:`CONTACT_FORCE_THRESHOLD`; the polygon
    is its planned sole rectangle, or the hull of both. NaN without contact.
    """
    margins = np.full(len(cop), np.nan)
    for k in range(len(cop)):
        on_left, on_right = force_left[k] > CONTACT_FORCE_THRESHOLD, force_right[k] > CONTACT_FORCE_THRESHOLD
        if not (on_left or on_right) or not np.all(np.isfinite(cop[k])):
            continue
        polygon = support_polygon(left_foot[k] if on_left else None, right_foot[k] if on_right else None,
                                  length, width)
        margins[k] = signed_distance_inside(cop[k], polygon)
    return margins


class Recorder:
    """Preallocated arrays of every control cycle.

    Args:
        cycles: Largest number of cycles.
        model: The simulated model.
        reference: The walk's ZMP reference (feet, support, polygons).
        planned: The offline plan (a :class:`~mpcwalk.trajectory.WalkTrajectory`).
    """

    def __init__(self, cycles: int, model: SimModel, reference: Any, planned: Any):
        mujoco = mujoco_module()
        self.model, self.reference, self.planned = model, reference, planned
        nq, nv = model.model.nq, model.model.nv
        self.count = 0
        self.arrays = {
            "time": np.zeros(cycles), "qpos": np.zeros((cycles, nq)), "qvel": np.zeros((cycles, nv)),
            "com_measured": np.zeros((cycles, 3)), "com_velocity_measured": np.zeros((cycles, 3)),
            "cop_measured": np.zeros((cycles, 2)), "cop_left": np.zeros((cycles, 2)),
            "cop_right": np.zeros((cycles, 2)), "force_left": np.zeros((cycles, 3)),
            "force_right": np.zeros((cycles, 3)), "com_commanded": np.zeros((cycles, 3)),
            "zmp_commanded": np.zeros((cycles, 2)), "applied_force": np.zeros((cycles, 3)),
            "tilt": np.zeros(cycles), "timings": np.zeros((cycles, 4)),
        }
        self.joint_names = tuple(
            mujoco.mj_id2name(model.model, mujoco.mjtObj.mjOBJ_JOINT, j)
            for j in range(model.model.njnt) if model.model.jnt_type[j] != mujoco.mjtJoint.mjJNT_FREE)

    def add(self, k: int, reading: Measurement, com_target: np.ndarray,
            zmp_command: np.ndarray, force: np.ndarray, timings: tuple[float, ...]) -> None:
        """Record cycle ``k``: the reading taken at its start and the commands it sent."""
        a = self.arrays
        a["time"][k] = reading.time
        a["com_measured"][k] = reading.com_in_world
        a["com_velocity_measured"][k] = reading.com_velocity_in_world
        a["cop_measured"][k] = reading.cop_in_world
        a["cop_left"][k] = reading.cop_left_in_world
        a["cop_right"][k] = reading.cop_right_in_world
        a["force_left"][k] = reading.force_left_in_world
        a["force_right"][k] = reading.force_right_in_world
        a["tilt"][k] = reading.tilt
        a["com_commanded"][k] = com_target
        a["zmp_commanded"][k] = zmp_command
        a["applied_force"][k] = force
        a["timings"][k] = timings
        self.count = k + 1

    def state(self, k: int, data: Any) -> None:
        """Record the simulator's state at the start of cycle ``k`` (when it is measured)."""
        self.arrays["qpos"][k] = data.qpos
        self.arrays["qvel"][k] = data.qvel

    def result(self, robot: str, generator: str, fall_time: float | None, impulse: float,
               wall_time: float) -> SimulationResult:
        """The result of the cycles recorded so far."""
        n = self.count
        a = {key: value[:n] for key, value in self.arrays.items()}
        ref, planned = self.reference, self.planned
        last = ref.sample_count - 1
        rows = np.minimum(np.arange(n), last)
        phase_index = ref.phase_index[rows]
        polygons = tuple(phase.polygon for phase in ref.schedule.phases)
        margins = support_margins(a["cop_measured"], a["force_left"][:, 2], a["force_right"][:, 2],
                                  ref.left_foot[rows], ref.right_foot[rows], ref.params.foot_length,
                                  ref.params.foot_width)
        upright_until = n if fall_time is None else int(np.searchsorted(a["time"], fall_time))
        com_planned, zmp_planned = planned.com_position[rows], planned.zmp[rows]
        error = np.linalg.norm(a["com_measured"][:, :2] - com_planned[:, :2], axis=1)
        simulated = float(a["time"][-1] - a["time"][0] + (a["time"][1] - a["time"][0])) if n > 1 else 0.0
        final_target = planned.com_position[-1, :2]
        summary = {
            "upright": fall_time is None,
            "fall_time": fall_time,
            "max_tilt_deg": float(np.degrees(a["tilt"].max())) if n else 0.0,
            "com_error_final": float(np.linalg.norm(a["com_measured"][-1, :2] - final_target)),
            "com_error_max": float(error.max()),
            "cop_margin_min": float(np.nanmin(margins[:upright_until])) if np.any(
                np.isfinite(margins[:upright_until])) else math.nan,
            "impulse": float(impulse),
            "generator": generator,
            "real_time_factor": simulated / wall_time if wall_time > 0 else math.inf,
            "robot": robot,
            "duration": simulated,
            "wall_time": wall_time,
            "cycles": n,
        }
        timings = dict(zip(("generator", "ik", "physics", "total"), a.pop("timings").T, strict=True))
        return SimulationResult(
            joint_names=self.joint_names, com_planned=com_planned, zmp_planned=zmp_planned,
            support=ref.support[rows], cop_margin=margins, left_foot=ref.left_foot[rows],
            right_foot=ref.right_foot[rows], phase_index=phase_index, phase_polygons=polygons,
            robot=robot, summary=summary, timings=timings, **a)
