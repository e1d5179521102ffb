"""``mpcwalk compare``: preview control and the QP on the same footsteps."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ..com.mpc import QpWalkingMpc, compare_generators
from ..com.pipeline import make_generator
from ..steps.reference import zmp_reference
from .common import add_walk_arguments, check_output_flags, footstep_plan, qp_parameters, walking_parameters


def add_parser(commands) -> None:
    """Register ``compare``."""
    compare = commands.add_parser("compare", help="preview control and QP side by side")
    add_walk_arguments(compare)
    compare.add_argument("--json", action="store_true", help="print the comparison as JSON")
    compare.add_argument("--plot", type=Path, help="figure of both ZMPs against the polygons, and their "
                         "signed margins (.png, .svg, .pdf)")
    compare.set_defaults(handler=command_compare)


def command_compare(args: argparse.Namespace) -> int:
    """``mpcwalk compare``."""
    check_output_flags(args)
    params = walking_parameters(args)
    plan, params = footstep_plan(args, params)
    reference = zmp_reference(plan, params)
    preview = make_generator("preview", params)
    qp = QpWalkingMpc(params, qp_parameters(args, params))
    result, trajectories = compare_generators(reference, preview, qp, return_trajectories=True)
    if args.plot:
        from ..plot import plot_walk

        plot_walk(reference, trajectories, args.plot, labels=["preview", "qp"],
                  title=f"Preview control and QP on the same footsteps ({plan.step_count} steps)",
                  margins=True)
        result["plot"] = str(args.plot)
    if args.json:
        print(json.dumps(result, indent=1))
    else:
        for name in ("preview", "qp"):
            m = result[name]
            print(f"{name:8s} ZMP tracking max {m['zmp_tracking_max'] * 100:6.2f} cm, "
                  f"margin min {m['zmp_margin_min'] * 100:6.2f} cm, cycle median "
                  f"{m['cycle_time_median'] * 1e6:8.1f} us, p99 {m['cycle_time_p99'] * 1e6:8.1f} us")
        print(f"CoM max difference {result['com_max_difference']:.3e} m, "
              f"ZMP max difference {result['zmp_max_difference']:.3e} m")
        if args.plot:
            print(f"wrote {args.plot}")
    return 0
