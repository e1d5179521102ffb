"""``mpcwalk sim``: walk the robot in MuJoCo, closed loop or open loop, with pushes and model errors."""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace
from pathlib import Path

from ..com.pipeline import GENERATORS
from ..output import OutputFiles
from .common import add_walk_arguments, check_output_flags, footstep_plan, qp_parameters, walking_parameters
from .velocity import add_velocity_arguments, velocity_parameters, velocity_walk, wants_velocity
from .wholebody import fit_to_robot


def add_parser(commands) -> None:
    """Register ``sim``."""
    sim = commands.add_parser("sim", help="walk the robot in MuJoCo (closed loop), with pushes")
    add_walk_arguments(sim)
    add_velocity_arguments(sim)
    sim.add_argument("--generator", choices=GENERATORS, default="qp",
                     help="CoM generator of the planned walk (default %(default)s)")
    sim.add_argument("--robot", default="hrp2like", help="robot of robots/ (%(default)s)")
    sim.add_argument("--push", action="append", default=[], metavar='"T FX FY DURATION"',
                     help="force on the trunk from T [s] for DURATION [s], FX FY [N]; repeatable")
    sim.add_argument("--trunk-mass-scale", type=float, default=1.0, metavar="S",
                     help="simulated trunk mass and inertia times S (the planner does not know)")
    sim.add_argument("--trunk-com-offset", type=float, nargs=3, default=(0.0, 0.0, 0.0),
                     metavar=("DX", "DY", "DZ"), help="simulated trunk CoM shift [m], trunk frame")
    sim.add_argument("--open-loop", action="store_true", help="replay the planned joint trajectory")
    sim.add_argument("--stabilizer", choices=("dcm", "none"), help="stabilizer (default: none)")
    sim.add_argument("--replan-from", choices=("plan", "measured", "estimated"), default="plan",
                     help="state the generator's law sees: its plan (with the CoM corrections), the "
                          "measured CoM position and velocity, or their Kalman estimate past the "
                          "identified sway mode (sim/observer.py SwayKalman; default %(default)s)")
    sim.add_argument("--step-adjustment", action=argparse.BooleanOptionalAction, default=True,
                     help="move the coming landings by the measured capture point (sim/stepping.py; "
                          "default on); --no-step-adjustment walks the plan's footsteps")
    sim.add_argument("--contact-time-constant", type=float, metavar="S",
                     help="MuJoCo's contact time constant solref[0] [s] (default 0.01; 0.02 is "
                          "MuJoCo's own default, a softer ground)")
    sim.add_argument("--settle-time", type=float, help="time simulated after the walk [s] (1.0)")
    sim.add_argument("--out", type=Path, help="record of the simulation (.npz)")
    sim.add_argument("--summary-json", nargs="?", const="-", metavar="FILE",
                     help="write the summary as JSON (stdout without FILE)")
    sim.add_argument("--plot", type=Path, help="figure file (.png, .svg, .pdf)")
    sim.add_argument("--html", type=Path, help="meshcat animation of the simulated motion (.html)")
    sim.add_argument("--no-progress", action="store_true", help="no progress bar")
    sim.set_defaults(handler=command_sim)


def command_sim(args: argparse.Namespace) -> int:
    """``mpcwalk sim``."""
    from ..sim import (  # noqa: PLC0415
        Disturbances,
        Push,
        SimulationParameters,
        StabilizerParameters,
        simulate,
    )
    from ..sim.figure import plot_simulation, write_simulation_html  # noqa: PLC0415
    from ..sim.loop import DEFAULT_QP_SOLVER  # noqa: PLC0415
    from ..sim.params import ControlParameters  # noqa: PLC0415

    check_output_flags(args, (".npz",))
    disturbances = Disturbances(pushes=tuple(Push.parse(text) for text in args.push),
                                trunk_mass_scale=args.trunk_mass_scale,
                                trunk_com_offset=tuple(args.trunk_com_offset))
    plan, params = simulated_plan(args)
    qp = None
    if args.generator == "qp":
        qp = qp_parameters(args, params)
        if args.solver is None:
            qp = replace(qp, solver=DEFAULT_QP_SOLVER)
    physics = {name: value for name, value in (("settle_time", args.settle_time),
                                               ("contact_time_constant", args.contact_time_constant))
               if value is not None}
    sim = SimulationParameters(**physics)
    stabilizer = StabilizerParameters(kind=args.stabilizer) if args.stabilizer else None
    stepping = {"step_adjustment": bool(args.step_adjustment)}
    control = ControlParameters.replanning_from(args.replan_from, **stepping)
    result = simulate(plan, params, robot=args.robot, generator=args.generator, open_loop=args.open_loop,
                      qp=qp, sim=sim, disturbances=disturbances, stabilizer=stabilizer, control=control,
                      progress=not args.no_progress, fit_to_robot=False)
    summary = dict(result.summary)
    with OutputFiles() as outputs:  # all files or none
        if args.out is not None:
            result.save_npz(outputs.stage(args.out))
            summary["out"] = str(args.out)
        if args.plot is not None:
            plot_simulation(result, outputs.stage(args.plot))
            summary["plot"] = str(args.plot)
        if args.html is not None:
            write_simulation_html(result, outputs.stage(args.html))
            summary["html"] = str(args.html)
        text = json.dumps(summary, indent=1)
        if args.summary_json and args.summary_json != "-":
            outputs.stage(args.summary_json).write_text(text + "\n")
    if args.summary_json == "-":
        print(text)
    else:
        fall = "upright" if summary["upright"] else f"FELL at t = {summary['fall_time']:.2f} s"
        print(f"{summary['robot']} ({summary['generator']}): {fall}, max tilt "
              f"{summary['max_tilt_deg']:.1f} deg, final CoM error {summary['com_error_final'] * 100:.2f} cm "
              f"(max {summary['com_error_max'] * 100:.2f} cm), CoP margin min "
              f"{summary['cop_margin_min'] * 100:.2f} cm, real-time factor {summary['real_time_factor']:.2f}")
        for move in summary.get("step_adjustments") or ():
            print(f"t = {move['time']:.3f} s: landing {move['step_index']} moved by "
                  f"({move['displacement'][0] * 100:+.1f}, {move['displacement'][1] * 100:+.1f}) cm")
        if summary.get("controller_failure"):
            print(f"controller failure: {summary['controller_failure']}", file=sys.stderr)
        for key in ("out", "plot", "html"):
            if key in summary:
                print(f"wrote {summary[key]}")
    return 0


def simulated_plan(args: argparse.Namespace):
    """``(plan, params)`` of the walk to simulate, fitted to ``--robot``.

    With ``--velocity`` / ``--velocity-file`` the velocity QP chooses the footsteps first, on the
    robot's kinematic region, for ``--duration``, then stops (the CoM at rest 1.5 s after the last
    landing). The simulation then walks those footsteps with the parameters whose schedule is the
    velocity walk's (:meth:`~mpcwalk.com.velocity.VelocityWalker.reference_parameters`): its
    generator (``--generator``) replans the CoM on them from the measured state as for any
    footstep plan; the footsteps themselves stay those the velocity QP chose.

    Raises:
        CommandError: For ``--steps`` or ``--commands`` together with a velocity walk.
    """
    if wants_velocity(args):
        from ..body.kinematic_region import robot_kinematic_region  # noqa: PLC0415
        from ..errors import CommandError  # noqa: PLC0415

        for flag in ("steps", "commands"):
            if getattr(args, flag, None) is not None:
                raise CommandError(f"--{flag}", "a velocity walk chooses its own footsteps: give "
                                   "--velocity / --velocity-file or footsteps, not both")
        params = fit_to_robot(args, velocity_parameters(args))[1]
        walker = velocity_walk(args, params, robot_kinematic_region(args.robot), settle=True)[0]
        return walker.plan, walker.reference_parameters()
    _, params, limits = fit_to_robot(args, walking_parameters(args))
    return footstep_plan(args, params, limits)
