"""``mpcwalk push-study``: the largest push survived per generator, direction and phase, on Dask."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ..errors import MpcwalkError
from ..output import OutputFiles
from ..sim.push_setting import DIRECTIONS, PHASES
from ..sim.study import MODEL_GENERATORS, StudyConfig, run_study
from ..sim.sweep import LOCAL_WORKERS, study_client
from .common import check_output_flags

#: Table files ``--out`` writes, chosen by the suffix.
TABLE_SUFFIXES = (".csv", ".json", ".parquet")

#: Columns of the printed table (the CSV, JSON and Parquet files hold them all).
SHOWN = ("generator", "direction", "phase", "push_time", "capture_point_limit", "capture_point_limit_dcm",
         "capturability_limit_2", "impulse_survived", "fraction_of_limit", "fraction_of_limit_dcm", "trials")


#: Columns printed too when the study scanned (``--scan-step``).
SCANNED = ("scan_impulse_every_survived", "scan_impulse_last_survived", "scan_flips")


def add_parser(commands) -> None:
    """Register ``push-study``."""
    study = commands.add_parser("push-study", help="largest push survived, beside the capture-point limit")
    study.add_argument("--scheduler", metavar="ADDRESS",
                       help="address of a running Dask scheduler (default: a local cluster of this machine)")
    study.add_argument("--workers", type=int, default=LOCAL_WORKERS,
                       help="worker processes of the local cluster (default: %(default)s)")
    study.add_argument("--serial", action="store_true", help="run the tasks in this process, without Dask")
    study.add_argument("--model", choices=sorted(MODEL_GENERATORS), default=StudyConfig.model,
                       help="what a trial runs (default: %(default)s)")
    study.add_argument("--robot", default=StudyConfig.robot, help="robot name (default: %(default)s)")
    study.add_argument("--generators", nargs="+", help="controllers to compare (default: all of the model's)")
    study.add_argument("--directions", nargs="+", choices=DIRECTIONS, default=list(DIRECTIONS),
                       help="push directions, in the stance foot's frame (default: both)")
    study.add_argument("--phases", nargs="+", choices=PHASES, default=list(PHASES),
                       help="push times in the pushed step (default: all three)")
    study.add_argument("--support-index", type=int, default=StudyConfig.support_index,
                       help="the pushed single support, 0-based (default: %(default)s)")
    study.add_argument("--push-duration", type=float, default=StudyConfig.push_duration,
                       help="how long each push is held [s]; the force is bisected (default: %(default)s)")
    study.add_argument("--force-tolerance", type=float, default=StudyConfig.force_tolerance,
                       help="width of the final force bracket [N] (default: %(default)s)")
    study.add_argument("--scan-step", type=float, default=StudyConfig.scan_step,
                       help="also test every multiple of this force [N] around the bracket: survival "
                            "need not be monotone (default: %(default)s, no scan)")
    study.add_argument("--scan-span", type=float, default=StudyConfig.scan_span,
                       help="the scan's range around the bracket, a fraction of it (default: %(default)s)")
    study.add_argument("--json", action="store_true", help="print the table as JSON records")
    study.add_argument("--out", type=Path, help="write the table: FILE.csv, FILE.json or FILE.parquet")
    study.add_argument("--plot", type=Path,
                       help="figure of the impulses against the limits (.png, .svg, .pdf)")
    study.add_argument("--no-progress", action="store_true", help="no progress bar")
    study.set_defaults(handler=command_push_study)


def write_table(table, path: Path, suffix: str) -> None:
    """Write the study table as CSV, JSON records or Parquet (``suffix``, one of :data:`TABLE_SUFFIXES`)."""
    if suffix == ".csv":
        table.to_csv(path, index=False)
    elif suffix == ".json":
        path.write_text(table.to_json(orient="records", indent=1))
    else:
        table.to_parquet(path, index=False)


def command_push_study(args: argparse.Namespace) -> int:
    """``mpcwalk push-study``."""
    if args.workers < 1:
        raise MpcwalkError(f"--workers {args.workers}: at least one worker")
    config = StudyConfig(model=args.model, robot=args.robot, generators=tuple(args.generators or ()),
                         directions=tuple(args.directions), phases=tuple(args.phases),
                         support_index=args.support_index, push_duration=args.push_duration,
                         force_tolerance=args.force_tolerance, scan_step=args.scan_step,
                         scan_span=args.scan_span)
    check_output_flags(args, TABLE_SUFFIXES)
    if args.serial:
        table = run_study(config, None, progress=not args.no_progress)
    else:
        with study_client(args.scheduler, args.workers) as client:
            table = run_study(config, client, progress=not args.no_progress)
    with OutputFiles() as outputs:  # all files or none
        if args.out is not None:
            write_table(table, outputs.stage(args.out), args.out.suffix.lower())
        if args.plot is not None:
            from ..sim.study_plot import plot_push_study

            plot_push_study(table, outputs.stage(args.plot))
    if args.json:
        records = json.loads(table.to_json(orient="records"))
        print(json.dumps(records, indent=1))
    else:
        shown = list(SHOWN) + [name for name in SCANNED if name in table]
        print(table[shown].to_string(index=False, na_rep="-", float_format=lambda v: f"{v:.3g}"))
    return 0
