"""The output of a CoM generator, and its CSV and NPZ files.

CSV columns (a header row, one row per sample, SI units, world frame)::

    t, com_x, com_y, com_z, com_vx, com_vy, com_ax, com_ay, zmp_ref_x, zmp_ref_y, zmp_x, zmp_y,
    left_x, left_y, left_z, left_yaw, right_x, right_y, right_z, right_yaw, support

``zmp_x, zmp_y`` is the cart-table ZMP ``com - com_height / g * com_acc``; ``support`` is
``double``, or ``left`` / ``right`` for single support on that foot; yaw in radians. The NPZ file
holds the same data as arrays, plus the jerk, the full foot poses and the parameters.
"""

from __future__ import annotations

import csv
import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from .errors import ReferenceMismatch
from .output import atomic_path, check_suffix
from .params import WalkingParameters


class SampledReference(Protocol):
    """What a trajectory takes from its ZMP reference (:class:`mpcwalk.steps.reference.ZmpReference`).

    The trajectory is a root value of the data flow: it names the reference's fields here instead
    of importing the footstep stage, which sits above it.
    """

    params: WalkingParameters
    time: np.ndarray
    zmp: np.ndarray
    left_foot: np.ndarray
    right_foot: np.ndarray
    support: np.ndarray
    schedule: Any

    @property
    def sample_count(self) -> int:
        """Number of samples."""


CSV_COLUMNS = (
    "t", "com_x", "com_y", "com_z", "com_vx", "com_vy", "com_ax", "com_ay",
    "zmp_ref_x", "zmp_ref_y", "zmp_x", "zmp_y",
    "left_x", "left_y", "left_z", "left_yaw", "right_x", "right_y", "right_z", "right_yaw",
    "support",
)


@dataclass(frozen=True)
class WalkTrajectory:
    """CoM, ZMP and feet of a walk, one row per sampling period.

    Attributes:
        time: ``(K,)`` sample times [s].
        com_position: ``(K, 3)`` CoM position [m], world frame (z is the constant CoM height).
        com_velocity: ``(K, 3)`` CoM velocity [m/s].
        com_acceleration: ``(K, 3)`` CoM acceleration [m/s^2].
        jerk: ``(K, 2)`` horizontal CoM jerk applied from sample k to k+1 [m/s^3].
        zmp_reference: ``(K, 2)`` ZMP reference [m], world frame.
        zmp: ``(K, 2)`` cart-table ZMP ``c - z_c / g * c''`` [m], world frame.
        left_foot: ``(K, 6)`` left sole pose ``x, y, z, roll, pitch, yaw`` [m, rad].
        right_foot: ``(K, 6)`` right sole pose.
        support: ``(K,)`` ``'double'``, ``'left'`` or ``'right'``.
        params: The walking parameters.
        generator: Name of the generator that produced it (``preview`` or ``qp``).
        diagnostics: Generator-specific figures (solve times, statuses, fallbacks).
    """

    time: np.ndarray
    com_position: np.ndarray
    com_velocity: np.ndarray
    com_acceleration: np.ndarray
    jerk: np.ndarray
    zmp_reference: np.ndarray
    zmp: np.ndarray
    left_foot: np.ndarray
    right_foot: np.ndarray
    support: np.ndarray
    params: WalkingParameters
    generator: str = "preview"
    diagnostics: dict[str, Any] = field(default_factory=dict, compare=False)

    @classmethod
    def from_states(
        cls,
        reference: SampledReference,
        states: np.ndarray,
        jerks: np.ndarray,
        generator: str,
        diagnostics: dict[str, Any] | None = None,
    ) -> WalkTrajectory:
        """Assemble a trajectory from cart-table states sampled with a reference.

        Args:
            reference: The ZMP reference (times, feet, support labels, parameters).
            states: ``(K, 3, 2)`` states ``[c, c', c'']`` of the x and y axes at every sample.
            jerks: ``(K, 2)`` jerks applied from each sample to the next [m/s^3].
            generator: Name of the generator.
            diagnostics: Generator-specific figures.

        Raises:
            ReferenceMismatch: If ``states`` or ``jerks`` do not have one row per sample.
        """
        params = reference.params
        count = reference.sample_count
        for name, array in (("states", states), ("jerks", jerks)):
            if len(array) != count:
                raise ReferenceMismatch(f"sample_count of {name}", len(array), count)
        height = np.full((count, 1), params.com_height)
        zeros = np.zeros((count, 1))
        zmp = states[:, 0, :] - params.zmp_to_com_ratio * states[:, 2, :]
        return cls(
            time=reference.time,
            com_position=np.hstack([states[:, 0, :], height]),
            com_velocity=np.hstack([states[:, 1, :], zeros]),
            com_acceleration=np.hstack([states[:, 2, :], zeros]),
            jerk=np.asarray(jerks, dtype=float),
            zmp_reference=reference.zmp,
            zmp=zmp,
            left_foot=reference.left_foot,
            right_foot=reference.right_foot,
            support=reference.support,
            params=params,
            generator=generator,
            diagnostics=dict(diagnostics or {}),
        )

    @property
    def sample_count(self) -> int:
        """Number of samples."""
        return len(self.time)

    @property
    def zmp_tracking_error(self) -> np.ndarray:
        """``(K,)`` distance between the ZMP and its reference [m]."""
        return np.linalg.norm(self.zmp - self.zmp_reference, axis=1)

    def rows(self) -> list[list[Any]]:
        """The CSV rows (without header)."""
        columns = [
            self.time, *self.com_position.T, *self.com_velocity[:, :2].T,
            *self.com_acceleration[:, :2].T, *self.zmp_reference.T, *self.zmp.T,
            *self.left_foot[:, [0, 1, 2, 5]].T, *self.right_foot[:, [0, 1, 2, 5]].T,
        ]
        numbers = np.column_stack(columns)
        return [[*map(repr, map(float, row)), label] for row, label in zip(numbers, self.support)]

    def to_csv(self, path: str | Path) -> None:
        """Write the CSV file (columns in :data:`CSV_COLUMNS`), atomically (:mod:`mpcwalk.output`)."""
        with atomic_path(path) as temporary, open(temporary, "w", newline="") as stream:
            writer = csv.writer(stream)
            writer.writerow(CSV_COLUMNS)
            writer.writerows(self.rows())

    def to_npz(self, path: str | Path) -> None:
        """Write all arrays and the parameters (as JSON) to an ``.npz`` file, atomically."""
        with atomic_path(path) as temporary:
            self._write_npz(temporary)

    def _write_npz(self, path: Path) -> None:
        np.savez(
            path,
            t=self.time, com=self.com_position, com_velocity=self.com_velocity,
            com_acceleration=self.com_acceleration, jerk=self.jerk, zmp_ref=self.zmp_reference,
            zmp=self.zmp, left_foot=self.left_foot, right_foot=self.right_foot,
            support=self.support.astype(str), generator=self.generator,
            params=json.dumps(asdict(self.params)),
        )

    def save(self, path: str | Path) -> None:
        """Write to CSV or NPZ according to the file's extension.

        Raises:
            OutputError: If the extension is neither ``.csv`` nor ``.npz``, or the folder cannot be
                written.
        """
        path = check_suffix(path, (".csv", ".npz"), "trajectory file")
        if path.suffix.lower() == ".npz":
            self.to_npz(path)
        else:
            self.to_csv(path)


def read_csv(path: str | Path) -> dict[str, np.ndarray]:
    """Read a trajectory CSV into columns (floats, and ``support`` as strings)."""
    with open(path, newline="") as stream:
        reader = csv.DictReader(stream)
        rows = list(reader)
    columns = {name: [row[name] for row in rows] for name in reader.fieldnames or []}
    return {
        name: np.array(values) if name == "support" else np.array(values, dtype=float)
        for name, values in columns.items()
    }
