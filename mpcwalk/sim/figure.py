"""Figure and animation of a simulation: planned against measured CoM, ZMP and CoP; meshcat HTML."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..body.robots import load_model, robot_description
from ..body.wholebody import JointTrajectory
from .result import SimulationResult


def plot_simulation(result: SimulationResult, path: str | Path, title: str = "") -> Path:
    """Planned and measured CoM, planned ZMP and measured CoP, pushes shaded; support polygons.

    Left: x and y against time, the footstep moves of step adjustment as green lines. Right: a
    top view with the support polygons walked (the moved ones included) and the moved landings.

    Args:
        result: The simulation.
        path: Figure file (``.png``, ``.svg``, ``.pdf``).
        title: Figure title.
    """
    import matplotlib.pyplot as plt  # noqa: PLC0415

    from ..plot import save_figure  # noqa: PLC0415 (also selects the Agg back end)

    r = result
    figure = plt.figure(figsize=(12, 8))
    grid = figure.add_gridspec(2, 2, width_ratios=(1.6, 1.0))
    pushing = np.linalg.norm(r.applied_force[:, :2], axis=1) > 0.0
    for axis_index, name in enumerate("xy"):
        axis = figure.add_subplot(grid[axis_index, 0])
        axis.plot(r.time, r.zmp_planned[:, axis_index], color="0.6", lw=1.0, label="planned ZMP")
        axis.plot(r.time, r.cop_measured[:, axis_index], color="tab:red", lw=0.7, alpha=0.8,
                  label="measured CoP (contact forces)")
        if r.summary.get("step_adjustments"):
            axis.plot(r.time, r.zmp_commanded[:, axis_index], color="tab:green", lw=0.9,
                      label="commanded ZMP (moved footsteps)")
        axis.plot(r.time, r.com_planned[:, axis_index], color="tab:blue", lw=1.4, label="planned CoM")
        axis.plot(r.time, r.com_measured[:, axis_index], color="tab:orange", lw=1.4, ls="--",
                  label="measured CoM")
        for start, stop in _intervals(pushing):
            axis.axvspan(r.time[start], r.time[stop], color="tab:purple", alpha=0.25,
                         label="push" if start == _intervals(pushing)[0][0] else None)
        for n, move in enumerate(r.summary.get("step_adjustments") or ()):
            axis.axvline(move["time"], color="tab:green", lw=0.6, alpha=0.6,
                         label="footstep moved" if n == 0 else None)
        if r.summary.get("fall_time") is not None:
            axis.axvline(r.summary["fall_time"], color="k", lw=1.0, ls=":", label="fall")
        axis.set_ylabel(f"{name} [m]")
        axis.grid(alpha=0.3)
        if axis_index == 0:
            axis.legend(loc="best", fontsize="small")
    axis.set_xlabel("time [s]")
    top = figure.add_subplot(grid[:, 1])
    for polygon in r.phase_polygons:
        closed = np.vstack([polygon, polygon[:1]])
        top.plot(closed[:, 0], closed[:, 1], color="0.75", lw=0.8)
    top.plot(r.zmp_planned[:, 0], r.zmp_planned[:, 1], color="0.5", lw=1.0, label="planned ZMP")
    top.plot(r.cop_measured[:, 0], r.cop_measured[:, 1], color="tab:red", lw=0.6, label="measured CoP")
    top.plot(r.com_planned[:, 0], r.com_planned[:, 1], color="tab:blue", lw=1.4, label="planned CoM")
    top.plot(r.com_measured[:, 0], r.com_measured[:, 1], color="tab:orange", lw=1.4, ls="--",
             label="measured CoM")
    moves = r.summary.get("step_adjustments") or ()
    if moves:
        last = {move["step_index"]: move["landing"] for move in moves}  # where each moved step went
        landings = np.array(list(last.values()))
        top.plot(landings[:, 0], landings[:, 1], "x", color="tab:green", ms=9, mew=2,
                 label="moved landing")
    if pushing.any():
        at = np.flatnonzero(pushing)
        top.quiver(r.com_measured[at[0], 0], r.com_measured[at[0], 1], r.applied_force[at[0], 0],
                   r.applied_force[at[0], 1], color="tab:purple", angles="xy", scale_units="xy",
                   scale=2000.0, label="push")
    top.set_aspect("equal")
    top.set_xlabel("x [m]")
    top.set_ylabel("y [m]")
    top.set_title("top view, supports as walked")
    top.grid(alpha=0.3)
    top.legend(loc="best", fontsize="small")
    s = r.summary
    figure.suptitle(title or f"{r.robot}, {s.get('generator')}: upright {s.get('upright')}, final CoM "
                    f"error {100 * s.get('com_error_final', np.nan):.2f} cm, max tilt "
                    f"{s.get('max_tilt_deg', 0):.1f} deg")
    figure.tight_layout()
    return save_figure(figure, path, dpi=110)


def _intervals(mask: np.ndarray) -> list[tuple[int, int]]:
    """``(first, last)`` indices of the runs of True in a boolean array."""
    edges = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    return list(zip(starts.tolist(), stops.tolist(), strict=True))


def simulated_joint_trajectory(result: SimulationResult) -> JointTrajectory:
    """The simulated motion as a :class:`~mpcwalk.body.wholebody.JointTrajectory` (pinocchio layout)."""
    description = robot_description(result.robot)
    model = load_model(description)
    names = tuple(model.names)[2:]
    columns = [7 + result.joint_names.index(name) for name in names]
    qpos = result.qpos
    q = np.column_stack([qpos[:, :3], qpos[:, 4:7], qpos[:, 3:4], qpos[:, columns]])
    count = len(result.time)
    zeros = np.zeros((count, 2))
    period = float(result.time[1] - result.time[0]) if count > 1 else 0.005
    return JointTrajectory(time=result.time, q=q, joint_names=names, robot=result.robot,
                           sampling_period=period, com_target=result.com_commanded,
                           foot_position_error=zeros, foot_orientation_error=zeros,
                           com_error=np.zeros(count), solve_time=np.zeros(count))


def simulated_frame_transforms(result: SimulationResult, frame: str) -> np.ndarray:
    """``(K, 4, 4)`` world placement of a frame of the simulated robot at every sample.

    Pinocchio's forward kinematics of the recorded configurations
    (:func:`simulated_joint_trajectory`), for example of a sole frame: where the simulated feet
    really are, whatever the plan said.
    """
    from ..optional import pinocchio  # noqa: PLC0415

    pin = pinocchio()
    model = load_model(robot_description(result.robot))
    data, frame_id = model.createData(), model.getFrameId(frame)
    transforms = []
    for q in simulated_joint_trajectory(result).q:
        pin.framesForwardKinematics(model, data, q)
        transforms.append(data.oMf[frame_id].homogeneous.copy())
    return np.array(transforms)


def write_simulation_html(result: SimulationResult, path: str | Path, frame_rate: float = 25.0) -> Path:
    """Meshcat animation of the simulated motion (:mod:`mpcwalk.body.meshcat_export`)."""
    from ..body.meshcat_export import write_walk_html  # noqa: PLC0415

    return write_walk_html(path, robot_description(result.robot), simulated_joint_trajectory(result),
                           frame_rate)
