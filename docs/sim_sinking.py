"""The README's sole-sinking table: python docs/sim_sinking.py (about a minute).

For each robot and contact time constant (MuJoCo's ``solref[0]``): the median height below the
ground of the stance sole frame (pinocchio forward kinematics of the simulated configuration) in
single support of the default walk, with fixed footsteps (samples up to 1 s before a fall), the
ratio w^2 / (4 delta h) of the sole's rolling stiffness to gravity's tipping (README, "Why G1
falls"), and the sinking of both soles standing (the last 0.5 s of 5 s).
"""

from __future__ import annotations

import numpy as np

from mpcwalk.body.robots import robot_description
from mpcwalk.sim import (
    ControlParameters,
    SimulationParameters,
    robot_walking_parameters,
    simulate,
    standing_plan,
)
from mpcwalk.sim.figure import simulated_frame_transforms


def heights(result, frame: str) -> np.ndarray:
    """Height of a sole frame at every sample [m]."""
    return simulated_frame_transforms(result, frame)[:, 2, 3]


def main() -> None:
    print("| robot | sole width | CoM height | contact | sinking, single support | w²/(4δh) "
          "| sinking, standing |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: |")
    for robot in ("hrp2like", "talos", "g1"):
        description = robot_description(robot)
        params = robot_walking_parameters(None, robot)
        for contact in (0.02, 0.01):
            sim = SimulationParameters(contact_time_constant=contact)
            walk = simulate(robot=robot, sim=sim, control=ControlParameters(step_adjustment=False))
            left = heights(walk, description.left_foot_frame)
            right = heights(walk, description.right_foot_frame)
            on_left, on_right = walk.force_left[:, 2] > 5.0, walk.force_right[:, 2] > 5.0
            kept = walk.time < walk.summary["fall_time"] - 1.0 if not walk.summary["upright"] else True
            stance = np.r_[left[on_left & ~on_right & kept], right[on_right & ~on_left & kept]]
            sinking = -float(np.median(stance))
            standing = simulate(standing_plan(params), params, robot=robot,
                                sim=SimulationParameters(contact_time_constant=contact, settle_time=1.5))
            last = slice(-100, None)
            both = np.r_[heights(standing, description.left_foot_frame)[last],
                         heights(standing, description.right_foot_frame)[last]]
            ratio = description.foot_width ** 2 / (4 * sinking * params.com_height)
            print(f"| {robot} | {description.foot_width:.2f} m | {params.com_height:.3f} m "
                  f"| {contact * 1e3:.0f} ms | {sinking * 1e3:.2f} mm | {ratio:.2f} "
                  f"| {-float(np.median(both)) * 1e3:.2f} mm |", flush=True)


if __name__ == "__main__":
    main()
