"""``mpcwalk gains``: the preview-control gains, in the seed's ini layout or as JSON."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..com.preview import compute_gains, gains_to_ini, gains_to_json
from ..params import GRAVITY, PreviewWeights


def add_parser(commands) -> None:
    """Register ``gains``."""
    gains = commands.add_parser("gains", help="compute the preview-control gains")
    gains.add_argument("--sampling-period", type=float, default=0.005, help="[s]")
    gains.add_argument("--com-height", type=float, default=0.814, help="[m]")
    gains.add_argument("--preview-time", type=float, default=1.6, help="[s]")
    gains.add_argument("--gravity", type=float, default=GRAVITY, help="[m/s^2]")
    gains.add_argument("--qe", type=float, default=1.0, help="weight on the ZMP error")
    gains.add_argument("--r", type=float, default=1e-6, help="weight on the jerk increments")
    gains.add_argument("--format", choices=("ini", "json"), default="ini")
    gains.add_argument("--out", type=Path, help="write to this file instead of standard output")
    gains.set_defaults(handler=command_gains)


def command_gains(args: argparse.Namespace) -> int:
    """``mpcwalk gains``."""
    weights = PreviewWeights(zmp_error_weight=args.qe, input_increment_weight=args.r)
    gains = compute_gains(args.com_height, args.sampling_period, args.preview_time, args.gravity, weights)
    text = gains_to_json(gains) if args.format == "json" else gains_to_ini(gains)
    if args.out:
        Path(args.out).write_text(text if text.endswith("\n") else text + "\n")
    else:
        sys.stdout.write(text if text.endswith("\n") else text + "\n")
    return 0
