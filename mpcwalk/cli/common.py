"""Flags shared by the walking subcommands, and their translation into library values."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..com.pipeline import (
    DEFAULT_STEPS,
    automatic_qp_parameters,
    default_steps,
    make_generator,
    plan_from_steps,
)
from ..com.qp.params import QpParameters
from ..errors import MpcwalkError
from ..params import GRAVITY, FeasibilityLimits, PreviewWeights, WalkingParameters
from ..steps.commands import run_script
from ..steps.footsteps import FootstepPlan
from ..steps.reference import ZmpReference
from ..trajectory import WalkTrajectory


def add_walk_arguments(parser: argparse.ArgumentParser) -> None:
    """The footstep, walking-parameter and QP flags of ``walk``, ``compare`` (and ``sim``)."""
    walk = parser.add_argument_group("walk")
    walk.add_argument("--steps", help='stepseq triples "dx dy dtheta_deg ..." [m m deg] (default: '
                      f'"{DEFAULT_STEPS}", its dy scaled to the --robot feet spacing)')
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


def footstep_plan(args: argparse.Namespace, params: WalkingParameters,
                  limits: FeasibilityLimits | None = None) -> tuple[FootstepPlan, WalkingParameters]:
    """The footstep plan and walking parameters from ``--steps`` or ``--commands``.

    Without either, the default plan with ``params.feet_spacing`` (:func:`default_steps`).
    """
    limits = limits or FeasibilityLimits()
    if args.commands is not None:
        session = run_script(args.commands.read_text(), params=params, limits=limits)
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
