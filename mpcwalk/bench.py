"""``mpcwalk bench``: what a user of a walking pattern generator pays per control cycle.

Cases on the default walk (:data:`mpcwalk.cli.DEFAULT_STEPS`, support times of
:func:`bench_parameters`): ``preview cycle`` (one
:meth:`~mpcwalk.preview.PreviewController.step`, every 5 ms); ``qp cycle warm|cold (B)`` (one
:meth:`~mpcwalk.mpc.QpWalkingMpc.cycle` of the default MPC, every 0.1 s, back end ``B``, warm-started
or after ``reset()``, timed from outside: cycle data, build, solve, check, rollout); ``ik cycle``
(:class:`~mpcwalk.wholebody.WholeBodyGenerator`'s per-sample ``solve_time`` on ``hrp2like``);
``multibody zmp cycle`` (two ``pin.difference`` for the velocity and acceleration, then
:func:`~mpcwalk.multibody.multibody_zmp`); ``pipeline (preview|qp)``: per sampling period, the CoM
generator's cost at that sample (a whole QP cycle where one starts) + IK + multibody ZMP. The IK
runs over a whole trajectory, so the stages are timed in their own loops and added sample by sample.

Each case has ``median_s``, ``p99_s`` (numpy percentile over all samples of all passes),
``samples``, ``real_time_factor`` (sampling period / median), ``p99_fraction_of_period``, ``walk_s``
(whole walk with that stage) and ``p99_min_of_passes_s`` (p99 of each sample's fastest pass: the
figure without the preemptions of a loaded machine). ``time.perf_counter``, garbage collector off
(as :mod:`timeit`), warm-up excluded. ``peer``: :func:`mpcwalk.peer.measure_peer`. A case that
cannot run says why in ``unavailable``.
"""

from __future__ import annotations

import contextlib
import gc
import os
import platform
import sys
import time
import warnings
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from .footsteps import steps_as_triples, stepseq
from .params import WalkingParameters
from .reference import ZmpReference, zmp_reference

ROBOT = "hrp2like"
WARMUP_CYCLES = 3


@dataclass(frozen=True)
class BenchSettings:
    """How much to measure.

    Attributes:
        passes: Timed passes over the walk of every per-cycle case.
        qp_budget_s: Time after which the QP passes of one back end and start stop [s].
        walk_repeats: Timed whole-walk generations per generator.
        placo_plan_repeats: Timed placo plans.
        replan_stride_s: Time between placo replans of the rest of the walk [s].
        placo_fine: Also plan with placo at mpcwalk's 5 ms step (about 10 s).
    """

    passes: int = 5
    qp_budget_s: float = 5.0
    walk_repeats: int = 10
    placo_plan_repeats: int = 5
    replan_stride_s: float = 0.1
    placo_fine: bool = True


FULL = BenchSettings()
QUICK = BenchSettings(passes=1, qp_budget_s=1.0, walk_repeats=3, placo_plan_repeats=2,
                      replan_stride_s=0.5, placo_fine=False)


def bench_parameters(period: float | None = None) -> WalkingParameters:
    """The seed's walking parameters with a double support of at least the MPC period.

    The constrained MPC needs its jerk blocks no longer than the double support (0.1 s by
    default, Herdt 2010's timing), so the double support grows to ``period`` (the default QP
    period if None) and the single support shrinks by as much: the step time stays 0.8 s.
    """
    seed = WalkingParameters()
    if period is None:
        try:
            from .mpc import QpParameters

            period = QpParameters().period
        except ImportError:  # pragma: no cover - the QP module is part of mpcwalk
            period = seed.double_support_time
    double = max(seed.double_support_time, period)
    return WalkingParameters(double_support_time=double,
                             single_support_time=round(seed.step_time - double, 9))


def default_walk(params: WalkingParameters | None = None):
    """``(plan, params, reference)``: the default footsteps with :func:`bench_parameters`."""
    from .cli import DEFAULT_STEPS

    params = params or bench_parameters()
    plan = stepseq(steps_as_triples([float(v) for v in DEFAULT_STEPS.split()]), params=params)
    return plan, params, zmp_reference(plan, params)


def summarize(name: str, passes, sampling_period: float, cycle_period: float | None = None,
              walk_s: float | None = None, **extra: Any) -> dict[str, Any]:
    """One case from ``passes``: a 1-D array of times [s], or one array per pass."""
    passes = [np.asarray(p, dtype=float) for p in (passes if np.ndim(passes[0]) else [passes])]
    times = np.concatenate(passes)
    if times.size == 0:
        return unavailable(name, "no sample was measured within the time budget")
    median, p99 = float(np.median(times)), float(np.percentile(times, 99))
    full = [p for p in passes if len(p) == len(passes[0])]
    best = np.min(full, axis=0) if len(full) > 1 else None
    case = {"name": name, "median_s": median, "p99_s": p99, "samples": int(times.size),
            "max_s": float(times.max()), "cycle_period_s": cycle_period or sampling_period,
            "real_time_factor": sampling_period / median if median > 0 else None,
            "p99_fraction_of_period": p99 / sampling_period, "walk_s": walk_s,
            "p99_min_of_passes_s": None if best is None else float(np.percentile(best, 99))}
    case.update(extra)
    return case


def unavailable(name: str, error: BaseException | str) -> dict[str, Any]:
    """A case that could not be measured, with the reason (first line)."""
    reason = error if isinstance(error, str) else f"{type(error).__name__}: {error}"
    return {"name": name, "median_s": None, "p99_s": None, "samples": 0,
            "unavailable": (reason.splitlines() or ["unknown"])[0]}


@contextlib.contextmanager
def no_gc():
    """Garbage collector off inside the block."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


@contextlib.contextmanager
def native_stdout_to_stderr():
    """Send what native code prints on file descriptor 1 to stderr, so ``--json`` stays clean."""
    import ctypes

    sys.stdout.flush()
    saved = os.dup(1)
    os.dup2(2, 1)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # qpsolvers' conversion and status warnings
            yield
    finally:
        ctypes.CDLL(None).fflush(None)
        os.dup2(saved, 1)
        os.close(saved)


class Progress:
    """Progress lines on stderr: ``[bench +12.3 s] message``."""

    def __init__(self, enabled: bool):
        self.enabled, self.start = enabled, time.perf_counter()

    def __call__(self, message: str) -> None:
        """Print one line."""
        if self.enabled:
            print(f"[bench +{time.perf_counter() - self.start:6.1f} s] {message}", file=sys.stderr,
                  flush=True)


def timed_walks(generate, repeats: int) -> float:
    """Median wall time [s] of ``generate()`` over ``repeats`` calls, after one warm-up call."""
    generate()
    times = []
    with no_gc():
        for _ in range(repeats):
            start = time.perf_counter()
            generate()
            times.append(time.perf_counter() - start)
    return float(np.median(times))


def preview_cycle_times(reference: ZmpReference, passes: int) -> tuple[np.ndarray, Any]:
    """``(passes, K)`` times [s] of every preview step of the walk, and the controller."""
    from .preview import PreviewController, compute_gains

    p = reference.params
    controller = PreviewController(compute_gains(p.com_height, p.sampling_period, p.preview_time,
                                                 p.gravity))
    n = controller.preview_samples
    padded = reference.padded_zmp(n)
    times = np.empty((passes, reference.sample_count))
    for k in range(WARMUP_CYCLES):
        controller.step(controller.initial_state(reference.zmp[0]), padded[k: k + n + 1])
    with no_gc():
        for run in range(passes):
            state = controller.initial_state(reference.zmp[0])
            for k in range(reference.sample_count):
                window = padded[k: k + n + 1]
                start = time.perf_counter()
                state, _ = controller.step(state, window)
                times[run, k] = time.perf_counter() - start
    return times, controller


def qp_cycle_times(mpc, reference: ZmpReference, passes: int, cold: bool,
                   budget_s: float) -> list[np.ndarray]:
    """Times [s] of every QP cycle of the walk, one array per pass (the last may be cut)."""
    deadline = time.perf_counter() + budget_s
    state = mpc.initial_state(reference.zmp[0])
    mpc.reset()
    for _ in range(WARMUP_CYCLES):
        state = mpc.cycle(state, reference).state
    result = []
    with no_gc():
        while len(result) < passes and (not result or time.perf_counter() < deadline):
            state, times = mpc.initial_state(reference.zmp[0]), []
            mpc.reset()
            while state.sample < reference.sample_count and time.perf_counter() < deadline:
                if cold:
                    mpc.reset()
                start = time.perf_counter()
                state = mpc.cycle(state, reference).state
                times.append(time.perf_counter() - start)
            result.append(np.array(times))
    return result


def qp_backends() -> list[str]:
    """Installed back ends: ``proxsuite``, ``casadi``, ``daqp-direct`` (if installed), qpsolvers' ones."""
    import importlib.util

    names = ["proxsuite"]
    if importlib.util.find_spec("mpcwalk.qp.casadi_backend") is not None:
        names.append("casadi")
    if importlib.util.find_spec("daqp") is not None:
        names.append("daqp-direct")
    with contextlib.suppress(ImportError):
        import qpsolvers

        names += [name for name in qpsolvers.available_solvers if name not in names]
    return names


def _qp_passes(solver: str, cold: bool, settings: BenchSettings):
    """``(passes, walk_s, MPC period)`` of one back end and start on the default walk [s]."""
    from .mpc import QpParameters, QpWalkingMpc

    _, params, reference = default_walk()
    mpc = QpWalkingMpc(params, QpParameters(solver=solver))
    passes = qp_cycle_times(mpc, reference, settings.passes, cold, settings.qp_budget_s)
    whole = len(passes[0]) * mpc.cycle_samples >= reference.sample_count
    walk = float(passes[0].sum()) if whole else None
    if solver == "proxsuite" and not cold:
        walk = timed_walks(lambda: mpc.run(zmp_reference(reference.schedule.plan, params)),
                           settings.walk_repeats)
    return passes, walk, mpc.qp_params.period


def _child(connection, generator, args) -> None:
    with open(os.devnull, "w") as sink:  # solvers' own prints (OSQP's "Polishing ...")
        os.dup2(sink.fileno(), 1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with contextlib.suppress(BrokenPipeError):
            for value in generator(*args):
                connection.send(value)
    connection.close()


def in_child(generator, args: tuple, timeout: float) -> tuple[list, bool]:
    """Run ``generator(*args)`` in a child process; stop it after ``timeout`` [s].

    Returns:
        The values the generator yielded in time, and whether it was stopped.
    """
    import multiprocessing

    context = multiprocessing.get_context("fork" if sys.platform.startswith("linux") else "spawn")
    receive, send = context.Pipe(duplex=False)
    child = context.Process(target=_child, args=(send, generator, args), daemon=True)
    child.start()
    send.close()
    values, deadline = [], time.perf_counter() + timeout
    while receive.poll(max(0.0, deadline - time.perf_counter())):
        try:
            values.append(receive.recv())
        except EOFError:
            break
    stopped = child.is_alive()
    if stopped:
        child.terminate()  # our own child, by its handle
    child.join()
    return values, stopped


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
            cases.append(summarize(name, passes, reference.params.sampling_period, period, walk))
            if solver == "proxsuite" and not cold:
                default_passes = (passes, round(period / reference.params.sampling_period))
    return cases, default_passes


def wholebody_cases(trajectory, params: WalkingParameters, passes: int, progress: Progress):
    """IK and multibody ZMP cases and their ``(passes, K)`` per-sample times."""
    import pinocchio as pin

    from .multibody import multibody_zmp, multibody_zmp_trajectory
    from .robots import load_model, robot_description
    from .wholebody import WholeBodyGenerator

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
    from .peer import measure_peer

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
                walk = next(c["walk_s"] for c in qp if c["name"] == "qp cycle warm (proxsuite)")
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
             f"factor | p99 / {period * 1e3:g} ms | whole walk [ms] |",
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
