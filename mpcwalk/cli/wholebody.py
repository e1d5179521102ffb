"""``mpcwalk walk --robot NAME --whole-body [--two-stage] [--arm-swing [GAIN]] ...``.

:func:`add_wholebody_arguments` adds the flags to the ``walk`` parser; :func:`run_wholebody` runs
the whole-body stage on a footstep plan. Outputs:

- ``--out FILE.npz``: ``t, q, joint_names, com, com_multibody, zmp_ref, zmp_cart_table,
  zmp_multibody, zmp_multibody_first_stage, angular_momentum, left_foot, right_foot`` (foot poses
  ``x, y, z, roll, pitch, yaw`` [m, rad]; ``zmp_cart_table`` is the first stage's, the target of
  the multibody ZMP; ``com`` is the CoM given to the last IK);
- ``--summary-json [FILE]``: the walk's figures (stdout without FILE): tracking errors, the
  multibody ZMP error before and after the second stage, peak ``|L_z|`` with and without the arm
  swing, the fastest joint as a fraction of its URDF velocity limit (a warning on standard error
  when a joint exceeds its limit: the walk is kept and reported, ``within_limits`` false), the
  leg-kinematics margin, and the walking parameters fitted to the robot;
- ``--plot FILE``: the reference, cart-table and multibody ZMPs against time (seed Fig. 2.9), the
  multibody ZMP error of each stage against time and the top view with the support polygons;
- ``--html FILE``: a meshcat animation (:mod:`mpcwalk.body.meshcat_export`, no server).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from ..body.arm_swing import WalkMode
from ..body.robots import available_robots
from ..errors import MpcwalkError
from ..output import OutputFiles
from ..params import FeasibilityLimits, WalkingParameters
from ..steps.reference import ZmpReference, zmp_reference
from ..trajectory import WalkTrajectory
from .common import check_output_flags

#: ``trajectory_generator(reference, params) -> WalkTrajectory``: the walk's CoM generator.
TrajectoryGenerator = Callable[[ZmpReference, WalkingParameters], WalkTrajectory]


#: ``--arm-swing`` without a value: the robot's own gain and hand weight (its ``[walk]`` table).
ROBOT_GAIN = "robot"

#: ``--robot`` when ``--whole-body`` is given without it.
DEFAULT_ROBOT = "hrp2like"


def _gain(text: str) -> float | str:
    return ROBOT_GAIN if text == ROBOT_GAIN else float(text)


def add_wholebody_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the whole-body flags to the ``mpcwalk walk`` parser (``--out``/``--plot`` are reused)."""
    group = parser.add_argument_group("whole body")
    group.add_argument("--robot", help="robot: " + ", ".join(available_robots()) + " or a folder of "
                       "MPCWALK_ROBOTS_PATH (hrp2like with --whole-body): the feet spacing, sole, CoM "
                       "height, step height and step limits become the robot's unless given")
    group.add_argument("--whole-body", action="store_true",
                       help="joint trajectory by placo IK, multibody ZMP by pinocchio")
    group.add_argument("--two-stage", action="store_true",
                       help="second preview stage correcting the multibody ZMP (seed 2.3.4)")
    group.add_argument("--arm-swing", type=_gain, nargs="?", const=ROBOT_GAIN,
                       metavar="GAIN", help="arm swing heuristic, hand/foot gain (default: the "
                       "robot's [walk] arm_swing_gain)")
    group.add_argument("--momentum-weight", type=float, help="angular momentum task weight")
    group.add_argument("--momentum-selection", help="controlled momentum components, e.g. "
                       "Px,Py,Pz,Lz (default all six)")
    group.add_argument("--hip-height-offsets", help='walk mode 1: CoM height offset per step '
                       '"dz_1 dz_2 ..." [m]')
    group.add_argument("--upper-body-waypoints", type=Path, help="walk mode 3: JSON list of "
                       '[time_s, {"joint": angle_rad}] way-points')
    group.add_argument("--html", type=Path, help="meshcat animation of the walk (.html)")
    group.add_argument("--summary-json", nargs="?", const="-", metavar="FILE",
                       help="write the whole-body summary as JSON (stdout without FILE)")
    group.add_argument("--progress", action="store_true",
                       help="progress bars on stderr, one per stage (IK, multibody ZMP, second stage)")


def fit_to_robot(args: argparse.Namespace, params: WalkingParameters
                 ) -> tuple[Any, WalkingParameters, FeasibilityLimits]:
    """The robot of ``--robot`` and the walk fitted to it (:mod:`mpcwalk.body.fitted_walk`).

    The flags given (``--com-height``, ``--step-height``) keep their values.

    Returns:
        ``(description, params, limits)``.
    """
    from ..body.fitted_walk import robot_feasibility_limits, robot_walking_parameters  # noqa: PLC0415
    from ..body.robots import robot_description  # noqa: PLC0415

    description = robot_description(getattr(args, "robot", None) or DEFAULT_ROBOT)
    given = [name for name in ("com_height", "step_height") if getattr(args, name, None) is not None]
    return (description, robot_walking_parameters(description, params, given),
            robot_feasibility_limits(description))


def wholebody_parameters(args: argparse.Namespace, description: Any = None):
    """:class:`~mpcwalk.body.wholebody.WholeBodyParameters` from the flags.

    ``--arm-swing`` without a gain takes the robot's ``[walk]`` gain and hand weight (those of
    ``description``; the defaults of :class:`~mpcwalk.body.walk_table.RobotWalkSettings` if None).
    """
    from ..body.walk_table import RobotWalkSettings  # noqa: PLC0415
    from ..body.wholebody_params import MOMENTUM_COMPONENTS, WholeBodyParameters  # noqa: PLC0415

    walk = description.walk if description is not None else RobotWalkSettings()
    values: dict[str, Any] = {"arm_swing_weight": walk.arm_swing_weight}
    if getattr(args, "momentum_weight", None) is not None:
        values["momentum_weight"] = args.momentum_weight
    if getattr(args, "momentum_selection", None):
        chosen = {token.strip() for token in args.momentum_selection.split(",") if token.strip()}
        unknown = chosen - set(MOMENTUM_COMPONENTS)
        if unknown:
            raise MpcwalkError(f"--momentum-selection: unknown component(s) {sorted(unknown)}; "
                               f"use {','.join(MOMENTUM_COMPONENTS)}")
        values["momentum_selection"] = tuple(c in chosen for c in MOMENTUM_COMPONENTS)
    if getattr(args, "arm_swing", None) is not None:
        values["arm_swing_gain"] = walk.arm_swing_gain if args.arm_swing == ROBOT_GAIN \
            else args.arm_swing
    if getattr(args, "hip_height_offsets", None):
        try:
            offsets = tuple(float(v) for v in args.hip_height_offsets.split())
        except ValueError as error:
            raise MpcwalkError(f"--hip-height-offsets must be numbers [m]: {error}") from None
        values.update(mode=WalkMode.HIP_HEIGHT, com_height_offsets=offsets)
    if getattr(args, "upper_body_waypoints", None):
        points = json.loads(Path(args.upper_body_waypoints).read_text())
        values.update(mode=WalkMode.UPPER_BODY_WAYPOINTS,
                      upper_body_waypoints=tuple((float(t), dict(a)) for t, a in points))
    return WholeBodyParameters(**values)


def _percentiles(samples: np.ndarray) -> dict[str, float]:
    return {"median": float(np.median(samples)), "p99": float(np.percentile(samples, 99))}


def tracking_errors(model: Any, description: Any, q: np.ndarray,
                    trajectory: WalkTrajectory, com_target: np.ndarray) -> dict[str, float]:
    """Largest foot and CoM errors [m] of configurations, by pinocchio's forward kinematics."""
    import pinocchio as pin  # noqa: PLC0415

    data = model.createData()
    frames = [model.getFrameId(description.foot_frame(s)) for s in ("left", "right")]
    foot, com = 0.0, 0.0
    for k, qk in enumerate(q):
        pin.framesForwardKinematics(model, data, qk)
        for frame, target in zip(frames, (trajectory.left_foot[k], trajectory.right_foot[k]),
                                 strict=True):
            foot = max(foot, float(np.linalg.norm(data.oMf[frame].translation - target[:3])))
        com = max(com, float(np.linalg.norm(pin.centerOfMass(model, data, qk) - com_target[k])))
    lower, upper = model.lowerPositionLimit[7:], model.upperPositionLimit[7:]
    margin = float(np.min(np.minimum(q[:, 7:] - lower, upper - q[:, 7:])))
    return {"foot_error_max": foot, "com_error_max": com, "joint_limit_margin_min": margin}


def run_wholebody(args: argparse.Namespace, plan: Any, params: WalkingParameters,
                  trajectory_generator: TrajectoryGenerator) -> int:
    """Whole-body stage of ``mpcwalk walk``.

    ``params`` are normally fitted to the robot already (:func:`fit_to_robot`); unless
    ``--com-height`` was given, the walk's CoM height becomes the robot's half-sitting CoM height
    in any case. The walk is generated by ``trajectory_generator(reference, params)`` and checked
    against the legs (:func:`mpcwalk.body.reach.check_leg_kinematics`, before any IK), then IK,
    multibody ZMP, the optional second stage; the arm-swing comparison runs the final stage's IK
    with and without the heuristic (the robot's gain and hand weight when it is off).

    Args:
        args: Parsed flags (those of :func:`add_wholebody_arguments`, plus ``out``, ``plot``,
            ``com_height`` of ``mpcwalk walk`` when present).
        plan: Footstep plan.
        params: Walking parameters.
        trajectory_generator: CoM generator ``(reference, params) -> WalkTrajectory``.

    Returns:
        The exit status (0).

    Raises:
        LegReachError: If a leg cannot make the walk (before the IK runs).
    """
    from ..body.joint_speed import joint_speed_report  # noqa: PLC0415
    from ..body.reach import check_leg_kinematics  # noqa: PLC0415
    from ..body.robots import robot_description  # noqa: PLC0415
    from ..body.two_stage import run_stage, two_stage_correction  # noqa: PLC0415
    from ..body.wholebody import WholeBodyGenerator  # noqa: PLC0415

    started = time.perf_counter()
    check_output_flags(args, (".npz",))
    out = Path(args.out) if getattr(args, "out", None) else None
    description = robot_description(getattr(args, "robot", None) or DEFAULT_ROBOT)
    wb_params = wholebody_parameters(args, description)
    progress = bool(getattr(args, "progress", False))
    robot_name = description.name

    def bar(stage: str) -> bool | str:
        return f"{robot_name}: IK, {stage}" if progress else False

    generator = WholeBodyGenerator(description, wb_params)
    if getattr(args, "com_height", None) is None:
        params = replace(params, com_height=generator.standing_com_height())
    reference = zmp_reference(plan, params)
    trajectory = trajectory_generator(reference, params)
    leg_margin = check_leg_kinematics(description, generator.model, trajectory)
    first = run_stage(generator, trajectory, bar("first stage"))
    result = two_stage_correction(generator, trajectory, progress=bar("second stage"), first=first) \
        if args.two_stage else None
    final = result.second if result is not None else first
    other_gain = 0.0 if wb_params.arm_swing_gain != 0.0 else description.walk.arm_swing_gain
    other = run_stage(WholeBodyGenerator(description, replace(wb_params,
                                                              arm_swing_gain=other_gain)),
                      final.trajectory, bar("arm swing " + ("off" if other_gain == 0.0 else "on")
                                            + " (comparison)"))
    with_swing, without_swing = (final, other) if other_gain == 0.0 else (other, final)
    elapsed = time.perf_counter() - started

    summary: dict[str, Any] = {"robot": description.name, "samples": final.joints.sample_count,
                               "com_height": params.com_height, "two_stage": bool(args.two_stage),
                               "walk_parameters": {name: getattr(params, name) for name in (
                                   "feet_spacing", "foot_length", "foot_width", "com_height",
                                   "step_height")}}
    summary.update(tracking_errors(generator.model, description, final.joints.q,
                                   final.trajectory, final.joints.com_target))
    before = np.abs(first.analysis.zmp - trajectory.zmp).max(axis=0)
    after = result.zmp_error_max(2) if result is not None else None
    summary["zmp_multibody_error_max"] = {
        "before": [float(v) for v in before],
        "after": None if after is None else [float(v) for v in after]}
    summary["angular_momentum_z_peak"] = {
        "without_arm_swing": without_swing.analysis.angular_momentum_z_peak,
        "with_arm_swing": with_swing.analysis.angular_momentum_z_peak,
        "arm_swing_gain": wb_params.arm_swing_gain or other_gain,
        "lowered": with_swing.analysis.angular_momentum_z_peak
        < without_swing.analysis.angular_momentum_z_peak}
    summary["joint_speed"] = joint_speed_report(generator.model, final.joints)
    summary["leg_joint_limit_margin_min_rad"] = leg_margin
    summary["ik_cycle_s"] = _percentiles(final.joints.solve_time)
    summary["multibody_zmp_cycle_s"] = _percentiles(final.analysis.cycle_time)
    summary["wall_time_s"] = elapsed
    summary["walk_duration_s"] = float(final.joints.time[-1] + params.sampling_period)

    with OutputFiles() as outputs:  # all files or none
        if out is not None:
            np.savez(outputs.stage(out), t=final.joints.time, q=final.joints.q,
                     joint_names=np.array(final.joints.joint_names), com=final.joints.com_target,
                     com_multibody=final.analysis.com, zmp_ref=trajectory.zmp_reference,
                     zmp_cart_table=trajectory.zmp, zmp_multibody=final.analysis.zmp,
                     zmp_multibody_first_stage=first.analysis.zmp,
                     angular_momentum=final.analysis.momentum[:, 3:],
                     left_foot=trajectory.left_foot, right_foot=trajectory.right_foot,
                     robot=description.name)
            summary["out"] = str(out)
        if getattr(args, "plot", None):
            stages = [("multibody ZMP" + (" (first stage)" if result else ""), first.analysis.zmp)]
            if result is not None:
                stages.append(("multibody ZMP (second stage)", result.second.analysis.zmp))
            from ..plot import plot_wholebody  # noqa: PLC0415

            plot_wholebody(outputs.stage(args.plot), reference, trajectory, stages,
                           title=f"{description.name}: {plan.step_count} steps, ZMP of the multibody model")
            summary["plot"] = str(args.plot)
        if getattr(args, "html", None):
            from ..body.meshcat_export import write_walk_html  # noqa: PLC0415

            soles = [(step.sole(params.foot_length, params.foot_width), step.side.value)
                     for step in (plan.left_start, plan.right_start, *plan.supports[1:])]
            write_walk_html(outputs.stage(args.html), description, final.joints, walk=trajectory,
                            footprints=soles, zmp_multibody=final.analysis.zmp)
            summary["html"] = str(args.html)
        summary_json = getattr(args, "summary_json", None)
        if summary_json and summary_json != "-":
            outputs.stage(summary_json).write_text(json.dumps(summary, indent=1) + "\n")
    _report(summary, getattr(args, "summary_json", None))
    return 0


def joint_speed_warning(speed: dict[str, Any]) -> str | None:
    """The warning for a joint faster than its URDF limit (``summary["joint_speed"]``), or None.

    A walk whose fastest joint exceeds its velocity limit is a warning, not an error: the joint
    trajectory is still consistent (feet and CoM tracked), the limit is a servo's rating that a
    real robot may or may not tolerate, and the summary says so (``within_limits`` false).
    """
    if speed["within_limits"]:
        return None
    return (f"mpcwalk: warning: {speed['joint']} reaches {speed['max_fraction_of_limit']:.2f} x its "
            f"URDF velocity limit at t = {speed['time_s']:.3f} s; slow the walk down (longer "
            "--single-support) or lower --step-height")


def _report(summary: dict[str, Any], summary_json: str | None) -> None:
    warning = joint_speed_warning(summary["joint_speed"])
    if warning:
        print(warning, file=sys.stderr)
    if summary_json == "-":
        print(json.dumps(summary, indent=1))
        return
    before, after = (summary["zmp_multibody_error_max"][key] for key in ("before", "after"))
    lz = summary["angular_momentum_z_peak"]
    print(f"{summary['robot']}: {summary['samples']} samples, feet tracked to "
          f"{summary['foot_error_max'] * 1e3:.3f} mm, CoM to {summary['com_error_max'] * 1e3:.3f} mm")
    print(f"multibody ZMP error max x {before[0] * 100:.2f} cm, y {before[1] * 100:.2f} cm" +
          ("" if after is None else f"; after the second stage x {after[0] * 100:.2f} cm, "
           f"y {after[1] * 100:.2f} cm"))
    print(f"|L_z| peak {lz['without_arm_swing']:.3f} kg m^2/s without arm swing, "
          f"{lz['with_arm_swing']:.3f} with (gain {lz['arm_swing_gain']:g})")
    speed = summary["joint_speed"]
    print(f"fastest joint {speed['joint']} at {speed['max_fraction_of_limit']:.2f} of its URDF "
          f"velocity limit ({speed['speed_rad_s']:.2f} / {speed['limit_rad_s']:.2f} rad/s)")
    for key in ("out", "plot", "html"):
        if key in summary:
            print(f"wrote {summary[key]}", file=sys.stdout)
