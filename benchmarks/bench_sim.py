"""Real-time factor of the MuJoCo closed loop (control + physics) on the default walk, hrp2like.

Usage: python benchmarks/bench_sim.py [--json] [--robot NAME] [--solver NAME]

Prints, on the default 10 ms contact, for the QP closed loop (the default loop, with step
adjustment), the same with fixed footsteps, the QP replanning from the measured state, preview
closed loop and open loop (and the QP loop under the acceptance push, 100 N for 0.1 s mid single
support, hrp2like only, its footstep moves timed in the generator's share): the real-time factor
(simulated time / wall time of the loop) and the median and p99 per 5 ms cycle of the generator, the IK plus
feedforward, the physics steps and the whole cycle. The offline plan, the model build and the
IK's initial convergence are outside the timed loop.
"""

from __future__ import annotations

import argparse
import json
import os

import numpy as np

from mpcwalk.sim import simulate
from mpcwalk.sim.loop import DEFAULT_QP_SOLVER


def figures(result) -> dict:
    out = {"real_time_factor": result.summary["real_time_factor"], "upright": result.summary["upright"],
           "cycles": result.sample_count}
    for key, samples in result.timings.items():
        out[f"{key}_median_ms"] = float(np.median(samples) * 1e3)
        out[f"{key}_p99_ms"] = float(np.percentile(samples, 99) * 1e3)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--robot", default="hrp2like")
    parser.add_argument("--solver", default=DEFAULT_QP_SOLVER)
    args = parser.parse_args()
    from dataclasses import replace

    from mpcwalk.com.pipeline import automatic_qp_parameters
    from mpcwalk.sim import ControlParameters, robot_walking_parameters

    qp = replace(automatic_qp_parameters(robot_walking_parameters(None, args.robot))[0], solver=args.solver)
    rows = {
        f"qp closed loop ({args.solver})": figures(simulate(robot=args.robot, generator="qp", qp=qp)),
        "qp closed loop, fixed footsteps": figures(simulate(robot=args.robot, generator="qp", qp=qp,
                                                            control=ControlParameters(step_adjustment=False))),
        "qp replanned from measured": figures(simulate(robot=args.robot, generator="qp", qp=qp,
                                                       control=ControlParameters.measured())),
        "preview closed loop": figures(simulate(robot=args.robot, generator="preview")),
        "open loop": figures(simulate(robot=args.robot, generator="qp", qp=qp, open_loop=True)),
    }
    if args.robot == "hrp2like":
        from mpcwalk.sim import Disturbances, Push, simulation_reference

        reference = simulation_reference(None, None)
        single = [p for p in reference.schedule.phases if p.kind.value == "single"][1]
        middle = (single.start_sample + single.sample_count / 2) * reference.params.sampling_period
        pushed = simulate(robot=args.robot, generator="qp", qp=qp,
                          disturbances=Disturbances(pushes=(Push(middle, 0.0, 100.0, 0.1),)))
        rows["qp, 100 N push"] = figures(pushed)
        rows["qp, 100 N push"]["moves"] = len(pushed.summary["step_adjustments"])
    report = {"robot": args.robot, "cpus": os.cpu_count(), "cases": rows}
    if args.json:
        print(json.dumps(report, indent=1))
        return
    print(f"{args.robot}, {os.cpu_count()} CPUs (shared machine: timings are noisy)")
    print(f"{'case':34s} {'RTF':>6s} {'gen med':>8s} {'ik med':>8s} {'phys med':>8s} {'cycle med':>9s} "
          f"{'cycle p99':>9s} [ms]")
    for name, row in rows.items():
        print(f"{name:34s} {row['real_time_factor']:6.2f} {row['generator_median_ms']:8.3f} "
              f"{row['ik_median_ms']:8.3f} {row['physics_median_ms']:8.3f} {row['total_median_ms']:9.3f} "
              f"{row['total_p99_ms']:9.3f}")


if __name__ == "__main__":
    main()
