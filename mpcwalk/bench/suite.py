"""``mpcwalk bench``: what a user of a walking pattern generator pays per control cycle.

Cases on the default walk (:data:`mpcwalk.com.pipeline.DEFAULT_STEPS`, support times of
:func:`bench_parameters`): ``preview cycle`` (one
:meth:`~mpcwalk.com.preview.PreviewController.step`, every 5 ms); ``qp cycle warm|cold (B)`` (one
:meth:`~mpcwalk.com.mpc.QpWalkingMpc.cycle` of the default MPC, every 0.1 s, back end ``B``, warm-started
or after ``reset()``, timed from outside: cycle data, build, solve, check, rollout); ``ik cycle``
(:class:`~mpcwalk.body.wholebody.WholeBodyGenerator`'s per-sample ``solve_time`` on ``hrp2like``);
``multibody zmp cycle`` (two ``pin.difference`` for the velocity and acceleration, then
:func:`~mpcwalk.body.multibody.multibody_zmp`); ``pipeline (preview|qp)``: per sampling period, the CoM
generator's cost at that sample (a whole QP cycle where one starts) + IK + multibody ZMP. The IK
runs over a whole trajectory, so the stages are timed in their own loops and added sample by sample.

Each case has ``median_s``, ``p99_s`` (numpy percentile over all samples of all passes),
``samples``, ``real_time_factor_vs_control_period`` (the 5 ms control period over the median; also
under its old name ``real_time_factor``), ``qp_period_s`` (a QP's own period, 0.1 s by default;
None for per-sample cases), ``p99_fraction_of_period`` (of the control period), ``walk_s``
(whole walk with that stage) and ``p99_min_of_passes_s`` (p99 of each sample's fastest pass: the
figure without the preemptions of a loaded machine). ``time.perf_counter``, garbage collector off
(as :mod:`timeit`), warm-up excluded. ``peer``: :func:`mpcwalk.bench.versus.measure_peer`. A case that
cannot run says why in ``unavailable``.
"""

from __future__ import annotations

import contextlib
import os
import platform
import sys
import time
from dataclasses import asdict
from typing import Any

import numpy as np

from ..params import WalkingParameters
from ..steps.reference import ZmpReference, zmp_reference
from .timing import (
    Progress,
    in_child,
    native_stdout_to_stderr,
    no_gc,
    preview_cycle_times,
    qp_cycle_times,
    summarize,
    timed_walks,
    unavailable,
    walk_cycle_times,
)
from .velocity import velocity_cases
from .walks import FULL, QUICK, ROBOT, BenchSettings, default_walk

#: The default back end (:class:`~mpcwalk.com.qp.params.QpParameters`), timed on every walk.
DEFAULT_SOLVER = "daqp"
#: What the rows of qpsolvers' back ends are, next to mpcwalk's own.
QPSOLVERS_NOTE = ("through qpsolvers: a new problem converted and solved every cycle "
                  "(qpsolvers:proxqp is proxsuite called that way; the 'proxsuite' row is "
                  "mpcwalk's persistent warm-started proxsuite workspace)")


def qp_backends() -> list[str]:
    """Installed back ends: the default first, mpcwalk's own, then qpsolvers' as ``qpsolvers:NAME``.

    ``daqp`` (the default), ``proxsuite``, ``casadi``, ``daqp-direct``, then every qpsolvers back
    end.
    """
    import importlib.util

    names = [DEFAULT_SOLVER, "proxsuite"]
    if importlib.util.find_spec("mpcwalk.com.qp.casadi_backend") is not None:
        names.append("casadi")
    if importlib.util.find_spec("daqp") is not None:
        names.append("daqp-direct")
    with contextlib.suppress(ImportError):
        import qpsolvers

        names += [f"qpsolvers:{name}" for name in qpsolvers.available_solvers]
    return names


def _qp_passes(solver: str, cold: bool, settings: BenchSettings):
    """``(passes, walk_s, MPC period)`` of one back end and start on the default walk [s]."""
    from ..com.mpc import QpParameters, QpWalkingMpc

    _, params, reference = default_walk()
    mpc = QpWalkingMpc(params, QpParameters(solver=solver))
    passes = qp_cycle_times(mpc, reference, settings.passes, cold, settings.qp_budget_s)
    whole = len(passes[0]) * mpc.cycle_samples >= reference.sample_count
    walk = float(passes[0].sum()) if whole else None
    if solver == DEFAULT_SOLVER and not cold:
        walk = timed_walks(lambda: mpc.run(zmp_reference(reference.schedule.plan, params)),
                           settings.walk_repeats)
    return passes, walk, mpc.qp_params.period


def _qp_results(solver: str, settings: BenchSettings):
    for cold in (False, True):
        try:
            yield cold, _qp_passes(solver, cold, settings)
        except Exception as error:  # noqa: BLE001 - reported by the parent
            yield cold, f"{type(error).__name__}: {error}"


def qp_cases(reference: ZmpReference, settings: BenchSettings, progress: Progress):
    """QP cases of every back end, and the warm passes of the default one (or None).

    Each back end runs in a child process stopped after its budget: one cycle of some (OSQP at
    1e-10) lasts seconds, and a native crash must not end the benchmark.
    """
    cases, default_passes = [], None
    for solver in qp_backends():
        progress(f"qp cycles, warm and cold ({solver})")
        timeout = 3 * settings.qp_budget_s + 10.0
        results = dict(in_child(_qp_results, (solver, settings), timeout)[0])
        for cold in (False, True):
            name = f"qp cycle {'cold' if cold else 'warm'} ({solver})"
            value = results.get(cold, f"no result within {timeout:g} s (one cycle outlasts the "
                                      f"{settings.qp_budget_s:g} s budget, or the process died)")
            if isinstance(value, str):
                cases.append(unavailable(name, value))
                continue
            passes, walk, period = value
            extra = {"note": QPSOLVERS_NOTE} if solver.startswith("qpsolvers:") else {}
            cases.append(summarize(name, passes, reference.params.sampling_period, period, walk,
                                   unconstrained_shortcut=True, **extra))
            if solver == DEFAULT_SOLVER and not cold:
                default_passes = (passes, round(period / reference.params.sampling_period))
    return cases, default_passes


def constrained_cases(settings: BenchSettings, progress: Progress) -> list[dict[str, Any]]:
    """The default back end on the walks where constraints bind, beside preview control there.

    Each case reports the fraction of cycles whose unconstrained optimum violated a row
    (``constrained_fraction``: the solver ran), their DAQP iterations and active rows, and the
    median over preview control's cycle median on the same walk's reference.
    """
    from ..com.mpc import QpWalkingMpc
    from .walks import constrained_walks

    cases = []
    for walk in constrained_walks():
        name = f"qp cycle warm ({DEFAULT_SOLVER}, {walk.name})"
        progress(f"{name}: {walk.note}")
        try:
            mpc = QpWalkingMpc(walk.params, walk.qp_params)
            passes, outputs = walk_cycle_times(mpc, walk, settings.passes, settings.qp_budget_s)
            preview, _ = preview_cycle_times(walk.reference, max(1, settings.passes // 2))
        except Exception as error:  # noqa: BLE001 - reported in the case
            cases.append(unavailable(name, error))
            continue
        solved = [o for o in outputs if o.status != "unconstrained"]
        iterations = [o.iterations for o in solved] or [0]
        case = summarize(name, passes, walk.params.sampling_period, walk.qp_params.period,
                         note=walk.note, cycles=len(outputs),
                         constrained_fraction=len(solved) / max(len(outputs), 1),
                         iterations_median=float(np.median(iterations)),
                         iterations_max=int(np.max(iterations)),
                         active_rows_max=int(max((o.active_rows for o in solved), default=0)),
                         fallbacks=sum(o.fell_back for o in outputs),
                         preview_cycle_median_s=float(np.median(preview)))
        case["over_preview_cycle_median"] = case["median_s"] / case["preview_cycle_median_s"]
        cases.append(case)
    cases += velocity_cases(settings, progress)
    return cases


def wholebody_cases(trajectory, params: WalkingParameters, passes: int, progress: Progress):
    """IK and multibody ZMP cases and their ``(passes, K)`` per-sample times."""
    import pinocchio as pin

    from ..body.multibody import multibody_zmp, multibody_zmp_trajectory
    from ..body.robots import load_model, robot_description
    from ..body.wholebody import WholeBodyGenerator

    progress(f"ik cycle (placo, {ROBOT})")
    description = robot_description(ROBOT)
    generator = WholeBodyGenerator(description)
    ik, walks = [], []
    for _ in range(passes):
        start = time.perf_counter()
        with no_gc():
            joints = generator.solve(trajectory)
        walks.append(time.perf_counter() - start)
        ik.append(np.asarray(joints.solve_time, dtype=float))
    ik_case = summarize("ik cycle", ik, params.sampling_period, walk_s=float(np.median(walks)),
                        robot=ROBOT, note="input: the preview walk")
    progress("multibody zmp cycle (pinocchio)")
    model = load_model(description)
    data, q, period = model.createData(), joints.q, params.sampling_period
    zmp = np.empty((passes, len(q)))
    with no_gc():
        for run in range(passes):
            for k in range(len(q)):
                before, after = q[max(k - 1, 0)], q[min(k + 1, len(q) - 1)]
                start = time.perf_counter()
                forward, backward = pin.difference(model, q[k], after), pin.difference(model, q[k], before)
                multibody_zmp(model, data, q[k], (forward - backward) / (2 * period),
                              (forward + backward) / period**2, params.gravity)
                zmp[run, k] = time.perf_counter() - start
    walk = timed_walks(lambda: multibody_zmp_trajectory(model, q, period, params.gravity), 1)
    zmp_case = summarize("multibody zmp cycle", zmp, period, walk_s=walk)
    return ik_case, zmp_case, np.array(ik), zmp


def machine() -> dict[str, Any]:
    """Where the figures were measured (the load average says how busy the cores were)."""
    load = [round(v, 2) for v in os.getloadavg()] if hasattr(os, "getloadavg") else None
    return {"python": platform.python_version(), "platform": platform.platform(),
            "cpu_count": os.cpu_count(), "load_average_1_5_15": load}


def run_benchmarks(quick: bool = False, progress: bool = True) -> dict[str, Any]:
    """Measure every case and the placo peer.

    Args:
        quick: Fewer samples (under a minute on two cores).
        progress: Print progress, then the results table, on stderr.

    Returns:
        ``{"settings", "machine", "walk", "cases": [{"name", "median_s", "p99_s", "samples",
        ...}, ...], "peer": {...}}``, ready for JSON.
    """
    from .versus import measure_peer

    settings, say = (QUICK if quick else FULL), Progress(progress)
    with native_stdout_to_stderr():
        plan, params, reference = default_walk()
        period = params.sampling_period
        say(f"default walk: {plan.step_count} steps, {reference.sample_count} samples; preview cycle")
        preview, controller = preview_cycle_times(reference, settings.passes)
        preview_walk = timed_walks(lambda: controller.run(zmp_reference(plan, params)),
                                   settings.walk_repeats)
        cases = [summarize("preview cycle", preview, period, walk_s=preview_walk,
                           preview_samples=controller.preview_samples)]
        qp, qp_passes = qp_cases(reference, settings, say)
        cases += qp
        cases += constrained_cases(settings, say)
        try:
            ik_case, zmp_case, ik, zmp = wholebody_cases(controller.run(reference), params,
                                                         settings.passes, say)
            cases += [ik_case, zmp_case]
            stages = ik + zmp
            note = "stages timed separately, added sample by sample"
            whole_body_walk = ik_case["walk_s"] + zmp_case["walk_s"]
            cases.append(summarize("pipeline (preview)", preview + stages, period,
                                   walk_s=preview_walk + whole_body_walk, note=note))
            count = reference.sample_count
            full = [c for c in qp_passes[0] if len(c) * qp_passes[1] >= count] if qp_passes else []
            if full:
                m, qp_com = qp_passes[1], np.zeros_like(stages)
                for run in range(len(stages)):
                    qp_com[run, ::m] = full[run % len(full)][: len(qp_com[run, ::m])]
                walk = next(c["walk_s"] for c in qp
                            if c["name"] == f"qp cycle warm ({DEFAULT_SOLVER})")
                cases.append(summarize("pipeline (qp)", qp_com + stages, period,
                                       walk_s=walk + whole_body_walk, note=note))
            else:
                cases.append(unavailable("pipeline (qp)", "the default QP cycle was not measured"))
        except Exception as error:  # noqa: BLE001
            names = ("ik cycle", "multibody zmp cycle", "pipeline (preview)", "pipeline (qp)")
            cases += [unavailable(n, error) for n in names if all(c["name"] != n for c in cases)]
        say("peer: placo WalkPatternGenerator")
        try:
            peer = measure_peer(settings, say)
        except Exception as error:  # noqa: BLE001
            peer = {"unavailable": f"{type(error).__name__}: {error}".splitlines()[0]}
    report = {"settings": {"quick": quick, **asdict(settings)}, "machine": machine(),
              "walk": {"steps": plan.step_count, "samples": reference.sample_count,
                       "duration_s": reference.sample_count * period, "sampling_period_s": period,
                       "single_support_s": params.single_support_time,
                       "double_support_s": params.double_support_time},
              "cases": cases, "peer": peer}
    if progress:
        print(format_table(report), file=sys.stderr)
    return report


def _us(value: float | None) -> str:
    return "n/a" if value is None else f"{value * 1e6:,.1f}"


def format_table(report: dict[str, Any]) -> str:
    """The cases as a markdown table (times in microseconds, whole walk in milliseconds)."""
    period = report["walk"]["sampling_period_s"]
    lines = [f"| case | median [us] | p99 [us] | p99, fastest of passes [us] | samples | real-time "
             f"factor vs {period * 1e3:g} ms control period | p99 / {period * 1e3:g} ms | whole walk [ms] |",
             "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for case in report["cases"]:
        if case.get("unavailable"):
            lines.append(f"| {case['name']} | unavailable: {case['unavailable']} | | | | | | |")
            continue
        walk = case.get("walk_s")
        lines.append(f"| {case['name']} | {_us(case['median_s'])} | {_us(case['p99_s'])} | "
                     f"{_us(case.get('p99_min_of_passes_s'))} | {case['samples']} | "
                     f"{case['real_time_factor']:,.0f} | {case['p99_fraction_of_period'] * 100:.2f} % | "
                     f"{'n/a' if walk is None else f'{walk * 1e3:,.1f}'} |")
    return "\n".join(lines)
