"""The record of a simulation, its summary figures and its NPZ file."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

#: Keys of :attr:`SimulationResult.summary` that others rely on (DESIGN.md).
SUMMARY_KEYS = ("upright", "fall_time", "max_tilt_deg", "com_error_final", "com_error_max",
                "cop_margin_min", "impulse", "generator", "real_time_factor")


@dataclass(frozen=True)
class SimulationResult:
    """Everything recorded at every control cycle (plain numpy arrays: it pickles).

    Attributes:
        time: ``(K,)`` control cycle times [s].
        qpos: ``(K, nq)`` MuJoCo positions: free joint position [m], quaternion ``w x y z``,
            then the joints in MuJoCo order.
        qvel: ``(K, nv)`` MuJoCo velocities.
        joint_names: Joint names in MuJoCo order (``qpos[:, 7:]``).
        com_measured: ``(K, 3)`` simulated CoM [m].
        com_velocity_measured: ``(K, 3)`` simulated CoM velocity [m/s].
        cop_measured: ``(K, 2)`` centre of pressure of all contact forces [m] (NaN: no contact).
        cop_left: ``(K, 2)`` CoP of the left sole [m].
        cop_right: ``(K, 2)`` CoP of the right sole [m].
        force_left: ``(K, 3)`` contact force on the left sole [N].
        force_right: ``(K, 3)`` contact force on the right sole [N].
        com_planned: ``(K, 3)`` the offline plan's CoM [m] (held past its end).
        zmp_planned: ``(K, 2)`` the offline plan's ZMP [m].
        com_commanded: ``(K, 3)`` CoM target of the whole-body IK [m] (the planned CoM in open loop).
        zmp_commanded: ``(K, 2)`` ZMP commanded by the generator and stabilizer [m].
        applied_force: ``(K, 3)`` push force on the trunk [N].
        tilt: ``(K,)`` tilt of the root body [rad].
        support: ``(K,)`` planned support (``double``, ``left``, ``right``).
        cop_margin: ``(K,)`` signed distance of the CoP to the support polygon of the loaded feet
            at their planned poses [m] (:func:`mpcwalk.sim.recorder.support_margins`).
        left_foot: ``(K, 6)`` planned left sole pose. right_foot: ``(K, 6)`` planned right sole.
        polygons: Planned support polygon of every sample, as phase index ``phase_index`` into
            ``phase_polygons``.
        summary: The figures of :data:`SUMMARY_KEYS` and a few more.
        timings: Per-cycle wall times [s] of ``generator``, ``ik``, ``physics``, ``total``.
    """

    time: np.ndarray
    qpos: np.ndarray
    qvel: np.ndarray
    joint_names: tuple[str, ...]
    com_measured: np.ndarray
    com_velocity_measured: np.ndarray
    cop_measured: np.ndarray
    cop_left: np.ndarray
    cop_right: np.ndarray
    force_left: np.ndarray
    force_right: np.ndarray
    com_planned: np.ndarray
    zmp_planned: np.ndarray
    com_commanded: np.ndarray
    zmp_commanded: np.ndarray
    applied_force: np.ndarray
    tilt: np.ndarray
    support: np.ndarray
    cop_margin: np.ndarray
    left_foot: np.ndarray
    right_foot: np.ndarray
    phase_index: np.ndarray
    phase_polygons: tuple[np.ndarray, ...]
    robot: str
    summary: dict[str, Any] = field(default_factory=dict)
    timings: dict[str, np.ndarray] = field(default_factory=dict, compare=False)

    @property
    def sample_count(self) -> int:
        """Number of control cycles recorded."""
        return len(self.time)

    def polygon(self, k: int) -> np.ndarray:
        """Planned support polygon ``(M, 2)`` of cycle ``k`` [m]."""
        return self.phase_polygons[int(self.phase_index[k])]

    def save_npz(self, path: str | Path) -> Path:
        """Write the arrays (and the summary as JSON text) to an ``.npz`` file."""
        path = Path(path)
        np.savez(path, t=self.time, qpos=self.qpos, qvel=self.qvel,
                 joint_names=np.array(self.joint_names), com_measured=self.com_measured,
                 com_velocity_measured=self.com_velocity_measured, cop_measured=self.cop_measured,
                 cop_left=self.cop_left, cop_right=self.cop_right, force_left=self.force_left,
                 force_right=self.force_right, com_planned=self.com_planned,
                 zmp_planned=self.zmp_planned, com_commanded=self.com_commanded,
                 zmp_commanded=self.zmp_commanded, applied_force=self.applied_force,
                 tilt=self.tilt, support=self.support.astype(str), cop_margin=self.cop_margin,
                 left_foot=self.left_foot, right_foot=self.right_foot,
                 phase_index=self.phase_index, robot=self.robot,
                 summary=json.dumps(self.summary))
        return path
