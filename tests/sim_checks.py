"""Independent checks of simulated runs shared by the closed-loop tests (test_sim, test_sway).

The centre of pressure is recomputed from the recorded per-foot contact forces and CoPs; the soles
are either the recorded plan's (the footsteps walked, moved ones included) or the simulated ones,
by pinocchio forward kinematics of the recorded configuration (independent of MuJoCo's contacts).
"""

from __future__ import annotations

import numpy as np

from mpcwalk.geometry import convex_hull, signed_distance_inside

#: A foot carries the robot when its normal force exceeds this [N].
LOADED = 5.0


def simulated_sole_poses(result, frame):
    """``(K, 3)`` x, y, yaw of a sole frame of the simulated robot (pinocchio FK of the record)."""
    from mpcwalk.sim.figure import simulated_frame_transforms

    transforms = simulated_frame_transforms(result, frame)
    return np.column_stack([transforms[:, 0, 3], transforms[:, 1, 3],
                            np.arctan2(transforms[:, 1, 0], transforms[:, 0, 0])])


def sole_corners(pose, length, width):
    """The four corners of a sole of ``length x width`` at ``pose = (x, y, yaw)``."""
    c, s = np.cos(pose[2]), np.sin(pose[2])
    return [np.asarray(pose[:2]) + [c * dx - s * dy, s * dx + c * dy]
            for dx in (-length / 2, length / 2) for dy in (-width / 2, width / 2)]


def cop_margins(result, left, right, length, width, start=10):
    """Signed distance [m] of the CoP of the contact forces to the hull of the loaded soles.

    Args:
        result: A :class:`~mpcwalk.sim.result.SimulationResult`.
        left, right: ``(K, 3)`` x, y, yaw of each sole at every sample.
        length, width: Sole size [m].
        start: First sample checked (the contacts settle first).

    Returns:
        ``(samples, margins, feet)``: the checked samples, the margins (positive inside) and the
        loaded feet of each (``"left"``, ``"right"``).
    """
    samples, margins, feet = [], [], []
    for k in range(start, result.sample_count):
        loaded = [side for side, force in (("left", result.force_left[k, 2]),
                                           ("right", result.force_right[k, 2])) if force > LOADED]
        if not loaded:
            continue
        forces = {"left": result.force_left[k, 2], "right": result.force_right[k, 2]}
        cops = {"left": result.cop_left[k], "right": result.cop_right[k]}
        poses = {"left": left[k], "right": right[k]}
        cop = sum(forces[side] * cops[side] for side in loaded) / sum(forces[side] for side in loaded)
        corners = [corner for side in loaded for corner in sole_corners(poses[side], length, width)]
        samples.append(k)
        margins.append(signed_distance_inside(cop, convex_hull(np.array(corners))))
        feet.append(tuple(loaded))
    return np.array(samples), np.array(margins), feet
