"""Benchmarks: per-cycle cost of every stage, and the placo peer measured side by side.

:mod:`~mpcwalk.bench.walks` holds the walks and settings, :mod:`~mpcwalk.bench.timing` the timing
loops and their summaries, :mod:`~mpcwalk.bench.peer` placo's ``WalkPatternGenerator`` on the same
footsteps, and :mod:`~mpcwalk.bench.suite` the cases of ``mpcwalk bench`` and their report.
"""

from .suite import format_table, qp_backends, run_benchmarks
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
)
from .walks import FULL, QUICK, ROBOT, WARMUP_CYCLES, BenchSettings, bench_parameters, default_walk

__all__ = [
    "FULL", "QUICK", "ROBOT", "WARMUP_CYCLES", "BenchSettings", "Progress", "bench_parameters",
    "default_walk", "format_table", "in_child", "native_stdout_to_stderr", "no_gc",
    "preview_cycle_times", "qp_backends", "qp_cycle_times", "run_benchmarks", "summarize",
    "timed_walks", "unavailable",
]
