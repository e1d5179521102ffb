"""Flags shared by the walking subcommands, and their translation into library values."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from ..bounds import PlausibleRanges
from ..com.pipeline import (
    DEFAULT_STEPS,
    automatic_qp_parameters,
    default_steps,
    make_generator,
    plan_from_steps,
)
from ..com.qp.factory import solver_names
from ..com.qp.params import QpParameters
from ..errors import MpcwalkError
from ..output import OutputError, OutputFiles, check_suffix
from ..params import GRAVITY, FeasibilityLimits, PreviewWeights, WalkingParameters
from ..steps.footsteps import FootstepPlan
from ..steps.reference import ZmpReference
from ..steps.script_file import run_script_file
from ..trajectory import WalkTrajectory


def add_walk_arguments(parser: argparse.ArgumentParser) -> None:
    """The footstep, walking-parameter and QP flags of ``walk``, ``compare`` (and ``sim``)."""
    walk = parser.add_argument_group("walk")
    walk.add_argument("--steps", help='stepseq triples "dx dy dtheta_deg ..." [m m deg] (default: '
                      f'"{DEFAULT_STEPS}", its dy scaled to the --robot feet spacing)')
    walk.add_argument("--commands", type=Path, help="a script of the seed's text commands (:stepseq ...), "
                      "at most 1 MB and 10,000 lines")
    ranges = PlausibleRanges()
    for flag, name, default, unit in WALK_FLAGS:
        low, high = getattr(ranges, name)
        label = name.replace("_", " ").replace("com ", "CoM ")
        walk.add_argument(flag, type=float, metavar={"[s]": "S", "[m]": "M"}.get(unit, "M/S2"),
                          help=f"{label} {unit} (default {default:g}; plausible {low:g} to {high:g})")
    qp = parser.add_argument_group("QP generator")
    qp.add_argument("--qp-period", type=float, help="MPC period [s], a multiple of the sampling period "
                    "(default 0.1, or the double support time when shorter)")
    qp.add_argument("--qp-horizon", type=float, help="MPC horizon [s], a multiple of the QP period "
                    "(default 1.6, rounded to a whole number of QP periods)")
    qp.add_argument("--solver", help=f"QP back end (default {QpParameters().solver}): "
                    f"{', '.join(solver_names())}")
    qp.add_argument("--unconstrained", action="store_true", help="drop the ZMP constraints")
    qp.add_argument("--zmp-margin", type=float, help="shrink the support polygons by this much [m]")


#: ``(flag, WalkingParameters field, default, unit)`` of the walking-parameter flags.
WALK_FLAGS = (
    ("--single-support", "single_support_time", 0.78, "[s]"),
    ("--double-support", "double_support_time", 0.02, "[s]"),
    ("--step-height", "step_height", 0.12, "[m]"),
    ("--com-height", "com_height", 0.814, "[m]"),
    ("--sampling-period", "sampling_period", 0.005, "[s]"),
    ("--preview-time", "preview_time", 1.6, "[s]"),
    ("--gravity", "gravity", GRAVITY, "[m/s^2]"),
)

#: Library parameter name -> the flag that sets it, for error messages.
PARAMETER_FLAGS = {name: flag for flag, name, _, _ in WALK_FLAGS} | {
    "period": "--qp-period", "horizon_time": "--qp-horizon", "solver": "--solver",
    "zmp_margin": "--zmp-margin", "zmp_error_weight": "--qe", "input_increment_weight": "--r",
    "contact_time_constant": "--contact-time-constant", "settle_time": "--settle-time",
    "trunk_mass_scale": "--trunk-mass-scale", "trunk_com_offset": "--trunk-com-offset",
}

#: Allowed extensions of the output flags.
TRAJECTORY_SUFFIXES = (".csv", ".npz")
FIGURE_SUFFIXES = (".png", ".svg", ".pdf")


def check_output_flags(args: argparse.Namespace, out_suffixes: tuple[str, ...] = TRAJECTORY_SUFFIXES) -> None:
    """Check ``--out``, ``--plot``, ``--html`` before any work: known extension, writable folder.

    Raises:
        OutputError: Naming the flag and what is allowed.
    """
    for flag, suffixes in (("out", out_suffixes), ("plot", FIGURE_SUFFIXES), ("html", (".html",)),
                           ("summary_json", (".json",))):
        value = getattr(args, flag, None)
        if value is None or value == "-":
            continue
        option = "--" + flag.replace("_", "-")
        try:
            path = check_suffix(value, suffixes, f"{option}")
        except OutputError as error:
            raise OutputError(value, f"{option}: {error.reason}") from None
        folder = path.parent
        if not folder.is_dir():
            raise OutputError(path, f"{option}: folder {str(folder)!r} does not exist")
        if not os.access(folder, os.W_OK):
            raise OutputError(path, f"{option}: folder {str(folder)!r} is not writable")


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


def footstep_plan(args: argparse.Namespace, params: WalkingParameters,
                  limits: FeasibilityLimits | None = None) -> tuple[FootstepPlan, WalkingParameters]:
    """The footstep plan and walking parameters from ``--steps`` or ``--commands``.

    Without either, the default plan with ``params.feet_spacing`` (:func:`default_steps`).
    """
    limits = limits or FeasibilityLimits()
    if args.commands is not None:
        session = run_script_file(args.commands, params=params, limits=limits)
        plans = session.finished_plans or ((session.plan,) if session.plan is not None else ())
        if not plans:
            raise MpcwalkError(f"{args.commands}: the script defines no footsteps")
        return plans[-1], session.params
    steps = args.steps if args.steps is not None else default_steps(params.feet_spacing)
    return plan_from_steps(steps, params, limits), params


def qp_parameters(args: argparse.Namespace, params: WalkingParameters) -> QpParameters:
    """QP parameters from the flags (:func:`~mpcwalk.com.pipeline.automatic_qp_parameters`).

    When the period is chosen automatically, a note on standard error says so.
    """
    overrides = {"period": args.qp_period, "horizon_time": args.qp_horizon, "solver": args.solver,
                 "zmp_margin": args.zmp_margin}
    if args.unconstrained:
        overrides["constrained"] = False
    qp, note = automatic_qp_parameters(params, **overrides)
    if note:
        print(f"mpcwalk: {note}", file=sys.stderr)
    return qp


def generate(reference: ZmpReference, params: WalkingParameters, generator: str, args: argparse.Namespace,
             weights: PreviewWeights | None = None) -> WalkTrajectory:
    """Run one generator, configured by the flags, on a reference."""
    qp = qp_parameters(args, params) if generator == "qp" else None
    return make_generator(generator, params, qp, weights).run(reference)


def write_walk_outputs(args: argparse.Namespace, reference: ZmpReference, trajectory: WalkTrajectory,
                       summary: dict, title: str) -> None:
    """Write ``--out`` and ``--plot`` together (all files or none) and note them in ``summary``."""
    with OutputFiles() as outputs:  # all files or none
        if args.out:
            trajectory.save(outputs.stage(args.out))
            summary["out"] = str(args.out)
        if args.plot:
            from ..plot import plot_walk  # noqa: PLC0415 (matplotlib only when a figure is asked for)

            plot_walk(reference, trajectory, outputs.stage(args.plot), title=title)
            summary["plot"] = str(args.plot)

