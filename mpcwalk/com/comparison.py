"""The figures of ``mpcwalk compare``: two trajectories of the same reference side by side."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..geometry import signed_distance_inside
from ..steps.reference import ZmpReference
from ..trajectory import WalkTrajectory
from .consistency import check_trajectory_matches


def zmp_margin(trajectory: WalkTrajectory, reference: ZmpReference) -> np.ndarray:
    """``(K,)`` signed distance [m] from the ZMP to its support polygon's boundary, positive inside.

    Raises:
        ReferenceMismatch: Unless the trajectory was sampled on this reference (same samples,
            same model).
    """
    check_trajectory_matches(trajectory, reference)
    margins = np.empty(trajectory.sample_count)
    for index, phase in enumerate(reference.schedule.phases):
        rows = np.flatnonzero(reference.phase_index[: trajectory.sample_count] == index)
        if len(rows):
            margins[rows] = signed_distance_inside(trajectory.zmp[rows], phase.polygon)
    return margins


def _metrics(trajectory: WalkTrajectory, reference: ZmpReference) -> dict[str, float]:
    times = np.asarray(trajectory.diagnostics.get("cycle_times", [np.nan]))
    return {
        "zmp_tracking_max": float(trajectory.zmp_tracking_error.max()),
        "zmp_margin_min": float(zmp_margin(trajectory, reference).min()),
        "cycle_time_median": float(np.median(times)),
        "cycle_time_p99": float(np.percentile(times, 99)),
    }


def comparison_metrics(preview: WalkTrajectory, qp: WalkTrajectory,
                       reference: ZmpReference) -> dict[str, Any]:
    """The ``compare`` figures of two trajectories of the same reference.

    See :func:`compare_generators` for the keys.

    Raises:
        ReferenceMismatch: Unless both trajectories were sampled on ``reference``.
    """
    check_trajectory_matches(preview, reference)
    check_trajectory_matches(qp, reference)
    return {
        "preview": _metrics(preview, reference),
        "qp": _metrics(qp, reference),
        "com_max_difference": float(np.max(np.abs(preview.com_position - qp.com_position))),
        "zmp_max_difference": float(np.max(np.abs(preview.zmp - qp.zmp))),
    }
