"""Regenerate the README's figures and print each figure's own numbers: python docs/make_figures.py.

Every figure comes from one command (printed before it runs); the numbers the README gives next to
a figure are those this script prints for that figure's walk. About a minute.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

from mpcwalk.cli import main
from mpcwalk.com.mpc import QpParameters, QpWalkingMpc, compare_generators, example_violating_plan
from mpcwalk.com.preview import PreviewController, compute_gains
from mpcwalk.plot import plot_walk
from mpcwalk.steps.reference import zmp_reference

HERE = Path(__file__).parent


def _run(argv: list[str]) -> None:
    print("$ mpcwalk " + " ".join(argv), flush=True)
    assert main(argv) == 0


def main_figures() -> None:
    _run(["walk", "--plot", str(HERE / "walk.png"), "--json"])
    plan, params = example_violating_plan()
    reference = zmp_reference(plan, params)
    preview = PreviewController(compute_gains(params.com_height, params.sampling_period,
                                              params.preview_time, params.gravity))
    qp = QpWalkingMpc(params, QpParameters(period=0.02, horizon_time=params.preview_time))
    metrics, trajectories = compare_generators(reference, preview, qp, return_trajectories=True)
    plot_walk(reference, trajectories, HERE / "compare.png", labels=["preview", "qp"], margins=True,
              title=f"0.8 s preview, 0.02 s double support, {plan.step_count} steps: preview "
                    "control's ZMP leaves the foot, the QP's does not")
    print("compare.png (mpcwalk.com.mpc.example_violating_plan):")
    print(json.dumps({k: metrics[k] for k in ("preview", "qp")}, indent=1))
    with tempfile.TemporaryDirectory() as folder:
        _run(["walk", "--whole-body", "--two-stage", "--out", f"{folder}/wholebody.npz",
              "--plot", str(HERE / "three_zmps.png"), "--summary-json"])


if __name__ == "__main__":
    main_figures()
