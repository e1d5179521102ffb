"""Time the whole-body stage on the seed's straight walk: IK, multibody ZMP, whole pipeline.

Per sampling period (median and p99 over the walk):

- preview cycle: one :meth:`PreviewController.step`;
- IK cycle: placo's solves of one sample (``JointTrajectory.solve_time``);
- multibody ZMP cycle: two ``pin.difference`` (the central differences) and
  :func:`mpcwalk.body.multibody.multibody_zmp`;
- pipeline: the sum of the three for the same sample (first stage), and with the second stage
  (second preview cycle, second IK, second multibody ZMP) added.

The real-time factor is the sampling period over the median pipeline time; the batch factor is
the walk's duration over the wall time of the whole computation.

Usage: python benchmarks/bench_wholebody.py [--robot NAME] [--json]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from mpcwalk.body.multibody import finite_difference_motion, multibody_zmp  # noqa: E402
from mpcwalk.body.robots import robot_description  # noqa: E402
from mpcwalk.body.two_stage import com_correction, corrected_trajectory  # noqa: E402
from mpcwalk.body.wholebody import WholeBodyGenerator, WholeBodyParameters  # noqa: E402
from mpcwalk.com.preview import PreviewController, compute_gains  # noqa: E402
from mpcwalk.params import WalkingParameters  # noqa: E402
from mpcwalk.steps.reference import zmp_reference  # noqa: E402
from tests.cases import straight_plan  # noqa: E402


def stats(samples) -> dict[str, float]:
    samples = np.asarray(samples)
    return {"median": float(np.median(samples)), "p99": float(np.percentile(samples, 99))}


def preview_cycles(controller: PreviewController, zmp: np.ndarray) -> np.ndarray:
    window = controller.preview_samples
    padded = np.vstack([zmp, np.repeat(zmp[-1:], window + 1, axis=0)])
    state = controller.initial_state(zmp[0])
    out = np.empty(len(zmp))
    for k in range(len(zmp)):
        start = time.perf_counter()
        state, _ = controller.step(state, padded[k:k + window + 1])
        out[k] = time.perf_counter() - start
    return out


def multibody_cycles(model, q: np.ndarray, period: float, gravity: float):
    v, a = finite_difference_motion(model, q, period)
    data = model.createData()
    out, zmp = np.empty(len(q)), np.empty((len(q), 2))
    for k in range(len(q)):
        start = time.perf_counter()
        pin.difference(model, q[k], q[min(k + 1, len(q) - 1)])
        pin.difference(model, q[k], q[max(k - 1, 0)])
        zmp[k] = multibody_zmp(model, data, q[k], v[k], a[k], gravity)
        out[k] = time.perf_counter() - start
    return out, zmp


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="hrp2like")
    parser.add_argument("--arm-swing", type=float, default=0.0, help="arm swing gain")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()

    started = time.perf_counter()
    generator = WholeBodyGenerator(robot_description(args.robot),
                                   WholeBodyParameters(arm_swing_gain=args.arm_swing))
    params = WalkingParameters(com_height=generator.standing_com_height())
    gains = compute_gains(params.com_height, params.sampling_period, params.preview_time)
    controller = PreviewController(gains)
    reference = zmp_reference(straight_plan(14, 0.2), params)
    trajectory = controller.run(reference)
    preview_1 = preview_cycles(controller, reference.zmp)
    joints_1 = generator.solve(trajectory)
    multibody_1, zmp_1 = multibody_cycles(generator.model, joints_1.q, params.sampling_period,
                                          params.gravity)
    error = zmp_1 - trajectory.zmp
    preview_2 = preview_cycles(controller, -error)
    states = com_correction(gains, error, params.preview_samples)
    joints_2 = generator.solve(corrected_trajectory(trajectory, states))
    multibody_2, _ = multibody_cycles(generator.model, joints_2.q, params.sampling_period,
                                      params.gravity)
    wall = time.perf_counter() - started

    first = preview_1 + joints_1.solve_time + multibody_1
    both = first + preview_2 + joints_2.solve_time + multibody_2
    period = params.sampling_period
    duration = trajectory.sample_count * period
    report = {
        "robot": args.robot, "samples": trajectory.sample_count, "walk_duration_s": duration,
        "preview_cycle_s": stats(preview_1), "ik_cycle_s": stats(joints_1.solve_time),
        "multibody_zmp_cycle_s": stats(multibody_1), "pipeline_first_stage_s": stats(first),
        "pipeline_two_stages_s": stats(both),
        "real_time_factor_first_stage": period / float(np.median(first)),
        "real_time_factor_two_stages": period / float(np.median(both)),
        "batch_wall_time_s": wall, "batch_real_time_factor": duration / wall,
    }
    if args.json:
        print(json.dumps(report, indent=1))
        return
    print(f"{args.robot}: {trajectory.sample_count} samples ({duration:.2f} s of walk)")
    for key in ("preview_cycle_s", "ik_cycle_s", "multibody_zmp_cycle_s",
                "pipeline_first_stage_s", "pipeline_two_stages_s"):
        print(f"  {key[:-2]:24s} median {report[key]['median'] * 1e6:8.1f} us   "
              f"p99 {report[key]['p99'] * 1e6:8.1f} us")
    print(f"  real-time factor: {report['real_time_factor_first_stage']:.1f} (first stage), "
          f"{report['real_time_factor_two_stages']:.1f} (two stages); batch (model loading, "
          f"both stages, finite differences): {report['batch_real_time_factor']:.1f}")


if __name__ == "__main__":
    main()
