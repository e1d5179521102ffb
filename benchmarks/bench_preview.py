"""Time one preview-control cycle and a whole 10-step walk (median and p99).

Usage: python benchmarks/bench_preview.py [--repeat N]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from mpcwalk.com.preview import PreviewController, compute_gains
from mpcwalk.steps.footsteps import FootstepPlan, standing_feet
from mpcwalk.steps.reference import zmp_reference


def ten_step_plan() -> FootstepPlan:
    left, right = standing_feet()
    supports = [left]
    for index in range(10):
        supports.append(supports[-1].relative(0.2, 0.19 * (-1 if index % 2 == 0 else 1), 0.0,
                                              supports[-1].side.other))
    supports.append(supports[-1].relative(0.0, 0.19 * (1 if supports[-1].side.value == "right" else -1),
                                          0.0, supports[-1].side.other))
    return FootstepPlan(left, right, tuple(supports))


def percentiles(samples: np.ndarray) -> tuple[float, float]:
    return float(np.median(samples)), float(np.percentile(samples, 99))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=20, help="whole-walk repetitions")
    args = parser.parse_args()
    controller = PreviewController(compute_gains())
    reference = zmp_reference(ten_step_plan())
    n = controller.preview_samples
    padded = reference.padded_zmp(n)
    state = controller.initial_state(reference.zmp[0])
    cycle = []
    for k in range(reference.sample_count):
        window = padded[k : k + n + 1]
        start = time.perf_counter()
        state, _ = controller.step(state, window)
        cycle.append(time.perf_counter() - start)
    walk = []
    for _ in range(args.repeat):
        start = time.perf_counter()
        controller.run(zmp_reference(ten_step_plan()))
        walk.append(time.perf_counter() - start)
    median, p99 = percentiles(np.array(cycle))
    print(f"preview cycle ({len(cycle)} cycles, N={n}): median {median * 1e6:.1f} us, "
          f"p99 {p99 * 1e6:.1f} us, "
          f"real-time factor {0.005 / median:.0f}")
    median, p99 = percentiles(np.array(walk))
    print(f"10-step walk ({reference.sample_count} samples, reference + preview, {args.repeat} runs): "
          f"median {median * 1e3:.2f} ms, p99 {p99 * 1e3:.2f} ms")


if __name__ == "__main__":
    main()
