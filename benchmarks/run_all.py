"""Full benchmark run: cases, placo peer, scaling, profiles; writes benchmarks/results/.

Usage: python benchmarks/run_all.py [--quick] [--out DIR]

Writes ``results.json`` (``mpcwalk bench --json`` plus ``scaling``, ``targets`` and ``profiles``),
``scaling.png`` and ``report.md`` (with the README's performance table).
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import pstats
import sys
import time
from pathlib import Path

import numpy as np

from mpcwalk.bench import (
    Progress,
    bench_parameters,
    default_walk,
    in_child,
    native_stdout_to_stderr,
    no_gc,
    run_benchmarks,
)
from mpcwalk.params import WalkingParameters
from mpcwalk.steps.footsteps import stepseq

HERE = Path(__file__).resolve().parent
#: Repetitions of every scaling measurement; the fastest is kept.
REPEATS = 3
#: Targets of issue 10: (key, description, threshold, how the figure compares).
TARGETS = (("qp_over_preview_median", "default walk: QP cycle median <= 2x preview control's", 2.0, "<="),
           ("constrained_over_preview_median",
            "constrained walks: QP cycle median <= 5x preview control's (worst walk)", 5.0, "<="),
           ("qp_p99_fastest_of_passes_s", "QP cycle p99 of each cycle's fastest pass <= 100 us "
            "(worst walk, default walk included)", 100e-6, "<="),
           ("placo_replan_over_qp_cycle", "placo replan >= 100x a QP cycle (tight loops)", 100.0, ">="),
           ("placo_replan_over_qp_cycle_interleaved", "the same, interleaved cycle by cycle "
            "(reported, no target)", None, "report"),
           ("pipeline_qp_p99_fraction", "whole pipeline (qp) p99 <= 5 % of the period", 0.05, "<="),
           ("pipeline_preview_p99_fraction", "whole pipeline (preview) p99 <= 5 % of the period",
            0.05, "<="))
#: The default back end's case on the default walk.
DEFAULT_QP = "qp cycle warm (daqp)"
#: The velocity-driven walk's case (issue 12's controller), one of issue 10's constrained walks.
VELOCITY_QP = "velocity qp cycle (velocity walk)"
#: Per constrained walk: (key prefix, description, threshold, sense, unit).
WALK_TARGETS = (("over_preview_median", "QP cycle median <= 5x preview control's on the walk", 5.0,
                 "<=", "x"),
                ("p99_fastest_of_passes_s", "QP cycle p99 of each cycle's fastest pass <= 100 us",
                 100e-6, "<=", "us"),
                ("constrained_fraction", "constraints bind in >= 30 % of the cycles", 0.3, ">=",
                 "%"))


def slope(x, y) -> float | None:
    """Log-log slope of ``y`` against ``x`` (None with fewer than two finite points)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    keep = np.isfinite(y) & (y > 0)
    return float(np.polyfit(np.log(x[keep]), np.log(y[keep]), 1)[0]) if keep.sum() >= 2 else None


def qp_states(reference, starts: int):
    """States to start QP cycles from, spread over the walking part of the default MPC's walk
    (the preview walk if it fails)."""
    from mpcwalk.com.mpc import QpState, QpWalkingMpc

    try:
        trajectory = QpWalkingMpc(reference.params).run(reference)
    except Exception:  # noqa: BLE001 - the preview walk is a fine source of states too
        from mpcwalk.com.preview import PreviewController, compute_gains

        trajectory = PreviewController(compute_gains()).run(reference)
    phases = reference.schedule.phases  # from the first ZMP shift to the last landing
    samples = np.linspace(phases[1].start_sample, phases[-2].start_sample, starts).astype(int)
    states = [np.stack([trajectory.com_position[k, :2], trajectory.com_velocity[k, :2],
                        trajectory.com_acceleration[k, :2]]) for k in samples]
    return [QpState(s, trajectory.jerk[max(k - 1, 0)].copy(), int(k)) for s, k in zip(states, samples)]


def _qp_point(reference, states, period: float, horizon: float, sampling: str | None,
              budget: float):
    """Cold then warm QP cycle times from each state (the fastest of :data:`REPEATS`)."""
    from mpcwalk.com.mpc import QpParameters, QpWalkingMpc

    extra = {"constraint_sampling": sampling} if sampling else {}
    try:
        mpc = QpWalkingMpc(reference.params, QpParameters(period=period, horizon_time=horizon, **extra))
        mpc.check_reference(reference)
    except Exception as error:  # noqa: BLE001 - reported in the point
        yield {"N": round(horizon / period), "period_s": period, "horizon_s": horizon, "samples": 0,
               "failed": None, "warm_median_s": None, "cold_median_s": None,
               "error": f"{type(error).__name__}: {error}".splitlines()[0]}
        return
    warm, cold, failed, deadline = [], [], 0, time.perf_counter() + budget
    with no_gc():
        for state in states:
            if len(warm) >= 3 and time.perf_counter() > deadline:
                break
            try:
                pairs = []
                for _ in range(REPEATS):  # the fastest of a few: the cores are shared
                    mpc.reset()
                    start = time.perf_counter()
                    after = mpc.cycle(state, reference).state
                    middle = time.perf_counter()
                    mpc.cycle(after, reference)
                    pairs.append((middle - start, time.perf_counter() - middle))
                cold.append(min(p[0] for p in pairs))
                warm.append(min(p[1] for p in pairs))
            except Exception:  # noqa: BLE001 - counted
                failed += 1
    point = {"N": mpc.period_count, "period_s": period, "horizon_s": horizon, "failed": failed,
             "samples": len(warm)}
    for key, times in (("warm", warm), ("cold", cold)):
        point[f"{key}_median_s"] = float(np.median(times)) if times else None
        point[f"{key}_p99_s"] = float(np.percentile(times, 99)) if times else None
    yield point


def qp_point(reference, states, period: float, horizon: float, sampling: str | None = None,
             budget: float = 8.0) -> dict:
    """:func:`_qp_point` in a child process stopped after ``3 budget`` (a failing solve can
    iterate for minutes at large N)."""
    values, _ = in_child(_qp_point, (reference, states, period, horizon, sampling, budget),
                         3 * budget + 5.0)
    empty = {"N": round(horizon / period), "period_s": period, "horizon_s": horizon, "samples": 0,
             "failed": None, "warm_median_s": None, "cold_median_s": None, "timed_out": True}
    return values[0] if values else empty


def fastest(function, repeats: int = REPEATS) -> float:
    """The shortest of ``repeats`` timed calls of ``function()`` [s]."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


def straight_plan(steps: int, params: WalkingParameters):
    """``steps`` straight 0.2 m steps then feet together."""
    triples = [(0.0, 0.095, 0.0)] + [(0.2, 0.19 * (-1) ** (i + 1), 0.0) for i in range(steps - 1)]
    triples.append((0.0, 0.19 * (-1) ** steps, 0.0))
    return stepseq(triples, params=params)


def scaling(quick: bool, say) -> dict:
    """QP cycle against N (fixed horizon time, fixed period) and steps; gains against preview."""
    from mpcwalk.com.preview import PreviewController, compute_gains
    from mpcwalk.steps.reference import zmp_reference

    _, params, _ = default_walk()
    walks: dict[float, tuple] = {}

    def walk(period: float):  # default footsteps, double support >= max(period, 0.1 s)
        double = round(max(period, params.double_support_time), 9)
        if double not in walks:
            reference = default_walk(bench_parameters(double))[2]
            walks[double] = reference, qp_states(reference, 6 if quick else 16)
        return walks[double]

    result = {"fixed_horizon_time": [], "fixed_horizon_time_mpc_samples": [], "fixed_period": []}
    for n in (8, 32, 160) if quick else (8, 16, 32, 64, 160, 320):
        say(f"scaling: QP N={n}")
        result["fixed_horizon_time"].append(qp_point(*walk(1.6 / n), 1.6 / n, 1.6))
        result["fixed_horizon_time_mpc_samples"].append(
            qp_point(*walk(1.6 / n), 1.6 / n, 1.6, "mpc_samples"))
        result["fixed_period"].append(qp_point(*walk(0.1), 0.1, 0.1 * n))
    steps_result = []
    for steps in ((2, 8) if quick else (2, 4, 8, 16, 32)):
        say(f"scaling: {steps} steps")
        plan = straight_plan(steps, params)
        ref = zmp_reference(plan, params)
        point = qp_point(ref, qp_states(ref, 6 if quick else 12), 0.1, 1.6)
        point["steps"] = steps
        point["preview_walk_s"] = fastest(
            lambda: PreviewController(compute_gains()).run(zmp_reference(plan, params)))  # noqa: B023
        point["placo_plan_s"] = placo_plan_time(plan, params) if steps <= 16 else None
        steps_result.append(point)
    result["steps"] = steps_result
    gains = []
    for preview_time in ((0.4, 1.6) if quick else (0.4, 0.8, 1.6, 3.2, 6.4)):
        gains.append({"preview_time_s": preview_time, "N": round(preview_time / 0.005),
                      "fastest_s": fastest(lambda: compute_gains(preview_time=preview_time))})  # noqa: B023
    result["gains"] = gains

    def fit(points, x, y):
        return slope([p[x] for p in points], [p[y] if p[y] is not None else np.nan for p in points])

    result["slopes"] = {
        "qp_warm_vs_N_fixed_horizon_time": fit(result["fixed_horizon_time"], "N", "warm_median_s"),
        "qp_warm_vs_N_fixed_horizon_time_mpc_samples": fit(
            result["fixed_horizon_time_mpc_samples"], "N", "warm_median_s"),
        "qp_warm_vs_N_fixed_period": fit(result["fixed_period"], "N", "warm_median_s"),
        "qp_warm_vs_steps": fit(steps_result, "steps", "warm_median_s"),
        "preview_walk_vs_steps": fit(steps_result, "steps", "preview_walk_s"),
        "placo_plan_vs_steps": fit([p for p in steps_result if p["placo_plan_s"]], "steps",
                                   "placo_plan_s"),
        "gains_vs_preview_samples": fit(gains, "N", "fastest_s"),
    }
    return result


def placo_plan_time(plan, params) -> float | None:
    """One placo plan of ``plan`` [s] (timing made placo-compatible), or None without placo."""
    try:
        from mpcwalk.bench.peer import PlacoPeer, peer_walking_parameters

        return fastest(PlacoPeer(plan, peer_walking_parameters(params)).plan, 2)
    except Exception:  # noqa: BLE001
        return None


def plot_scaling(result: dict, path: Path) -> None:
    """Three panels: QP cycle against N, against steps; gains against preview samples."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    figure, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    labels = {"fixed_horizon_time": "horizon 1.6 s, default constraint sampling",
              "fixed_horizon_time_mpc_samples": "horizon 1.6 s, ZMP at MPC samples",
              "fixed_period": "period 0.1 s, default constraint sampling"}
    for key, label in labels.items():
        points = [p for p in result[key] if p["warm_median_s"]]
        axes[0].loglog([p["N"] for p in points], [p["warm_median_s"] for p in points], "o-",
                       label=f"{label} (slope {result['slopes'][f'qp_warm_vs_N_{key}'] or 0:.2f})")
    axes[0].set(xlabel="MPC periods N in the horizon",
                ylabel="warm QP cycle, median over states [s]",
                title="QP cycle against horizon length")
    steps = result["steps"]
    for key, label in (("warm_median_s", "QP cycle (warm)"), ("preview_walk_s", "preview, whole walk"),
                       ("placo_plan_s", "placo plan, whole walk")):
        points = [p for p in steps if p.get(key)]
        axes[1].loglog([p["steps"] for p in points], [p[key] for p in points], "o-", label=label)
    axes[1].set(xlabel="steps in the plan", ylabel="time [s]", title="Against the plan's length")
    gains = result["gains"]
    axes[2].loglog([g["N"] for g in gains], [g["fastest_s"] for g in gains], "o-",
                   label=f"slope {result['slopes']['gains_vs_preview_samples'] or 0:.2f}")
    axes[2].set(xlabel="preview samples N", ylabel="compute_gains, fastest of 3 [s]",
                title="Gain computation against preview time")
    ticks = ([p["N"] for p in result["fixed_period"]], [p["steps"] for p in steps], [g["N"] for g in gains])
    for axis, values in zip(axes, ticks):
        axis.set_xticks(values, [str(v) for v in values])
        axis.xaxis.set_minor_locator(matplotlib.ticker.NullLocator())
        axis.grid(True, which="both", alpha=0.3)
        axis.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def profile(function, top: int = 10, sort: str = "tottime", only: str = "") -> str:
    """cProfile of ``function()``: the ``top`` functions (whose path contains ``only``)."""
    profiler = cProfile.Profile()
    profiler.runcall(function)
    stream = io.StringIO()
    pstats.Stats(profiler, stream=stream).sort_stats(sort).print_stats(only, top)
    lines = [line for line in stream.getvalue().splitlines() if line.strip()]
    start = next((i for i, line in enumerate(lines) if "ncalls" in line), 0)
    return "\n".join(lines[start: start + top + 1])


def case(report: dict, name: str) -> dict | None:
    """The case called ``name`` if it was measured."""
    found = next((c for c in report["cases"] if c["name"] == name), None)
    return found if found and not found.get("unavailable") else None


def targets(report: dict) -> list[dict]:
    """The issue's figures against their targets (``quiet``: p99 of each sample's fastest pass)."""
    cases = {name: case(report, name) for name in (DEFAULT_QP, "pipeline (qp)", "pipeline (preview)",
                                                   "preview cycle")}
    constrained = constrained_cases(report)
    period = report["walk"]["sampling_period_s"]

    def fractions(name: str):
        found = cases[name]
        if not found:
            return None, None
        quiet = found.get("p99_min_of_passes_s")
        return found["p99_fraction_of_period"], None if quiet is None else quiet / period

    qp, preview = cases[DEFAULT_QP], cases["preview cycle"]
    ratio = qp["median_s"] / preview["median_s"] if qp and preview else None
    worst = max((c["over_preview_cycle_median"] for c in constrained), default=None)
    quiet = [c.get("p99_min_of_passes_s") for c in ([qp] if qp else []) + constrained]
    quiet = max((q for q in quiet if q is not None), default=None)
    peer = report["peer"]
    figures = {"qp_over_preview_median": (ratio, None),
               "constrained_over_preview_median": (worst, None),
               "qp_p99_fastest_of_passes_s": (quiet, None),
               "placo_replan_over_qp_cycle": (peer.get("placo_replan_over_qp_cycle"), None),
               "placo_replan_over_qp_cycle_interleaved": (
                   peer.get("placo_replan_over_qp_cycle_interleaved"), None),
               "pipeline_qp_p99_fraction": fractions("pipeline (qp)"),
               "pipeline_preview_p99_fraction": fractions("pipeline (preview)")}
    rows = []
    for key, text, threshold, sense in TARGETS:
        value, quiet = figures[key]
        rows.append(_row(key, text, value, quiet, threshold, sense))
    for found in constrained:
        walk = walk_name(found)
        values = {"over_preview_median": found.get("over_preview_cycle_median"),
                  "p99_fastest_of_passes_s": found.get("p99_min_of_passes_s"),
                  "constrained_fraction": found.get("constrained_fraction")}
        for key, text, threshold, sense, unit in WALK_TARGETS:
            rows.append(_row(f"{key}[{walk}]", f"{walk} walk: {text}", values[key], None,
                             threshold, sense, unit))
    return rows


def _row(key, text, value, quiet, threshold, sense, unit=None) -> dict:
    if sense == "report":
        met = "reported" if value is not None else None
    else:
        met = None if value is None else (value >= threshold if sense == ">=" else value <= threshold)
    return {"key": key, "target": text, "value": value, "quiet": quiet, "threshold": threshold,
            "met": met, "unit": unit}


def constrained_cases(report: dict) -> list[dict]:
    """The measured cases of issue 10's constrained walks (pushed, seed timing, velocity)."""
    return [c for c in report["cases"] if not c.get("unavailable")
            and (c["name"].startswith(DEFAULT_QP[:-1] + ", ") or c["name"] == VELOCITY_QP)]


def walk_name(found: dict) -> str:
    """``pushed``, ``seed timing`` or ``velocity`` for a constrained walk's case."""
    if found["name"] == VELOCITY_QP:
        return "velocity"
    return found["name"][len(DEFAULT_QP[:-1] + ", "):-1]


def qp_breakdown(reference) -> str:
    """Where a default QP cycle spends its time: build, solver, the rest; iterations; size."""
    from mpcwalk.bench import qp_cycle_times
    from mpcwalk.com.mpc import QpWalkingMpc

    mpc = QpWalkingMpc(reference.params)
    outside = np.median(qp_cycle_times(mpc, reference, 1, False, 30.0)[0])  # the whole cycle() call
    d = mpc.run(reference).diagnostics
    build, solve, iterations = (np.asarray(d[k]) for k in ("build_times", "solve_times", "iterations"))
    problem = mpc.condensed.build(mpc.cycle_data(mpc.initial_state(reference.zmp[0]), reference))
    slow = solve >= np.percentile(solve, 90)

    def us(seconds: float) -> str:
        return _fmt(seconds, 1e6, "us", 0)

    rest = outside - np.median(build) - np.median(solve)
    return "\n".join([
        f"QP size: {problem.H.shape[0]} variables, {int(np.isfinite(problem.u).sum())} inequality "
        f"rows ({len(problem.u)} with padding), {len(problem.b)} equalities",
        f"median cycle() {us(outside)}: solver (update, solve, check) {us(np.median(solve))} "
        f"({np.median(solve) / outside:.0%}), build {us(np.median(build))} "
        f"({np.median(build) / outside:.0%}), the rest (cycle data, warm-start guess, rollout) "
        f"{us(rest)} ({rest / outside:.0%})",
        f"solver p99 {us(np.percentile(solve, 99))}; iterations median {np.median(iterations):g}, max "
        f"{iterations.max()}; the slowest 10 % of solves take {np.median(iterations[slow]):g} "
        f"iterations and {us(np.median(solve[slow]))}; fallbacks to a cold solve: "
        f"{d['fallbacks']['count']}"])


def walk_profiles(missed: set, say) -> dict[str, str]:
    """cProfile of every constrained walk with a missed speed target (mpcwalk functions)."""
    found = {}
    walks = {key[key.index("[") + 1: -1] for key in missed
             if "[" in key and not key.startswith("constrained_fraction")}
    for name in sorted(walks):
        say(f"profile: {name} walk")
        try:
            if name == "velocity":
                from mpcwalk.bench.velocity import velocity_passes

                run = lambda: velocity_passes(1)  # noqa: E731
            else:
                from mpcwalk.bench.walks import constrained_walks, run_walk
                from mpcwalk.com.mpc import QpWalkingMpc

                walk = next(w for w in constrained_walks() if w.name == name)
                mpc = QpWalkingMpc(walk.params, walk.qp_params)
                run = lambda: run_walk(mpc, walk)  # noqa: E731, B023
            run()  # compiled kernels loaded
            found[f"{name} walk, cProfile: mpcwalk functions by own time"] = profile(
                run, 14, "tottime", "mpcwalk")
        except Exception as error:  # noqa: BLE001
            found[f"{name} walk"] = f"unavailable: {type(error).__name__}: {error}"
    return found


def profiles(report: dict, rows: list[dict], say) -> dict[str, str]:
    """Profile the stages behind every missed (or unmeasured) target."""
    from mpcwalk.com.preview import PreviewController, compute_gains

    _, params, reference = default_walk()
    found = {}
    missed = {row["key"] for row in rows if row["met"] is not True}
    if missed & {"qp_over_preview_median", "placo_replan_over_qp_cycle", "pipeline_qp_p99_fraction"}:
        say("profile: QP walk")
        try:
            from mpcwalk.com.mpc import QpWalkingMpc

            mpc = QpWalkingMpc(params)
            found["qp cycle: breakdown"] = qp_breakdown(reference)
            found["qp walk (default back end), cProfile: mpcwalk functions by cumulative time"] = (
                profile(lambda: mpc.run(reference), 14, "cumulative", "mpcwalk"))
        except Exception as error:  # noqa: BLE001
            found["qp walk (default back end)"] = f"unavailable: {type(error).__name__}: {error}"
    found.update(walk_profiles(missed, say))
    if missed & {"pipeline_qp_p99_fraction", "pipeline_preview_p99_fraction"}:
        say("profile: whole-body IK")
        from mpcwalk.body.robots import robot_description
        from mpcwalk.body.wholebody import WholeBodyGenerator

        trajectory = PreviewController(compute_gains()).run(reference)
        generator = WholeBodyGenerator(robot_description("hrp2like"))
        found["ik over the walk, cProfile by own time"] = profile(lambda: generator.solve(trajectory))
    return found


def _fmt(value, scale: float, unit: str, digits: int = 1) -> str:
    return "n/a" if value is None else f"{value * scale:,.{digits}f} {unit}".rstrip()


def readme_table(report: dict) -> str:
    """The README's performance table: the cases a user compares, then placo's plan and replan."""
    from mpcwalk.bench import format_table

    keep = ("preview cycle", DEFAULT_QP, "qp cycle cold (daqp)", "qp cycle warm (proxsuite)",
            "qp cycle warm (qpsolvers:proxqp)", "ik cycle", "multibody zmp cycle",
            "pipeline (preview)", "pipeline (qp)", VELOCITY_QP)
    table = format_table({**report, "cases": [c for c in report["cases"]
                                              if c["name"] in keep or c["name"].startswith(DEFAULT_QP[:-1])]})
    peer = report["peer"]
    for key, label in (("placo_replan", f"placo replan, 1.6 s horizon (dt {peer.get('dt_s')} s)"),
                       ("placo_plan", "placo plan, whole walk")):
        if key in peer:
            stats = peer[key]
            walk = _fmt(stats["median_s"], 1e3, "") if key == "placo_plan" else ""
            table += (f"\n| {label} | {_fmt(stats['median_s'], 1e6, '')} | {_fmt(stats['p99_s'], 1e6, '')}"
                      f" | | {stats['samples']} | | | {walk} |")
    return table


def constrained_table(report: dict) -> str:
    """Issue 10's constrained walks side by side: how often and how hard the constraints bind."""
    lines = ["| walk | cycles | constrained | iterations median / max | active rows max | QP cycle "
             "median [us] | preview cycle median [us] | ratio | p99, fastest of passes [us] |",
             "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for found in constrained_cases(report):
        fraction, iterations = found.get("constrained_fraction"), found.get("iterations_max")
        lines.append(
            f"| {walk_name(found)} | {found.get('cycles', 'n/a')} | "
            f"{'n/a' if fraction is None else f'{fraction:.0%}'} | "
            f"{_fmt(found.get('iterations_median'), 1, '', 0)} / "
            f"{'n/a' if iterations is None else iterations} | "
            f"{found.get('active_rows_max', 'n/a')} | {_fmt(found['median_s'], 1e6, '')} | "
            f"{_fmt(found.get('preview_cycle_median_s'), 1e6, '')} | "
            f"{_fmt(found.get('over_preview_cycle_median'), 1, '', 2)} | "
            f"{_fmt(found.get('p99_min_of_passes_s'), 1e6, '')} |")
    return "\n".join(lines)


def peer_rows(peer: dict) -> list[tuple[str, str]]:
    """``(figure, value)`` rows of the peer section."""
    q, stats = peer["quality"], (lambda key: peer.get(key) or {})
    rows = [("placo plan (whole walk), median", _fmt(stats("placo_plan").get("median_s"), 1e3, "ms", 2)),
            ("placo replan over the MPC's 1.6 s horizon every 0.1 s, median / p99",
             f"{_fmt(stats('placo_replan').get('median_s'), 1e3, 'ms', 2)} / "
             f"{_fmt(stats('placo_replan').get('p99_s'), 1e3, 'ms', 2)}"),
            ("placo replan of the rest of the walk, median",
             _fmt(stats("placo_replan_rest").get("median_s"), 1e3, "ms", 2)),
            ("mpcwalk QP cycle (same walk, warm, default daqp), median",
             _fmt(stats("mpcwalk_qp_cycle").get("median_s"), 1e6, "us")),
            ("mpcwalk preview cycle, median",
             _fmt(stats("mpcwalk_preview_cycle").get("median_s"), 1e6, "us"))]
    for key in ("placo_replan_over_qp_cycle", "placo_replan_rest_over_qp_cycle",
                "placo_replan_over_preview_cycle", "placo_plan_over_walk_generation",
                "placo_plan_over_preview_walk_generation"):
        rows.append((f"`{key}`", _fmt(peer.get(key), 1, "x")))
    rows += [("CoM max difference, placo plan - mpcwalk QP",
              _fmt(q.get("com_max_difference_m"), 1e3, "mm", 2)),
             ("CoM max difference, placo replanned - mpcwalk QP",
              _fmt(q.get("com_max_difference_replanned_m"), 1e3, "mm", 2)),
             ("CoM max difference, placo plan - mpcwalk preview",
              _fmt(q.get("com_max_difference_preview_m"), 1e3, "mm", 2))]
    rows += [(f"ZMP margin min, {key}", _fmt(value, 1e3, "mm"))
             for key, value in q["zmp_margin_min_m"].items()]
    for key in ("placo_dt_mpc_period", "placo_fine"):
        if key in peer:
            v = peer[key]
            rows.append((f"placo at dt = {v['dt_s'] * 1e3:g} ms: plan / ZMP margin min (phase starts "
                         "judged by the ending phase) / CoM difference to mpcwalk",
                         f"{_fmt(v['plan_s'], 1e3, 'ms')} / {_fmt(v['zmp_margin_min_m'], 1e3, 'mm')} "
                         f"({_fmt(v['zmp_margin_min_boundary_to_previous_m'], 1e3, 'mm')}) / "
                         f"{_fmt(v['com_max_difference_m'], 1e3, 'mm', 2)}"))
            rows.append((f"placo at dt = {v['dt_s'] * 1e3:g} ms: replan over 1.6 s, median "
                         f"({v['replan']['samples']} replans) / over the QP cycle",
                         f"{_fmt(v['replan']['median_s'], 1e3, 'ms', 2)} / "
                         f"{_fmt(v['replan_over_qp_cycle'], 1, 'x')}"))
    return rows


def write_report(report: dict, path: Path, command: str, elapsed: float) -> None:
    """``report.md``: conditions, targets, cases, peer, scaling, profiles and the README table."""
    from mpcwalk.bench import format_table

    m, peer, walk = report["machine"], report["peer"], report["walk"]
    out = ["# mpcwalk benchmarks", "",
           f"Command: `{command}` ({elapsed:.0f} s). {m['platform']}, {m['cpu_count']} cores, Python "
           f"{m['python']}; load average (1, 5, 15 min) {m['load_average_1_5_15']} at the start, "
           f"{report.get('load_average_end')} at the end: other jobs shared the cores, so these are "
           "upper bounds of an idle machine's times (`p99, fastest of passes` removes most preemptions).",
           "", f"Default walk: the footsteps of `mpcwalk walk` ({walk['steps']} steps), single / double "
           f"support {walk.get('single_support_s')} / {walk.get('double_support_s')} s (the default MPC "
           "needs a double support of at least its 0.1 s period; the seed's 0.78 / 0.02 s keep the 0.8 s "
           f"step), {walk['samples']} samples of {walk['sampling_period_s'] * 1e3:g} ms "
           f"({walk['duration_s']:.2f} s). `time.perf_counter`, "
           "garbage collector off, warm-up excluded; p99 is numpy's 99th percentile; real-time factor "
           "= sampling period / median. The pipeline adds, sample by sample, the CoM generator's cost "
           "at that sample (a whole QP cycle every 20th sample), the IK cycle and the multibody ZMP "
           "cycle, each timed in its own loop (`WholeBodyGenerator.solve` takes a whole trajectory).",
           "", "## Targets", "", "| target | measured | met |", "| --- | ---: | :---: |"]
    for row in report["targets"]:
        value, quiet, unit = row["value"], row["quiet"], row.get("unit")
        if unit == "%":
            shown = _fmt(value, 100, "%", 0)
        elif unit == "x" or row["key"].startswith("placo") or row["key"].endswith(
                "over_preview_median"):
            shown = _fmt(value, 1, "x", 2)
        elif unit == "us" or row["key"].endswith("_s"):
            shown = _fmt(value, 1e6, "us")
        else:
            shown = _fmt(value, 100, "% of 5 ms", 2)
        if quiet is not None:
            shown += f" ({_fmt(quiet, 100, '%', 2)} from each sample's fastest pass)"
        met = {True: "yes", False: "**no**", None: "not measured", "reported": "reported"}[
            row["met"]]
        out.append(f"| {row['target']} | {shown} | {met} |")
    out += ["", "## Cases", "", format_table(report), "", "## Constrained walks", "",
            constrained_table(report), "", "## Peer: placo's WalkPatternGenerator", ""]
    if "unavailable" in peer:
        out.append(f"unavailable: {peer['unavailable']}")
    else:
        out += [f"placo {peer.get('placo_version', '')} on `{peer['robot']}`: same footsteps, support "
                "times, CoM height, foot size, feet spacing, ZMP margin 0, planning step "
                f"dt = {peer['dt_s']:g} s; mpcwalk's walk with its final phase as long as its initial "
                "one (placo has one duration for both); both measured in this process. ZMP margins "
                "are signed distances to mpcwalk's support polygons at its 5 ms samples; "
                "`boundary_to_previous` judges a phase's first sample with the polygon of the phase "
                "ending there (placo's convention).", "", "| figure | value |", "| --- | ---: |"]
        out += [f"| {label} | {value} |" for label, value in peer_rows(peer)]
        if "mpcwalk_qp_unavailable" in peer:
            out += ["", f"mpcwalk's QP on this walk: unavailable: {peer['mpcwalk_qp_unavailable']}"]
    if report.get("scaling"):
        out += ["", "## Scaling (log-log slopes)", "", "![scaling](scaling.png)", "",
                "| fit | slope |", "| --- | ---: |"]
        out += [f"| {k} | {_fmt(v, 1, '', 2)} |" for k, v in report["scaling"]["slopes"].items()]
    out += ["", "Benchmark problems: `python benchmarks/export_problems.py [--out DIR] [--every K]` "
            "writes every QP of the default MPC's walk as a qpsolvers `Problem` (.npz, `Problem.load`)."]
    if report.get("profiles"):
        out += ["", "## Profiles behind the missed targets", ""]
        for name, text in report["profiles"].items():
            out += [f"### {name}", "", "```", text, "```", ""]
    out += ["", "## README performance table", "", readme_table(report), "",
            constrained_table(report), ""]
    path.write_text("\n".join(out) + "\n")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer samples")
    parser.add_argument("--out", type=Path, default=HERE / "results")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    start, say = time.perf_counter(), Progress(True)
    report = run_benchmarks(quick=args.quick, progress=True)
    with native_stdout_to_stderr():
        report["scaling"] = scaling(args.quick, say)
        plot_scaling(report["scaling"], args.out / "scaling.png")
        report["targets"] = targets(report)
        report["profiles"] = profiles(report, report["targets"], say)
    try:
        import placo

        report["peer"]["placo_version"] = getattr(placo, "__version__", "0.10.2")
    except ImportError:
        pass
    report["load_average_end"] = [round(v, 2) for v in __import__("os").getloadavg()]
    elapsed = time.perf_counter() - start
    report["elapsed_s"] = elapsed
    (args.out / "results.json").write_text(json.dumps(report, indent=1) + "\n")
    command = "python benchmarks/run_all.py" + (" --quick" if args.quick else "")
    write_report(report, args.out / "report.md", command, elapsed)
    say(f"wrote {args.out / 'report.md'}, results.json, scaling.png in {elapsed:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
