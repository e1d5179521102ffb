"""Timing loops and their summaries (median, p99, real-time factor), garbage collector off."""

from __future__ import annotations

import contextlib
import gc
import os
import sys
import time
import warnings
from typing import Any

import numpy as np

from ..steps.reference import ZmpReference
from .walks import WARMUP_CYCLES


def summarize(name: str, passes, sampling_period: float, cycle_period: float | None = None,
              walk_s: float | None = None, **extra: Any) -> dict[str, Any]:
    """One case from ``passes``: a 1-D array of times [s], or one array per pass.

    ``real_time_factor_vs_control_period`` (also ``real_time_factor``) is the control period
    (the sampling period, 5 ms) over the median: how many times the case fits in one control
    period. A QP's own period (0.1 s by default: it runs once every 20 control periods) is the
    separate key ``qp_period_s``; ``cycle_period`` is it, or None for per-sample cases.
    """
    passes = [np.asarray(p, dtype=float) for p in (passes if np.ndim(passes[0]) else [passes])]
    times = np.concatenate(passes)
    if times.size == 0:
        return unavailable(name, "no sample was measured within the time budget")
    median, p99 = float(np.median(times)), float(np.percentile(times, 99))
    full = [p for p in passes if len(p) == len(passes[0])]
    best = np.min(full, axis=0) if len(full) > 1 else None
    case = {"name": name, "median_s": median, "p99_s": p99, "samples": int(times.size),
            "max_s": float(times.max()), "control_period_s": sampling_period,
            "qp_period_s": cycle_period,
            "real_time_factor_vs_control_period": sampling_period / median if median > 0 else None,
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
    from ..com.preview import PreviewController, compute_gains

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
    state = mpc.initial_state(reference.zmp[0])
    mpc.reset()
    for _ in range(WARMUP_CYCLES):
        state = mpc.cycle(state, reference).state
    deadline = time.perf_counter() + budget_s  # after the warm-up (numba loads its kernels)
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


def walk_cycle_times(mpc, walk, passes: int, budget_s: float) -> tuple[list[np.ndarray], list]:
    """Times [s] of every QP cycle of a constrained walk, one array per pass, and the outputs.

    The walk is a :class:`~mpcwalk.bench.walks.ConstrainedWalk`, its pushes applied; the outputs
    are the last pass's.
    """
    from dataclasses import replace

    reference, result, outputs = walk.reference, [], []
    warm_up = True  # one untimed pass first (numba's kernels load on their first call)
    deadline = time.perf_counter() + budget_s
    with no_gc():
        while warm_up or (len(result) < max(passes, 1)
                          and (not result or time.perf_counter() < deadline)):
            state, times, outputs = mpc.initial_state(reference.zmp[0]), [], []
            mpc.reset()
            while state.sample < reference.sample_count:
                push = walk.pushes.get(state.sample)
                if push is not None:
                    com = state.com_state.copy()
                    com[1] += np.asarray(push)
                    state = replace(state, com_state=com)
                start = time.perf_counter()
                output = mpc.cycle(state, reference)
                times.append(time.perf_counter() - start)
                outputs.append(output)
                state = output.state
            if warm_up:
                warm_up, deadline = False, time.perf_counter() + budget_s
            else:
                result.append(np.array(times))
    return result, outputs
