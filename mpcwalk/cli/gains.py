"""``mpcwalk gains``: the preview-control gains, in the seed's ini layout or as JSON."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..com.gains_file import gains_to_ini, gains_to_json
from ..com.preview import compute_gains
from ..output import atomic_path
from ..params import GRAVITY, PreviewWeights


def add_parser(commands) -> None:
    """Register ``gains``."""
    gains = commands.add_parser("gains", help="compute the preview-control gains")
    gains.add_argument("--sampling-period", type=float, default=0.005,
                       help="sampling period [s] (%(default)s)")
    gains.add_argument("--com-height", type=float, default=0.814, help="CoM height [m] (%(default)s)")
    gains.add_argument("--preview-time", type=float, default=1.6, help="preview time [s] (%(default)s)")
    gains.add_argument("--gravity", type=float, default=GRAVITY, help="gravity [m/s^2] (%(default)s)")
    gains.add_argument("--qe", type=float, default=1.0, help="weight on the ZMP error (%(default)s)")
    gains.add_argument("--r", type=float, default=1e-6, help="weight on the jerk increments (%(default)s)")
    gains.add_argument("--format", choices=("ini", "json"), default="ini",
                       help="the seed's ini layout or JSON (%(default)s)")
    gains.add_argument("--out", type=Path, help="write to this file instead of standard output")
    gains.set_defaults(handler=command_gains)


def command_gains(args: argparse.Namespace) -> int:
    """``mpcwalk gains``."""
    weights = PreviewWeights(zmp_error_weight=args.qe, input_increment_weight=args.r)
    gains = compute_gains(args.com_height, args.sampling_period, args.preview_time, args.gravity, weights)
    text = gains_to_json(gains) if args.format == "json" else gains_to_ini(gains)
    if args.out:
        with atomic_path(args.out) as temporary:
            temporary.write_text(text if text.endswith("\n") else text + "\n")
    else:
        sys.stdout.write(text if text.endswith("\n") else text + "\n")
    return 0
