"""Joint speeds of a joint trajectory against the URDF velocity limits.

The whole-body IK bounds each of its solves by the velocity limits (placo's
``enable_velocity_limits``), but it runs ``iterations_per_sample`` solves a sampling period, so a
joint may move faster than its limit over a period. :func:`joint_speed_report` measures it: the
speed of each joint over each period, :math:`|q_{k+1} - q_k| / T` (pinocchio's ``difference``),
divided by the URDF limit.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import optional as _optional
from .wholebody import JointTrajectory


def joint_speed_report(model: Any, joints: JointTrajectory) -> dict[str, Any]:
    """The fastest joint of a trajectory, as a fraction of its URDF velocity limit.

    Args:
        model: The robot's pinocchio model (its ``velocityLimit``).
        joints: The joint trajectory.

    Returns:
        ``{"max_fraction_of_limit", "joint", "speed_rad_s", "limit_rad_s", "time_s",
        "within_limits"}``; joints whose limit is 0 or infinite are left out.
    """
    pin = _optional.pinocchio()
    q = joints.q
    speed = np.array([pin.difference(model, q[k], q[k + 1])[6:] for k in range(len(q) - 1)])
    speed = np.abs(speed) / joints.sampling_period
    limit = np.asarray(model.velocityLimit[6:], dtype=float)
    usable = np.isfinite(limit) & (limit > 0.0)
    fraction = np.where(usable, speed / np.where(usable, limit, 1.0), 0.0)
    k, j = np.unravel_index(int(np.argmax(fraction)), fraction.shape)
    value = float(fraction[k, j])
    return {"max_fraction_of_limit": value, "joint": joints.joint_names[j],
            "speed_rad_s": float(speed[k, j]), "limit_rad_s": float(limit[j]),
            "time_s": float(joints.time[k]), "within_limits": value <= 1.0}
