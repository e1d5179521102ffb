"""The shared part of the condensed QP back ends: the previous solution, shifted, as a warm start."""

from __future__ import annotations

import numpy as np

from .condensed import CondensedQp
from .params import CostKind, QpParameters
from .problem import CycleData
from .solution import QpSolution


class CondensedBackend:
    """Shared part of the condensed back ends: the shifted previous solution.

    Args:
        condensed: The condensed QP builder.
        qp_params: Settings.
    """

    name = "condensed"

    def __init__(self, condensed: CondensedQp, qp_params: QpParameters):
        self.condensed = condensed
        self.qp_params = qp_params
        self._previous: QpSolution | None = None
        self._keys = np.zeros(0, dtype=int)
        self._sorted: tuple[np.ndarray, np.ndarray] = (self._keys, np.zeros(0))
        self._keys_of: tuple | None = None  # (cycle, its row keys)

    def reset(self) -> None:
        """Forget the previous solution (the next solve is cold)."""
        self._previous = None

    def guess(self, cycle: CycleData) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """Previous solution shifted by one MPC period, or None.

        Decision variables move one period earlier (the last jerk is repeated, the last jerk
        increment is zero). Multipliers follow their row: a ZMP row is matched by its absolute
        sample and edge (zero for new rows), acceleration rows move one period, terminal rows
        are kept.
        """
        previous = self._previous
        if previous is None:
            return None
        old_x = previous.x
        n = len(old_x) // 2
        x = np.empty_like(old_x)
        x[: n - 1], x[n: 2 * n - 1] = old_x[1:n], old_x[n + 1:]
        if self.condensed.cost.kind is CostKind.HERDT:
            x[n - 1], x[2 * n - 1] = old_x[n - 1], old_x[2 * n - 1]
        else:
            x[n - 1], x[2 * n - 1] = 0.0 * old_x[n - 1], 0.0 * old_x[2 * n - 1]
        if not self.condensed.constrained:
            return x, previous.y.copy(), previous.z.copy()
        keys = self._row_keys(cycle)
        old_count, old_z = len(self._keys), previous.z
        z = np.empty(len(keys) + len(old_z) - old_count)
        z_zmp = z[: len(keys)]
        z_zmp[:] = 0.0
        if old_count:
            sorted_keys, sorted_z = self._sorted
            where = np.searchsorted(sorted_keys, keys)
            np.minimum(where, old_count - 1, out=where)
            found = (sorted_keys[where] == keys) & (keys >= 0)
            z_zmp[found] = sorted_z[where][found]
        rest = z[len(keys):]
        rest[:] = old_z[old_count:]
        if self.condensed.bounds_acceleration:
            n = self.condensed.pred.period_count
            blocks = rest[: 2 * n].reshape(2, n)
            blocks[:, :-1] = old_z[old_count: old_count + 2 * n].reshape(2, n)[:, 1:]
            blocks[:, -1] = 0.0
        return x, previous.y.copy(), z

    def _row_keys(self, cycle: CycleData) -> np.ndarray:
        """``sample * E + edge`` of every ZMP row, -1 for padding rows (cached for one cycle)."""
        if self._keys_of is not None and self._keys_of[0] is cycle:
            return self._keys_of[1]
        edges = cycle.normals.shape[1]
        keys = ((cycle.sample + cycle.constraint_steps)[:, None] * edges + np.arange(edges)).ravel()
        keys = np.where(np.isfinite(cycle.offsets).ravel(), keys, -1)
        self._keys_of = (cycle, keys)
        return keys

    def _keep(self, cycle: CycleData, solution: QpSolution) -> QpSolution:
        self._previous = solution
        if self.condensed.constrained:
            self._keys = keys = self._row_keys(cycle)
            order = np.argsort(keys)
            self._sorted = (keys[order], solution.z[: len(keys)][order])
        else:
            self._keys = np.zeros(0, int)
        self._keys_of = None
        return solution
