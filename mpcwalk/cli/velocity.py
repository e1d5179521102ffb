"""``mpcwalk walk --velocity "VX VY WZ" --duration S`` or ``--velocity-file F``: QP-chosen footsteps."""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import warnings

from ..com.pipeline import walk_summary
from ..com.velocity import (
    VelocityQpParameters,
    VelocitySchedule,
    VelocityWalker,
    parse_velocity_schedule,
    velocity_walking_parameters,
)
from ..com.velocity.params import SOLVERS, VelocityCommand
from ..errors import CommandError, MpcwalkError, VelocityClampedWarning
from .common import write_walk_outputs


def add_velocity_arguments(parser: argparse.ArgumentParser) -> None:
    """The velocity-walk flags of ``walk``."""
    group = parser.add_argument_group("velocity walk (Herdt 2010: the QP chooses the footsteps)")
    group.add_argument("--velocity", metavar='"VX VY WZ"',
                       help="walk at this velocity, robot frame [m/s m/s rad/s]; 0.7 / 0.1 s single / "
                       "double support unless --single-support / --double-support are given")
    group.add_argument("--velocity-file", type=argparse.FileType("r"), metavar="FILE",
                       help="a velocity schedule: lines 't vx vy wz' [s m/s m/s rad/s], t from 0")
    group.add_argument("--duration", type=float, default=10.0,
                       help="length of the velocity walk [s] (default %(default)s)")
    group.add_argument("--clamp-velocity", action="store_true",
                       help="clamp a velocity beyond the kinematic region (with a warning) instead of "
                       "refusing it")
    group.add_argument("--velocity-solver", choices=SOLVERS, default="daqp",
                       help="QP back end of the velocity walk (default %(default)s)")


def wants_velocity(args: argparse.Namespace) -> bool:
    """Whether ``walk`` was asked for a velocity walk."""
    return getattr(args, "velocity", None) is not None or getattr(args, "velocity_file", None) is not None


def velocity_schedule(args: argparse.Namespace) -> VelocitySchedule:
    """The schedule of ``--velocity`` or ``--velocity-file``.

    Raises:
        CommandError: For both flags, or a malformed value.
    """
    if args.velocity is not None and args.velocity_file is not None:
        raise CommandError("--velocity", "give --velocity or --velocity-file, not both")
    if args.velocity_file is not None:
        with args.velocity_file as stream:
            return parse_velocity_schedule(stream.read(), args.velocity_file.name)
    try:
        values = [float(token) for token in args.velocity.split()]
    except ValueError:
        values = []
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise CommandError("--velocity", f'expected three numbers "VX VY WZ" [m/s m/s rad/s], got '
                           f"{args.velocity!r}")
    return VelocitySchedule.constant(VelocityCommand(*values))


#: Time the CoM is given to settle after the last landing of a whole-body velocity walk [s].
SETTLE_TIME = 1.5


def velocity_parameters(args: argparse.Namespace):
    """The velocity walk's :class:`~mpcwalk.params.WalkingParameters` from the walk flags.

    0.7 / 0.1 s single / double support unless the flags say otherwise
    (:func:`~mpcwalk.com.velocity.velocity_walking_parameters`).
    """
    return velocity_walking_parameters(
        single_support_time=args.single_support, double_support_time=args.double_support,
        step_height=args.step_height, com_height=args.com_height, sampling_period=args.sampling_period,
        preview_time=args.preview_time, gravity=args.gravity)


def velocity_walk(args: argparse.Namespace, params, region, settle: bool) -> tuple[VelocityWalker, float]:
    """Walk ``--velocity`` / ``--velocity-file`` for ``--duration``: the walker and its time [s].

    Args:
        args: The parsed flags.
        params: Walking parameters of the walk.
        region: The kinematic region of the footsteps (None: the walker's default).
        settle: Stop after the duration and wait until the CoM is at rest
            (:func:`walk_schedule`), for the stages that need a whole walk (whole body, simulator).

    Raises:
        CommandError: For a non-positive duration, or a malformed velocity.
    """
    if not (math.isfinite(args.duration) and args.duration > 0):
        raise CommandError("--duration", f"must be a positive number of seconds, got {args.duration!r}")
    schedule = velocity_schedule(args)
    qp = VelocityQpParameters(solver=args.velocity_solver,
                              on_infeasible_command="clamp" if args.clamp_velocity else "error")
    start = time.perf_counter()
    walker = walk_schedule(VelocityWalker(params, qp, region), schedule, args.duration, settle=settle)
    return walker, time.perf_counter() - start


def run_velocity(args: argparse.Namespace) -> int:
    """Run the velocity walk of ``walk`` and write its outputs."""
    params = velocity_parameters(args)
    region = None
    if args.robot is not None or args.whole_body:
        from ..body.kinematic_region import robot_kinematic_region
        from .wholebody import DEFAULT_ROBOT, fit_to_robot

        region = robot_kinematic_region(args.robot or DEFAULT_ROBOT)
        if args.whole_body:
            params = fit_to_robot(args, params)[1]
    walker, elapsed = velocity_walk(args, params, region, settle=args.whole_body)
    if args.whole_body:
        return run_velocity_wholebody(args, walker)
    trajectory, reference, plan = walker.trajectory(), walker.reference(), walker.plan
    summary = walk_summary(trajectory, reference)
    summary.update({"steps": plan.step_count, "generation_time_s": elapsed,
                    "footsteps": [[s.x, s.y, s.yaw, s.side.value] for s in plan.supports]})
    write_walk_outputs(args, reference, trajectory, summary,
                       f"velocity QP: {plan.step_count} steps chosen, ZMP and CoM")
    if args.json:
        print(json.dumps(summary, indent=1))
    else:
        print(f"{summary['steps']} steps chosen by the velocity QP, {summary['duration_s']:.2f} s walk "
              f"in {elapsed * 1e3:.0f} ms ({len(trajectory.diagnostics['cycle_times'])} cycles, "
              f"solver {walker.qp.solver})")
        print(f"ZMP margin in its support polygon min {summary['zmp_margin_min_m'] * 100:.2f} cm")
        for key in ("out", "plot"):
            if key in summary:
                print(f"wrote {summary[key]}")
    return 0


def walk_schedule(walker: VelocityWalker, schedule: VelocitySchedule, duration: float,
                  settle: bool = False) -> VelocityWalker:
    """Advance ``walker`` for ``duration`` [s] after ``schedule`` (clamp warnings on stderr).

    With ``settle``, a zero command follows until :data:`SETTLE_TIME` after the last landing,
    so that the walk ends standing (a whole body needs a whole walk).
    """
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", VelocityClampedWarning)
        while walker.time < duration - 1e-9:
            command = schedule.at(walker.time)
            if command != walker.command:
                walker.set_velocity(command.vx, command.vy, command.wz)
            walker.advance()
        if settle:
            walker.set_velocity(0.0, 0.0, 0.0)
            settle_samples = round(SETTLE_TIME / walker.params.sampling_period)
            while walker.start is not None and (walker.landed_at() is None
                                                or walker.sample < walker.landed_at() + settle_samples):
                walker.advance()
    for note in sorted({str(w.message) for w in caught}):
        print(f"mpcwalk: warning: {note}", file=sys.stderr)
    return walker


def run_velocity_wholebody(args: argparse.Namespace, walker: VelocityWalker) -> int:
    """The whole-body stage of ``mpcwalk walk --velocity ... --whole-body`` on the walk done.

    The walk used the robot's fitted parameters (feet, half-sitting CoM height) and kinematic
    region; :func:`~mpcwalk.cli.wholebody.run_wholebody` gets the chosen plan, the parameters
    whose schedule is the walk's (:meth:`VelocityWalker.reference_parameters`) and the walk's
    own trajectory.

    Raises:
        MpcwalkError: If the whole-body stage asks for another CoM height than the walk's.
    """
    from .wholebody import run_wholebody

    trajectory, params = walker.trajectory(), walker.reference_parameters()

    def generator(reference, wanted):
        if abs(wanted.com_height - params.com_height) > 1e-9:
            raise MpcwalkError(f"--whole-body wants a CoM height of {wanted.com_height:.4g} m, the "
                               f"velocity walk ran at {params.com_height:.4g} m: give --com-height")
        return trajectory

    return run_wholebody(args, walker.plan, params, generator)
