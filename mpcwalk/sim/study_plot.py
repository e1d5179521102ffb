"""The push-study figure: the impulse survived per case and generator, beside the capture-point limits."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..plot import save_figure  # noqa: E402

#: Readable names of the push times.
PHASE_LABELS = {"single_start": "start of\nsingle support", "single_middle": "mid\nsingle support",
                "double": "double\nsupport"}


def plot_push_study(table: Any, path: str | Path, title: str | None = None) -> Path:
    """Grouped bars of the impulse survived, the bracket of the bisection, and the limits.

    One panel per push direction; in each, one group of bars per push time and one bar per
    generator (its height the largest impulse survived by the bisection, a thin line up to the
    smallest that failed; when the study scanned, a cross where every push of its grid was
    survived up to). Black ticks mark the capture-point limit ``m omega d`` from the CoM, grey ticks the
    same limit from the capture point, dotted ticks the latter for a push held the study's duration,
    triangles the 2-step capturability limit on the walk's timing (:mod:`mpcwalk.sim.capturability`),
    circles the limit when the next foot lands at its planned time.

    Args:
        table: The study table (:func:`mpcwalk.sim.study.run_study`).
        path: PNG file to write.
        title: Figure title; a default names the robot and the push duration.

    Returns:
        The path written.
    """
    path = Path(path)
    directions = list(dict.fromkeys(table["direction"]))
    phases = list(dict.fromkeys(table["phase"]))
    generators = list(dict.fromkeys(table["generator"]))
    figure, axes = plt.subplots(1, len(directions), figsize=(5.2 * len(directions), 5.0), sharey=True,
                                squeeze=False)
    width = 0.8 / len(generators)
    for panel, direction in zip(axes[0], directions):
        rows = table[table["direction"] == direction]
        for number, generator in enumerate(generators):
            mine = rows[rows["generator"] == generator].set_index("phase").reindex(phases)
            x = np.arange(len(phases)) - 0.4 + width * (number + 0.5)
            survived = mine["impulse_survived"].astype(float).fillna(0.0).to_numpy()
            failed = (mine["force_failed"].astype(float) * mine["push_duration"]).to_numpy()
            panel.bar(x, survived, width * 0.9, label=generator, color=f"C{number}")
            panel.vlines(x, survived, failed, color=f"C{number}", lw=1.0)
            if "scan_impulse_every_survived" in mine:  # the grid scan's "every push up to here"
                every = mine["scan_impulse_every_survived"].astype(float).to_numpy()
                panel.scatter(x, every, marker="x", color="k", s=18, zorder=4,
                              label="every push of the scan survived up to" if number == 0 else None)
        limits = rows.drop_duplicates("phase").set_index("phase").reindex(phases)
        x = np.arange(len(phases))
        dcm = limits["capture_point_limit_dcm"].to_numpy()
        panel.hlines(limits["capture_point_limit"], x - 0.45, x + 0.45, color="k", lw=2.0,
                     label="m ω d (d from the CoM)")
        panel.hlines(dcm, x - 0.45, x + 0.45, color="0.55", lw=2.0, ls="--",
                     label="m ω d (d from the capture point)")
        panel.hlines(dcm * limits["finite_push_factor"].to_numpy(), x - 0.45, x + 0.45, color="0.55",
                     lw=1.2, ls=":", label="the same, push held the study's duration")
        if "capturability_limit_2" in limits:
            panel.scatter(x, limits["capturability_limit_2"], marker="v", color="k", zorder=3,
                          label="≤ 2 steps on the walk's timing (LIPM)")
            panel.scatter(x, limits["capturability_limit_next_step"], marker="o", facecolors="none",
                          edgecolors="k", zorder=3, label="next foot landed on time (LIPM)")
        panel.set_xticks(x, [PHASE_LABELS.get(phase, phase) for phase in phases])
        panel.set_title(f"{direction} push")
        panel.grid(axis="y", alpha=0.3)
    axes[0][0].set_ylabel("impulse [N s]")
    handles, labels = axes[0][0].get_legend_handles_labels()
    figure.legend(handles, labels, loc="lower center", ncol=4, fontsize="small", frameon=False)
    first = table.iloc[0]
    figure.suptitle(title or f"Largest push survived ({first['robot']}, {first['model']}, "
                    f"force held {first['push_duration']:g} s; thin line: up to the first failure)")
    figure.tight_layout(rect=(0.0, 0.05 + 0.035 * math.ceil(len(labels) / 4), 1.0, 1.0))
    return save_figure(figure, path, dpi=120)
