"""Velocity walk cycle times: one ``VelocityWalker.advance()`` per 0.1 s MPC period.

Usage: python benchmarks/bench_velocity.py [--passes P] [--json] [--long MINUTES [--window S]
[--history-seconds S]] [--aged MINUTES [--window S]]

Three walks (forward 0.25 m/s, lateral 0.1 m/s, turning 0.2 m/s at 0.2 rad/s), each 6 s at the
command then 3 s at zero (a stop), ``P`` passes each (3 by default), garbage collector off,
first pass of each walk's first cycles included (no separate warm-up: a controller pays them).
Prints, per walk, the median and p99 over all cycles of all passes and the p99 of each cycle's
fastest pass (the figure without most preemptions of a loaded machine), with the load average.
Only the public ``VelocityWalker`` API is used, so the same script times any version of it
(``PYTHONPATH=<old checkout> python benchmarks/bench_velocity.py``).

``--long MINUTES`` walks forward at 0.2 m/s turning at 0.05 rad/s for that long instead and
prints the cycle median over the 50 s after the first minute and over the walk's last 50 s, with
the supports walked: whether a cycle's cost grows with the length of the walk. It also prints,
every ``--window`` simulated seconds (120 by default), the cycle median and p99 of that window
and the process's resident memory then (``/proc/self/statm``, else ``resource.getrusage``'s
peak), garbage collector on (a long-running controller's setting). ``--history-seconds S``
walks with ``VelocityWalker(history_seconds=S)`` (records of the last ``S`` seconds only, caches
bounded); without it the walker keeps every record (its default).

``--aged MINUTES`` times, side by side, a walker that keeps everything and one with
``history_seconds=10`` walking that long against a young walker (the same command, restarted
every 2 minutes after a first minute), one cycle of each in a random order every period, and
prints per ``--window`` the ratio of their medians to the young one's: growth with the walk's
length without the drift of a shared machine's load (the version timed must have
``history_seconds``).
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import random
import resource
import time

import numpy as np

from mpcwalk.com.velocity import VelocityWalker

WALKS = {"forward": (0.25, 0.0, 0.0), "lateral": (0.0, 0.1, 0.0), "turning": (0.2, 0.0, 0.2)}
WALK_S, STOP_S = 6.0, 3.0


def one_pass(command) -> np.ndarray:
    """Cycle times [s] of one walk."""
    walker = VelocityWalker()
    walker.set_velocity(*command)
    period = walker.params.sampling_period
    stop, end = round(WALK_S / period), round((WALK_S + STOP_S) / period)
    times = []
    gc.disable()
    try:
        while walker.sample < end:
            if walker.sample >= stop and not walker.command.is_zero:
                walker.set_velocity(0.0, 0.0, 0.0)
            start = time.perf_counter()
            walker.advance()
            times.append(time.perf_counter() - start)
    finally:
        gc.enable()
    return np.array(times)


def resident_mb() -> float:
    """Resident memory of this process [MB] (``/proc/self/statm``; peak RSS where it is absent)."""
    try:
        with open("/proc/self/statm") as statm:
            return int(statm.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1e6
    except OSError:
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e3


def long_walk(minutes: float, window_s: float = 120.0, history_seconds: float | None = None) -> dict:
    """Cycle medians [us] early and late in a walk of ``minutes``, per window with the RSS."""
    walker = (VelocityWalker() if history_seconds is None
              else VelocityWalker(history_seconds=history_seconds))
    walker.set_velocity(0.2, 0.0, 0.05)
    cycles = round(minutes * 60.0 / walker.qp.period)
    window = round(50.0 / walker.qp.period)
    per_window = max(1, round(window_s / walker.qp.period))
    times = np.zeros(cycles)
    windows = []
    load_start, rss_start = os.getloadavg(), 0.0
    for index in range(cycles):
        start = time.perf_counter()
        walker.advance()
        times[index] = time.perf_counter() - start
        if index == 0:  # the compiled kernels loaded
            rss_start = resident_mb()
        if (index + 1) % per_window == 0 or index + 1 == cycles:
            chunk = times[len(windows) * per_window: index + 1]
            windows.append({"end_s": round((index + 1) * walker.qp.period, 3),
                            "median_us": float(np.median(chunk) * 1e6),
                            "p99_us": float(np.percentile(chunk, 99) * 1e6),
                            "rss_mb": round(resident_mb(), 2)})
    early = times[round(60.0 / walker.qp.period):][:window]
    return {"minutes": minutes, "history_seconds": history_seconds,
            "supports": getattr(walker, "support_count", len(walker.supports)),
            "median_after_1_min_us": float(np.median(early) * 1e6),
            "median_last_50_s_us": float(np.median(times[-window:]) * 1e6),
            "rss_start_mb": round(rss_start, 2), "rss_end_mb": round(resident_mb(), 2),
            "load_average_start": [round(v, 2) for v in load_start],
            "load_average_end": [round(v, 2) for v in os.getloadavg()], "windows": windows}


def aged_walks(minutes: float, window_s: float = 120.0) -> list[dict]:
    """Per window: cycle medians [us] of a full, a bounded and a young walker, interleaved."""
    def young() -> VelocityWalker:
        walker = VelocityWalker()
        walker.set_velocity(0.2, 0.0, 0.05)
        walker.advance(round(60.0 / walker.qp.period))
        return walker

    walkers = {"full": VelocityWalker(), "young": young()}
    try:
        walkers["bounded"] = VelocityWalker(history_seconds=10.0)
    except TypeError:  # a version without it: the full walker alone against the young one
        pass
    for name in walkers:
        if name != "young":
            walkers[name].set_velocity(0.2, 0.0, 0.05)
    period = walkers["full"].qp.period
    per_window, order = max(1, round(window_s / period)), list(walkers)
    times = {name: np.zeros(per_window) for name in walkers}
    rows, generator = [], random.Random(0)
    for index in range(round(minutes * 60.0 / period)):
        generator.shuffle(order)
        for name in order:
            start = time.perf_counter()
            walkers[name].advance()
            times[name][index % per_window] = time.perf_counter() - start
        if walkers["young"].time >= 180.0:
            walkers["young"] = young()
        if (index + 1) % per_window == 0:
            medians = {name: float(np.median(t) * 1e6) for name, t in times.items()}
            row = {"end_s": round((index + 1) * period, 3), "load_average": round(os.getloadavg()[0], 2)}
            for name, median in medians.items():
                row[f"{name}_us"] = median
                row[f"{name}_over_young"] = median / medians["young"]
            rows.append(row)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--passes", type=int, default=3)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--long", type=float, metavar="MINUTES")
    parser.add_argument("--window", type=float, default=120.0, metavar="SECONDS")
    parser.add_argument("--history-seconds", type=float, metavar="SECONDS")
    parser.add_argument("--aged", type=float, metavar="MINUTES")
    args = parser.parse_args()
    if args.aged:
        rows = aged_walks(args.aged, args.window)
        if args.json:
            print(json.dumps(rows, indent=2))
            return
        names = [name for name in ("full", "bounded", "young") if f"{name}_us" in rows[0]]
        for row in rows:
            medians = ", ".join(f"{name} {row[f'{name}_us']:6.1f}" for name in names)
            ratios = ", ".join(f"{name} / young {row[f'{name}_over_young']:.3f}" for name in names[:-1])
            print(f"to {row['end_s']:7.1f} s: {medians} us; {ratios} (load {row['load_average']})")
        return
    if args.long:
        result = long_walk(args.long, args.window, args.history_seconds)
        if args.json:
            print(json.dumps(result, indent=2))
            return
        print(f"load average {result['load_average_start']} -> {result['load_average_end']}, "
              f"history_seconds {result['history_seconds']}")
        for row in result["windows"]:
            print(f"  to {row['end_s']:7.1f} s: median {row['median_us']:6.1f} us, "
                  f"p99 {row['p99_us']:7.1f} us, RSS {row['rss_mb']:7.1f} MB")
        print(f"{result['minutes']:g} min, {result['supports']} supports: cycle median "
              f"{result['median_after_1_min_us']:.1f} us after the first minute, "
              f"{result['median_last_50_s_us']:.1f} us over the last 50 s; RSS "
              f"{result['rss_start_mb']:.1f} MB after the first cycle -> "
              f"{result['rss_end_mb']:.1f} MB")
        return
    one_pass(WALKS["forward"])  # imports, compiled kernels
    results = {"load_average_start": [round(v, 2) for v in os.getloadavg()]}
    for name, command in WALKS.items():
        passes = np.array([one_pass(command) for _ in range(args.passes)])
        results[name] = {"command": command, "cycles": int(passes.size),
                         "median_us": float(np.median(passes) * 1e6),
                         "p99_us": float(np.percentile(passes, 99) * 1e6),
                         "p99_fastest_of_passes_us": float(np.percentile(passes.min(axis=0), 99) * 1e6)}
    results["load_average_end"] = [round(v, 2) for v in os.getloadavg()]
    if args.json:
        print(json.dumps(results, indent=2))
        return
    print(f"load average {results['load_average_start']} -> {results['load_average_end']}")
    for name in WALKS:
        r = results[name]
        print(f"{name:8s} {r['command']}: median {r['median_us']:8.1f} us, p99 {r['p99_us']:8.1f} us, "
              f"p99 fastest of passes {r['p99_fastest_of_passes_us']:8.1f} us ({r['cycles']} cycles)")


if __name__ == "__main__":
    main()
