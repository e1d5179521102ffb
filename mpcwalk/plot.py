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
import numpy as np  # noqa: E402
from matplotlib.patches import Patch, Polygon  # noqa: E402

from .geometry import rotation_2d, signed_distance_inside  # noqa: E402
from .output import atomic_path  # noqa: E402
from .trajectory import SampledReference, WalkTrajectory  # noqa: E402

_STYLES = ("-", "--", "-.", ":")


#: How the ZMP reference is drawn everywhere: thin, dark, dashed, on top of the other curves.
REFERENCE_STYLE = {"color": "0.1", "lw": 0.9, "ls": (0, (4, 2)), "zorder": 10}



def save_figure(figure, path: str | Path, dpi: int = 110) -> Path:
    """Write a figure atomically (format from the suffix) and close it; returns the path."""
    path = Path(path)
    try:
        with atomic_path(path) as temporary:
            figure.savefig(temporary, dpi=dpi, format=path.suffix.lstrip(".").lower() or None)
    finally:
        plt.close(figure)
    return path

def plot_time_axes(axes_pair, trajectories: Sequence[WalkTrajectory], labels: Sequence[str]) -> None:
    """ZMP reference, ZMP and CoM against time, x on the first axes, y on the second."""
    for axis_index, (axes, name) in enumerate(zip(axes_pair, "xy")):
        first = trajectories[0]
        axes.plot(first.time, first.zmp_reference[:, axis_index], label="ZMP reference", **REFERENCE_STYLE)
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
                    labels: Sequence[str], extra_paths: Sequence[tuple[str, np.ndarray, str]] = ()) -> None:
    """Top view: support polygons, soles, ZMP reference, ZMP and CoM paths, and ``extra_paths``."""
    schedule = reference.schedule
    for phase in schedule.phases:
        colour = "tab:blue" if phase.support_label == "left" else (
            "tab:red" if phase.support_label == "right" else "0.75")
        alpha = 0.18 if phase.support_side is not None else 0.06
        axes.add_patch(Polygon(phase.polygon, closed=True, fc=colour, ec=colour, alpha=alpha))
    params = schedule.params
    plan = schedule.plan
    for number, step in enumerate((plan.left_start, plan.right_start, *plan.supports[1:])):
        colour = "tab:blue" if step.side.value == "left" else "tab:red"
        axes.add_patch(Polygon(step.sole(params.foot_length, params.foot_width), closed=True,
                               fill=False, ec=colour, lw=1.0))
        if number >= 2:  # the landings, numbered as the steps of the title
            offset = rotation_2d(step.yaw) @ [0.3 * params.foot_length,
                                              0.25 * step.side.sign * params.foot_width]
            axes.annotate(str(number - 1), step.position + offset, color=colour, fontsize="small",
                          ha="center", va="center", weight="bold", zorder=11)
    axes.plot(reference.zmp[:, 0], reference.zmp[:, 1], label="ZMP reference", **REFERENCE_STYLE)
    for number, (trajectory, label) in enumerate(zip(trajectories, labels)):
        style = _STYLES[number % len(_STYLES)]
        axes.plot(trajectory.zmp[:, 0], trajectory.zmp[:, 1], lw=1.6, ls=style, label=f"ZMP ({label})")
        axes.plot(trajectory.com_position[:, 0], trajectory.com_position[:, 1], lw=1.2, ls=style,
                  label=f"CoM ({label})")
    for label, path, colour in extra_paths:
        axes.plot(path[:, 0], path[:, 1], lw=1.2, color=colour, label=label)
    axes.set_aspect("equal")
    axes.autoscale_view()
    axes.set_xlabel("x [m]")
    axes.set_ylabel("y [m]")
    axes.grid(alpha=0.3)
    handles, _ = axes.get_legend_handles_labels()
    handles += [Patch(fc="none", ec="tab:blue", label="left sole (landings numbered)"),
                Patch(fc="none", ec="tab:red", label="right sole (landings numbered)"),
                Patch(fc="tab:blue", alpha=0.18, label="left single support"),
                Patch(fc="tab:red", alpha=0.18, label="right single support"),
                Patch(fc="0.75", alpha=0.25, label="double support (hull of both soles)")]
    axes.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.18), ncol=2,
                fontsize="small")


def plot_margins(axes, reference: SampledReference, trajectories: Sequence[WalkTrajectory],
                 labels: Sequence[str]) -> None:
    """Signed distance of each ZMP to its support polygon's boundary against time (> 0 inside)."""
    phase_of_sample = reference.schedule.phase_indices()
    polygons = [phase.polygon for phase in reference.schedule.phases]
    for number, (trajectory, label) in enumerate(zip(trajectories, labels)):
        margin = [signed_distance_inside(trajectory.zmp[k], polygons[phase_of_sample[k]])
                  for k in range(trajectory.sample_count)]
        axes.plot(trajectory.time, 100 * np.asarray(margin), lw=1.4, ls=_STYLES[number % len(_STYLES)],
                  label=f"ZMP margin ({label})")
    axes.axhline(0.0, color="k", lw=0.9, label="polygon boundary (below: ZMP outside)")
    axes.set_ylabel("signed ZMP margin [cm]")
    axes.set_xlabel("time [s]")
    axes.grid(alpha=0.3)
    axes.legend(loc="best", fontsize="small")


def plot_walk(
    reference: SampledReference,
    trajectories: WalkTrajectory | Sequence[WalkTrajectory],
    path: str | Path,
    labels: Sequence[str] | None = None,
    title: str | None = None,
    margins: bool = False,
) -> Path:
    """Write the ZMP/CoM-against-time figure and the top view side by side.

    Args:
        reference: The ZMP reference the trajectories track.
        trajectories: One trajectory or several to compare.
        path: Output image file (``.png``, ``.svg``, ``.pdf``).
        labels: One label per trajectory (defaults to the generator names).
        title: Figure title.
        margins: Add a panel of each ZMP's signed margin in its support polygon against time.

    Returns:
        The path written.
    """
    if isinstance(trajectories, WalkTrajectory):
        trajectories = [trajectories]
    labels = list(labels or [t.generator for t in trajectories])
    rows = 3 if margins else 2
    figure = plt.figure(figsize=(13, 6.5 + 2.5 * margins), constrained_layout=True)
    grid = figure.add_gridspec(rows, 2, width_ratios=[1.3, 1.0])
    time_axes = [figure.add_subplot(grid[0, 0])]
    time_axes += [figure.add_subplot(grid[row, 0], sharex=time_axes[0]) for row in range(1, rows)]
    plot_time_axes(time_axes[:2], trajectories, labels)
    if margins:
        time_axes[1].set_xlabel("")
        plot_margins(time_axes[2], reference, trajectories, labels)
    plot_footprints(figure.add_subplot(grid[:, 1]), reference, trajectories, labels)
    if title:
        figure.suptitle(title)
    return save_figure(figure, path, dpi=110)


#: Colours of the multibody ZMP of the first and second stage in every panel.
STAGE_COLOURS = ("tab:purple", "tab:green")


def plot_wholebody(
    path: str | Path,
    reference: SampledReference,
    trajectory: WalkTrajectory,
    stages: Sequence[tuple[str, np.ndarray]],
    title: str = "",
) -> Path:
    """The multibody ZMP figure of a whole-body walk (seed Figure 2.9), written atomically.

    Left: the ZMP reference, the cart-table ZMP and each stage's multibody ZMP against time (x, y),
    then each stage's multibody ZMP error ``|zmp_multibody - zmp_cart_table|`` against time. Right:
    the top view with the support polygons, the soles and every ZMP path.

    Args:
        path: Output image file.
        reference: The ZMP reference of the walk.
        trajectory: The cart-table walk (first stage): its ZMP is the multibody ZMP's target.
        stages: ``(label, (K, 2) multibody ZMP [m])`` of each stage.
        title: Figure title.

    Returns:
        The path written.
    """
    figure = plt.figure(figsize=(14, 9), constrained_layout=True)
    grid = figure.add_gridspec(3, 2, width_ratios=[1.3, 1.0])
    axes = [figure.add_subplot(grid[0, 0])]
    axes += [figure.add_subplot(grid[row, 0], sharex=axes[0]) for row in (1, 2)]
    time = trajectory.time
    for index, name in enumerate("xy"):
        axes[index].plot(time, trajectory.zmp_reference[:, index], label="ZMP reference", **REFERENCE_STYLE)
        axes[index].plot(time, trajectory.zmp[:, index], lw=1.2, label="cart-table ZMP (target)")
        for (label, zmp), colour in zip(stages, STAGE_COLOURS):
            axes[index].plot(time, zmp[:, index], lw=1.4, color=colour, label=label)
        axes[index].set_ylabel(f"{name} [m]")
        axes[index].grid(alpha=0.3)
    axes[0].legend(loc="best", fontsize="small")
    for (label, zmp), colour in zip(stages, STAGE_COLOURS):
        error = np.linalg.norm(zmp - trajectory.zmp, axis=1)
        axes[2].plot(time, 100 * error, lw=1.2, color=colour,
                     label=f"{label}: max {100 * error.max():.2f} cm")
    axes[2].set_ylabel("|multibody - cart-table ZMP| [cm]")
    axes[2].set_xlabel("time [s]")
    axes[2].grid(alpha=0.3)
    axes[2].legend(loc="best", fontsize="small")
    plot_footprints(figure.add_subplot(grid[:, 1]), reference, [trajectory], ["cart-table"],
                    extra_paths=[(label, zmp, c) for (label, zmp), c in zip(stages, STAGE_COLOURS)])
    if title:
        figure.suptitle(title)
    return save_figure(figure, path, dpi=100)
