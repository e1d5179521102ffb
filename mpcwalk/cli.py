"""Command line: ``mpcwalk walk``, ``mpcwalk gains``, ``mpcwalk compare``, ``mpcwalk bench``.

Every command exits with status 2 and a one-line message on bad input.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from .errors import MpcwalkError
from .params import GRAVITY, PreviewWeights, WalkingParameters

#: The seed's stepseq example (Figure 1.2) with its second step's side corrected and the closing
#: step added: first support left, then right 0.2 m ahead, two 10-degree turning steps, feet
#: brought side by side.
DEFAULT_STEPS = "0 0.095 0  0.2 -0.19 0  0.2 0.19 10  0.2 -0.19 10  0 0.19 0"


def _add_walk_arguments(parser: argparse.ArgumentParser) -> None:
    walk = parser.add_argument_group("walk")
    walk.add_argument("--steps", default=DEFAULT_STEPS,
                      help='stepseq triples "dx dy dtheta_deg ..." [m m deg] (default: %(default)s)')
    walk.add_argument("--commands", type=Path, help="a script of the seed's text commands (:stepseq ...)")
    walk.add_argument("--single-support", type=float, help="single support time [s] (0.78)")
    walk.add_argument("--double-support", type=float, help="double support time [s] (0.02)")
    walk.add_argument("--step-height", type=float, help="swing foot apex height [m] (0.12)")
    walk.add_argument("--com-height", type=float, help="CoM height [m] (0.814)")
    walk.add_argument("--sampling-period", type=float, help="sampling period [s] (0.005)")
    walk.add_argument("--preview-time", type=float, help="preview time [s] (1.6)")
    walk.add_argument("--gravity", type=float, help=f"gravity [m/s^2] ({GRAVITY})")
    qp = parser.add_argument_group("QP generator")
    qp.add_argument("--qp-period", type=float, help="MPC period [s], a multiple of the sampling period (0.1)")
    qp.add_argument("--qp-horizon", type=float, help="MPC horizon [s] (1.6)")
    qp.add_argument("--solver", help="proxsuite (default), casadi, or a qpsolvers back end name")
    qp.add_argument("--unconstrained", action="store_true", help="drop the ZMP constraints")
    qp.add_argument("--zmp-margin", type=float, help="shrink the support polygons by this much [m]")


def walking_parameters(args: argparse.Namespace) -> WalkingParameters:
    """Walking parameters from the command-line flags (the seed's defaults otherwise)."""
    overrides = {
        "single_support_time": args.single_support,
        "double_support_time": args.double_support,
        "step_height": args.step_height,
        "com_height": args.com_height,
        "sampling_period": args.sampling_period,
        "preview_time": args.preview_time,
        "gravity": args.gravity,
    }
    return WalkingParameters(**{k: v for k, v in overrides.items() if v is not None})


def footstep_plan(args: argparse.Namespace, params: WalkingParameters):
    """The footstep plan and walking parameters from ``--steps`` or ``--commands``."""
    from .footsteps import steps_as_triples, stepseq

    if args.commands is not None:
        from .commands import run_script

        session = run_script(args.commands.read_text(), params=params)
        plans = session.finished_plans or ((session.plan,) if session.plan is not None else ())
        if not plans:
            raise MpcwalkError(f"{args.commands}: the script defines no footsteps")
        return plans[-1], session.params
    try:
        values = [float(token) for token in args.steps.split()]
    except ValueError as error:
        raise MpcwalkError(f"--steps must be numbers (dx dy dtheta_deg ...): {error}") from None
    return stepseq(steps_as_triples(values), params=params), params


def qp_parameters(args: argparse.Namespace, params: WalkingParameters):
    """QP parameters from the flags.

    Without ``--qp-period``, the MPC period is the default 0.1 s (Herdt 2010) when the double
    support lasts at least that long; with a shorter double support (the seed's 0.02 s) and the
    ZMP constrained, a jerk held for 0.1 s cannot cross between the feet, so the period becomes
    the double support time, and a note on standard error says so.
    """
    from .mpc import QpParameters

    overrides = {"period": args.qp_period, "horizon_time": args.qp_horizon, "solver": args.solver,
                 "zmp_margin": args.zmp_margin}
    overrides = {k: v for k, v in overrides.items() if v is not None}
    if args.unconstrained:
        overrides["constrained"] = False
    qp = QpParameters(**overrides)
    if args.qp_period is None and qp.constrained and params.double_support_time < qp.period:
        qp = replace(qp, period=params.double_support_time)
        print(f"mpcwalk: QP period {qp.period:g} s, the double support time (the default "
              f"{QpParameters().period:g} s needs a double support of at least that long; "
              "set --qp-period to choose)", file=sys.stderr)
    return qp


def generate(reference, params: WalkingParameters, generator: str, args: argparse.Namespace,
             weights: PreviewWeights | None = None):
    """Run one generator on a reference."""
    if generator == "preview":
        from .preview import PreviewController, compute_gains

        gains = compute_gains(params.com_height, params.sampling_period, params.preview_time,
                              params.gravity, weights)
        return PreviewController(gains).run(reference)
    from .mpc import QpWalkingMpc

    return QpWalkingMpc(params, qp_parameters(args, params)).run(reference)


def _summary(trajectory, reference) -> dict:
    from .geometry import signed_distance_inside

    margins = np.array([signed_distance_inside(trajectory.zmp[k], reference.polygon(k))
                        for k in range(reference.sample_count)])
    return {
        "generator": trajectory.generator,
        "samples": int(trajectory.sample_count),
        "duration_s": float(trajectory.time[-1] + trajectory.params.sampling_period),
        "zmp_tracking_max_m": float(trajectory.zmp_tracking_error.max()),
        "zmp_margin_min_m": float(margins.min()),
        "final_com_m": [float(v) for v in trajectory.com_position[-1, :2]],
    }


def command_walk(args: argparse.Namespace) -> int:
    """``mpcwalk walk``."""
    from .reference import zmp_reference

    params = walking_parameters(args)
    plan, params = footstep_plan(args, params)
    if args.whole_body:
        from .cli_wholebody import run_wholebody

        return run_wholebody(args, plan, params,
                             lambda reference, p: generate(reference, p, args.generator, args))
    reference = zmp_reference(plan, params)
    start = time.perf_counter()
    trajectory = generate(reference, params, args.generator, args)
    elapsed = time.perf_counter() - start
    summary = _summary(trajectory, reference)
    summary["steps"] = plan.step_count
    summary["generation_time_s"] = elapsed
    if args.out:
        trajectory.save(args.out)
        summary["out"] = str(args.out)
    if args.plot:
        from .plot import plot_walk

        plot_walk(reference, trajectory, args.plot,
                  title=f"{args.generator}: {plan.step_count} steps, ZMP and CoM")
        summary["plot"] = str(args.plot)
    if args.json:
        print(json.dumps(summary, indent=1))
    else:
        print(f"{summary['steps']} steps, {summary['duration_s']:.2f} s walk, "
              f"{summary['samples']} samples generated by {args.generator} in {elapsed * 1e3:.1f} ms")
        print(f"ZMP tracking error max {summary['zmp_tracking_max_m'] * 100:.2f} cm, "
              f"ZMP margin in its support polygon min {summary['zmp_margin_min_m'] * 100:.2f} cm")
        for key in ("out", "plot"):
            if key in summary:
                print(f"wrote {summary[key]}")
    return 0


def command_gains(args: argparse.Namespace) -> int:
    """``mpcwalk gains``."""
    from .preview import compute_gains, gains_to_ini, gains_to_json

    weights = PreviewWeights(zmp_error_weight=args.qe, input_increment_weight=args.r)
    gains = compute_gains(args.com_height, args.sampling_period, args.preview_time, args.gravity, weights)
    text = gains_to_json(gains) if args.format == "json" else gains_to_ini(gains)
    if args.out:
        Path(args.out).write_text(text if text.endswith("\n") else text + "\n")
    else:
        sys.stdout.write(text if text.endswith("\n") else text + "\n")
    return 0


def command_compare(args: argparse.Namespace) -> int:
    """``mpcwalk compare``: preview control and the QP on the same walk."""
    from .mpc import QpWalkingMpc, compare_generators
    from .preview import PreviewController, compute_gains
    from .reference import zmp_reference

    params = walking_parameters(args)
    plan, params = footstep_plan(args, params)
    reference = zmp_reference(plan, params)
    preview = PreviewController(compute_gains(params.com_height, params.sampling_period,
                                              params.preview_time, params.gravity))
    qp = QpWalkingMpc(params, qp_parameters(args, params))
    result, trajectories = compare_generators(reference, preview, qp, return_trajectories=True)
    if args.plot:
        from .plot import plot_walk

        plot_walk(reference, trajectories, args.plot, labels=["preview", "qp"],
                  title="Preview control and QP on the same footsteps")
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
    return 0


def command_bench(args: argparse.Namespace) -> int:
    """``mpcwalk bench``: per-cycle timings (see mpcwalk.bench)."""
    from .bench import run_benchmarks

    report = run_benchmarks(quick=args.quick, progress=True)
    if args.json:
        print(json.dumps(report, indent=1))
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``mpcwalk`` command."""
    parser = argparse.ArgumentParser(prog="mpcwalk", description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)

    walk = commands.add_parser("walk", help="generate a walk and write CSV/NPZ and a figure")
    _add_walk_arguments(walk)
    walk.add_argument("--generator", choices=("preview", "qp"), default="preview")
    walk.add_argument("--out", type=Path, help="trajectory file (.csv or .npz)")
    walk.add_argument("--plot", type=Path, help="figure file (.png, .svg, .pdf)")
    walk.add_argument("--json", action="store_true", help="print the summary as JSON")
    from .cli_wholebody import add_wholebody_arguments

    add_wholebody_arguments(walk)
    walk.set_defaults(handler=command_walk)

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

    compare = commands.add_parser("compare", help="preview control and QP side by side")
    _add_walk_arguments(compare)
    compare.add_argument("--json", action="store_true")
    compare.add_argument("--plot", type=Path, help="figure of both ZMPs against the polygons")
    compare.set_defaults(handler=command_compare)

    bench = commands.add_parser("bench", help="per-cycle timings")
    bench.add_argument("--json", action="store_true")
    bench.add_argument("--quick", action="store_true", help="fewer samples (under a minute)")
    bench.set_defaults(handler=command_bench)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``mpcwalk`` command."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.handler(args)
    except (MpcwalkError, ValueError, OSError) as error:
        message = str(error).splitlines()[0] if str(error) else type(error).__name__
        print(f"mpcwalk {args.command}: error: {message}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
