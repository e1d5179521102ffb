"""Regenerate the README's figures: python docs/make_figures.py (about a minute)."""

from __future__ import annotations

import json
from pathlib import Path

from mpcwalk.cli import main
from mpcwalk.com.mpc import QpParameters, QpWalkingMpc, compare_generators, example_violating_plan
from mpcwalk.com.preview import PreviewController, compute_gains
from mpcwalk.plot import plot_walk
from mpcwalk.steps.reference import zmp_reference

HERE = Path(__file__).parent


def main_figures() -> None:
    main(["walk", "--plot", str(HERE / "walk.png")])
    plan, params = example_violating_plan()
    reference = zmp_reference(plan, params)
    preview = PreviewController(compute_gains(params.com_height, params.sampling_period,
                                              params.preview_time, params.gravity))
    qp = QpWalkingMpc(params, QpParameters(period=0.02, horizon_time=params.preview_time))
    metrics, trajectories = compare_generators(reference, preview, qp, return_trajectories=True)
    plot_walk(reference, trajectories, HERE / "compare.png", labels=["preview", "qp"],
              title="0.8 s preview, 0.02 s double support: preview control's ZMP leaves the foot, "
                    "the QP's does not")
    print(json.dumps({k: metrics[k] for k in ("preview", "qp")}, indent=1))
    main(["walk", "--whole-body", "--two-stage", "--out", "/tmp/mpcwalk-wholebody.npz",
          "--plot", str(HERE / "three_zmps.png")])


if __name__ == "__main__":
    main_figures()
