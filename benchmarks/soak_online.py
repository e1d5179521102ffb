"""Soak of the online walker: a planner appends footsteps for as long as the walk goes on.

The walker (default ring history of 10 s) runs ``--cycles`` control cycles of preview control
(one 5 ms sample a cycle) or of the QP (one MPC period a cycle, 0.1 s by default). Whenever
fewer than ``--lookahead`` supports are planned beyond the first open one, the planner appends
one step (0.15 m forward, turning 4 degrees, so the robot walks in circles); every tenth change
replaces the last planned step instead. Per window of ``--window`` cycles it reports the
resident set size (``/proc/self/statm``), the median and 99th percentile of the cycle time (the
walker's whole cycle: generator, history, window upkeep) in wall-clock and in CPU time (the
machine may be shared: CPU time is what the cycle costs), the median CPU time of a change and of
the first cycle after it, and the number of supports so far.

Usage::

    python benchmarks/soak_online.py --generator preview --cycles 1000000 [--csv FILE]
    python benchmarks/soak_online.py --generator qp --cycles 100000 [--csv FILE]

Targets (issue 13): RSS flat within 10 MB after warm-up; p99 with no upward trend; the change
and the first cycle after it costing the same at step 10 and at step 10,000, within 20 %.
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import sys
import time

import numpy as np

from mpcwalk.com.mpc import QpParameters, QpWalkingMpc
from mpcwalk.com.online import OnlineWalker, PreviewStreaming
from mpcwalk.com.preview import PreviewController, compute_gains
from mpcwalk.params import WalkingParameters
from mpcwalk.steps.footsteps import stepseq

PARAMS = WalkingParameters(single_support_time=0.7, double_support_time=0.1, final_phase_time=1.0)
STEP_FORWARD = 0.15  # [m]
STEP_TURN = math.radians(4.0)  # [rad]
_PAGE = os.sysconf("SC_PAGE_SIZE")


def rss_mb() -> float:
    """Resident set size of this process [MB]."""
    with open("/proc/self/statm") as stream:
        return int(stream.read().split()[1]) * _PAGE / 1e6


def make_generator(name: str):
    """Preview control, or the QP with the benchmarks' settings (0.1 s x 16 periods)."""
    if name == "preview":
        gains = compute_gains(PARAMS.com_height, PARAMS.sampling_period, PARAMS.preview_time)
        return PreviewStreaming(PreviewController(gains))
    return QpWalkingMpc(PARAMS, QpParameters(cost="herdt", jerk_weight=1e-3, zmp_margin=0.02))


def next_step(last, variant: int = 0):
    """A feasible step after the support ``last`` (``variant`` shortens it a little)."""
    side = last.side.other
    return last.relative(STEP_FORWARD - 0.02 * variant, side.sign * PARAMS.feet_spacing, STEP_TURN, side)


class Planner:
    """Keeps ``lookahead`` supports planned beyond the first open one; times every change."""

    def __init__(self, walker: OnlineWalker, lookahead: int):
        self.walker, self.lookahead = walker, lookahead
        self.changes = 0

    def maybe_change(self) -> tuple[float, float] | None:
        """Append (or, one time in ten, replace) a step if needed; its wall and CPU times [s]."""
        walker = self.walker
        rolling = walker.rolling
        count = rolling.support_count
        if count - walker.first_open_support() >= self.lookahead:
            return None
        self.changes += 1
        last = rolling.support(count - 1)
        start, cpu = time.perf_counter(), time.process_time()
        if self.changes % 10 == 0 and count - 1 >= walker.first_open_support():
            walker.replace([next_step(rolling.support(count - 2), variant=1)], count - 1)
        else:
            walker.append([next_step(last)])
        return time.perf_counter() - start, time.process_time() - cpu


def soak(generator: str, cycles: int, window: int, lookahead: int, changes_out=None,
         look_ahead: bool = True):
    """Run the soak; yield one row per window (and write every change to ``changes_out``).

    ``lookahead``: supports the planner keeps planned; ``look_ahead``: the walker walks every
    change ahead on the QP's twin (the default; not the same look-ahead).
    """
    plan = stepseq([(0, 0.095, 0), (0.15, -0.19, 4), (0.15, 0.19, 4)], PARAMS)
    walker = OnlineWalker(make_generator(generator), plan, PARAMS, look_ahead=look_ahead)
    planner = Planner(walker, lookahead)
    cycle_times = np.empty(window)
    cycle_cpu = np.empty(window)
    change_times: list[tuple[float, float]] = []
    after_times: list[tuple[float, float]] = []
    done, started = 0, time.perf_counter()
    while done < cycles:
        for index in range(window):
            change = planner.maybe_change()
            start, cpu = time.perf_counter(), time.process_time()
            walker.advance()
            elapsed, elapsed_cpu = time.perf_counter() - start, time.process_time() - cpu
            cycle_times[index], cycle_cpu[index] = elapsed, elapsed_cpu
            if change is not None:
                change_times.append(change)
                after_times.append((elapsed, elapsed_cpu))
                if changes_out is not None:
                    changes_out.write(f"{walker.rolling.support_count},{1e6 * change[0]:.2f},"
                                      f"{1e6 * change[1]:.2f},{1e6 * elapsed:.2f},"
                                      f"{1e6 * elapsed_cpu:.2f}\n")
        done += window
        changes = np.array(change_times).reshape(-1, 2)
        after = np.array(after_times).reshape(-1, 2)
        row = {
            "cycles": done,
            "walk_time_s": walker.sample * PARAMS.sampling_period,
            "supports": walker.rolling.support_count,
            "rss_mb": rss_mb(),
            "cycle_median_us": 1e6 * float(np.median(cycle_times)),
            "cycle_p99_us": 1e6 * float(np.percentile(cycle_times, 99)),
            "cycle_cpu_median_us": 1e6 * float(np.median(cycle_cpu)),
            "cycle_cpu_p99_us": 1e6 * float(np.percentile(cycle_cpu, 99)),
            "change_cpu_median_us": 1e6 * float(np.median(changes[:, 1])) if len(changes) else math.nan,
            "after_change_cpu_median_us": 1e6 * float(np.median(after[:, 1])) if len(after) else math.nan,
            "changes": len(changes),
            "wall_s": time.perf_counter() - started,
        }
        change_times.clear()
        after_times.clear()
        yield row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--generator", choices=("preview", "qp"), default="preview")
    parser.add_argument("--cycles", type=int, default=1_000_000)
    parser.add_argument("--window", type=int, default=10_000)
    parser.add_argument("--lookahead", type=int, default=3, help="supports planned ahead")
    parser.add_argument("--csv", help="write the rows to this CSV file")
    parser.add_argument("--changes-csv", help="write every change (supports, change_us, after_us)")
    parser.add_argument("--no-look-ahead", action="store_true",
                        help="changes are not walked ahead on the QP's twin")
    args = parser.parse_args()
    rows = []
    writer = None
    stream = open(args.csv, "w", newline="") if args.csv else None
    changes = open(args.changes_csv, "w") if args.changes_csv else None
    if changes is not None:
        changes.write("supports,change_us,change_cpu_us,first_cycle_after_us,first_cycle_after_cpu_us\n")
    try:
        for row in soak(args.generator, args.cycles, args.window, args.lookahead, changes,
                        not args.no_look_ahead):
            rows.append(row)
            if stream is not None:
                if writer is None:
                    writer = csv.DictWriter(stream, fieldnames=list(row))
                    writer.writeheader()
                writer.writerow(row)
                stream.flush()
            print(" ".join(f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v}"
                           for k, v in row.items()), flush=True)
    finally:
        for file in (stream, changes):
            if file is not None:
                file.close()
    warm = rows[len(rows) // 10:] if len(rows) >= 10 else rows[1:] or rows
    rss = [r["rss_mb"] for r in warm]
    p99 = np.array([r["cycle_cpu_p99_us"] for r in warm])
    slope = float(np.polyfit(np.arange(len(p99)), p99, 1)[0]) if len(p99) > 1 else 0.0
    print(f"after warm-up: RSS {min(rss):.1f}..{max(rss):.1f} MB (spread {max(rss) - min(rss):.2f} MB); "
          f"cycle CPU-time p99 {p99.min():.1f}..{p99.max():.1f} us, trend {slope:+.3f} us per window",
          file=sys.stderr)


if __name__ == "__main__":
    main()
