"""Figures: ZMP and CoM against time (the seed's Figure 2.6) and footprints seen from above.

matplotlib is used with the non-interactive Agg back end, so figures can be written on machines
without a display.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Polygon  # noqa: E402

from .trajectory import SampledReference, WalkTrajectory  # noqa: E402

_STYLES = ("-", "--", "-.", ":")


def plot_time_axes(axes_pair, trajectories: Sequence[WalkTrajectory], labels: Sequence[str]) -> None:
    """ZMP reference, ZMP and CoM against time, x on the first axes, y on the second."""
    for axis_index, (axes, name) in enumerate(zip(axes_pair, "xy")):
        first = trajectories[0]
        axes.plot(first.time, first.zmp_reference[:, axis_index], color="0.6", lw=1.0,
                  label="ZMP reference")
        for number, (trajectory, label) in enumerate(zip(trajectories, labels)):
            style = _STYLES[number % len(_STYLES)]
            axes.plot(trajectory.time, trajectory.zmp[:, axis_index], lw=2.0, ls=style,
                      label=f"ZMP ({label})")
            axes.plot(trajectory.time, trajectory.com_position[:, axis_index], lw=1.2, ls=style,
                      label=f"CoM ({label})")
        axes.set_ylabel(f"{name} [m]")
        axes.grid(alpha=0.3)
    axes_pair[0].legend(loc="best", fontsize="small")
    axes_pair[1].set_xlabel("time [s]")


def plot_footprints(axes, reference: SampledReference, trajectories: Sequence[WalkTrajectory],
                    labels: Sequence[str]) -> None:
    """Top view: support polygons, soles, ZMP reference, ZMP and CoM paths."""
    schedule = reference.schedule
    for phase in schedule.phases:
        colour = "tab:blue" if phase.support_label == "left" else (
            "tab:red" if phase.support_label == "right" else "0.75")
        alpha = 0.18 if phase.support_side is not None else 0.06
        axes.add_patch(Polygon(phase.polygon, closed=True, fc=colour, ec=colour, alpha=alpha))
    params = schedule.params
    for step in (schedule.plan.left_start, schedule.plan.right_start, *schedule.plan.supports):
        colour = "tab:blue" if step.side.value == "left" else "tab:red"
        axes.add_patch(Polygon(step.sole(params.foot_length, params.foot_width), closed=True,
                               fill=False, ec=colour, lw=1.0))
    axes.plot(reference.zmp[:, 0], reference.zmp[:, 1], color="0.5", lw=1.0, label="ZMP reference")
    for number, (trajectory, label) in enumerate(zip(trajectories, labels)):
        style = _STYLES[number % len(_STYLES)]
        axes.plot(trajectory.zmp[:, 0], trajectory.zmp[:, 1], lw=1.6, ls=style, label=f"ZMP ({label})")
        axes.plot(trajectory.com_position[:, 0], trajectory.com_position[:, 1], lw=1.2, ls=style,
                  label=f"CoM ({label})")
    axes.set_aspect("equal")
    axes.autoscale_view()
    axes.set_xlabel("x [m]")
    axes.set_ylabel("y [m]")
    axes.grid(alpha=0.3)
    axes.legend(loc="best", fontsize="small")


def plot_walk(
    reference: SampledReference,
    trajectories: WalkTrajectory | Sequence[WalkTrajectory],
    path: str | Path,
    labels: Sequence[str] | None = None,
    title: str | None = None,
) -> Path:
    """Write the ZMP/CoM-against-time figure and the top view side by side.

    Args:
        reference: The ZMP reference the trajectories track.
        trajectories: One trajectory or several to compare.
        path: Output image file (``.png``, ``.svg``, ``.pdf``).
        labels: One label per trajectory (defaults to the generator names).
        title: Figure title.

    Returns:
        The path written.
    """
    if isinstance(trajectories, WalkTrajectory):
        trajectories = [trajectories]
    labels = list(labels or [t.generator for t in trajectories])
    figure = plt.figure(figsize=(13, 6.5), constrained_layout=True)
    grid = figure.add_gridspec(2, 2, width_ratios=[1.3, 1.0])
    time_axes = [figure.add_subplot(grid[0, 0])]
    time_axes.append(figure.add_subplot(grid[1, 0], sharex=time_axes[0]))
    plot_time_axes(time_axes, trajectories, labels)
    plot_footprints(figure.add_subplot(grid[:, 1]), reference, trajectories, labels)
    if title:
        figure.suptitle(title)
    path = Path(path)
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return path
