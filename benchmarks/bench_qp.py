"""Per-cycle computation time of the QP walking controller (and of preview control).

Runs the same walk with the default MPC (0.1 s x 16 periods), with the preview controller's
own setting (0.005 s x 320 periods) and with preview control, and prints the median and 99th
percentile of the per-cycle time (QP build + solve) recorded in ``trajectory.diagnostics``.

Usage::

    python benchmarks/bench_qp.py [--steps 4] [--max-time 4.0] [--solver proxsuite] [--json]

The walk uses 0.7 s single and 0.1 s double support (phases whole numbers of 0.1 s periods, as
in Herdt 2010), 0.2 m steps turning 0.15 rad, the lazy Herdt cost and a 2 cm margin for the
constrained rows, so that constraints are active at every step.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from mpcwalk.com.mpc import QpParameters, QpWalkingMpc, example_plan, zmp_margin
from mpcwalk.com.online import PreviewStreaming, run_generator, truncate_reference
from mpcwalk.com.preview import PreviewController, compute_gains
from mpcwalk.params import WalkingParameters
from mpcwalk.steps.reference import zmp_reference

PARAMS = WalkingParameters(single_support_time=0.7, double_support_time=0.1, final_phase_time=1.0)


def _row(name, trajectory, reference, wall):
    times = np.asarray(trajectory.diagnostics["cycle_times"])
    return {
        "name": name,
        "cycles": int(len(times)),
        "cycle_time_median": float(np.median(times)),
        "cycle_time_p99": float(np.percentile(times, 99)),
        "fallbacks": int(trajectory.diagnostics["fallbacks"]["count"]),
        "zmp_margin_min": float(zmp_margin(trajectory, reference).min()),
        "wall_time": wall,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=4, help="number of landings")
    parser.add_argument("--max-time", type=float, default=4.0,
                        help="walk duration [s] simulated for the 0.005 s x 320 QP (slow)")
    parser.add_argument("--solver", default="proxsuite",
                        help="QP back end: proxsuite, casadi or a qpsolvers name")
    parser.add_argument("--json", action="store_true", help="print JSON")
    args = parser.parse_args()
    reference = zmp_reference(example_plan(args.steps, 0.2, 0.15, params=PARAMS), PARAMS)
    short = truncate_reference(reference, min(reference.sample_count,
                                              int(round(args.max_time / PARAMS.sampling_period))))
    settings = {"cost": "herdt", "jerk_weight": 1e-3, "zmp_margin": 0.02, "solver": args.solver}
    cases = [
        ("qp 0.1 s x 16", QpWalkingMpc(PARAMS, QpParameters(**settings)), reference),
        ("qp 0.005 s x 320", QpWalkingMpc(PARAMS, QpParameters(period=0.005, **settings)), short),
        ("qp 0.1 s x 16 preview cost",
         QpWalkingMpc(PARAMS, QpParameters(zmp_margin=0.02, solver=args.solver)), reference),
        ("preview 0.005 s x 320", PreviewStreaming(PreviewController(compute_gains())), reference),
    ]
    rows = []
    for name, generator, walk in cases:
        start = time.perf_counter()
        trajectory = run_generator(generator, walk) if name.startswith("preview") else generator.run(walk)
        rows.append(_row(name, trajectory, walk, time.perf_counter() - start))
    if args.json:
        print(json.dumps(rows, indent=1))
        return
    print(f"{'generator':28s} {'cycles':>6s} {'median [ms]':>12s} {'p99 [ms]':>10s} "
          f"{'fallbacks':>9s} {'margin min [mm]':>15s}")
    for row in rows:
        print(f"{row['name']:28s} {row['cycles']:6d} {1e3 * row['cycle_time_median']:12.3f} "
              f"{1e3 * row['cycle_time_p99']:10.3f} {row['fallbacks']:9d} "
              f"{1e3 * row['zmp_margin_min']:15.3f}")


if __name__ == "__main__":
    main()
