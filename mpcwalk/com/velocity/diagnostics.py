"""Per-cycle figures of a velocity walk, as the trajectory's ``diagnostics``."""

from __future__ import annotations

from typing import Any

import numpy as np

from .params import VelocityQpParameters

#: Cycle record key -> diagnostics key.
_ARRAYS = {"cycle_time": "cycle_times", "build_time": "build_times", "solve_time": "solve_times",
           "iterations": "iterations", "active_rows": "active_rows", "rows": "rows",
           "footstep_variables": "footstep_variables", "stop_deferred": "stop_deferred",
           "fine_sampling": "fine_sampling"}


def cycle_diagnostics(cycles: list[dict[str, Any]], qp: VelocityQpParameters,
                      samples_per_cycle: int) -> dict[str, Any]:
    """The diagnostics of a walk's cycles.

    Returns:
        ``cycle_times``, ``build_times``, ``solve_times`` [s], ``iterations``, ``active_rows``,
        ``rows``, ``footstep_variables`` (arrays, one entry per cycle), ``statuses``,
        ``commands`` and the settings (solver, period, horizon, weights).
    """
    diagnostics: dict[str, Any] = {plural: np.array([c[key] for c in cycles])
                                   for key, plural in _ARRAYS.items()}
    diagnostics["statuses"] = [c["status"] for c in cycles]
    diagnostics["commands"] = np.array([c["command"] for c in cycles])
    diagnostics.update({
        "cycle_samples": np.arange(len(cycles)) * samples_per_cycle,
        "samples_per_cycle": samples_per_cycle, "solver": qp.solver, "period": qp.period,
        "horizon_time": qp.horizon_time,
        "weights": {"velocity": qp.velocity_weight, "forward_velocity": qp.forward_velocity_weight,
                    "lateral_velocity": qp.lateral_velocity_weight,
                    "zmp_centering": qp.zmp_centering_weight, "jerk": qp.jerk_weight,
                    "stop_centering": qp.stop_centering_weight,
                    "stop_position": qp.stop_position_weight},
    })
    return diagnostics
