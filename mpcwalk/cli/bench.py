"""``mpcwalk bench``: per-cycle timings (see :mod:`mpcwalk.bench`)."""

from __future__ import annotations

import argparse
import json

from ..bench.suite import run_benchmarks


def add_parser(commands) -> None:
    """Register ``bench``."""
    bench = commands.add_parser("bench", help="per-cycle timings")
    bench.add_argument("--json", action="store_true", help="print the report as JSON")
    bench.add_argument("--quick", action="store_true", help="fewer samples (under a minute)")
    bench.set_defaults(handler=command_bench)


def command_bench(args: argparse.Namespace) -> int:
    """``mpcwalk bench``."""
    report = run_benchmarks(quick=args.quick, progress=True)
    if args.json:
        print(json.dumps(report, indent=1))
    return 0
