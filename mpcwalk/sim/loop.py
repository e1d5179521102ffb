"""The closed loop: every control cycle, measure, replan the CoM, stabilize, track, actuate.

Each control cycle ``k`` (the walk's sampling period, 5 ms by default):

1. **Measure** (:mod:`mpcwalk.sim.measurement`): CoM position and velocity, CoP per foot.
2. **Replan** the CoM: the generator's law is evaluated on the observed state, its own
   cart-table state (the command) plus the gains of
   :class:`~mpcwalk.sim.params.ControlParameters` times the innovation, the measured CoM position
   and velocity minus the ones the commands predict (:mod:`mpcwalk.sim.observer`; the acceleration
   is the planned one). The QP (:class:`~mpcwalk.com.mpc.QpWalkingMpc`) solves from that initial
   state once per MPC period; preview control (:class:`~mpcwalk.com.online.PreviewStreaming`)
   applies its law ``u = -Kx x + Ks sum e + sum F p`` to it. The jerk advances the generator's own
   state (Smith's predictor), never the measurement: at gains 1
   (:meth:`ControlParameters.measured`) the generator replans from the measured state without
   integrating the tracking lag cycle after cycle.
3. **Stabilize** (:mod:`mpcwalk.sim.stabilizer`): DCM feedback with the ZMP clamped in the support
   polygon adds a CoM offset.
4. **Track** (:mod:`mpcwalk.sim.tracking`): the whole-body IK reaches the planned feet and the CoM
   target. The target is corrected by the filtered difference between the measured CoM and the
   planner model's CoM of the measured configuration, so that a CoM the model gets wrong (a
   heavier trunk) is still brought where the plan wants it.
5. **Actuate** (:mod:`mpcwalk.sim.model`): servos towards the IK's configuration, ramped over the
   cycle at the commanded velocity, plus the inverse-dynamics feedforward; physics steps.

``open_loop=True`` replays the offline whole-body plan (:meth:`WholeBodyGenerator.solve` of the
generator's trajectory, velocities and accelerations by central differences) through the same
servos and feedforward.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Callable
from dataclasses import asdict, replace
from typing import Any

import numpy as np

from .. import optional as _optional
from ..body.kinematic_region import robot_kinematic_region
from ..body.multibody import finite_difference_motion
from ..body.robots import robot_description
from ..body.wholebody import WholeBodyGenerator
from ..body.wholebody_params import WholeBodyParameters
from ..com.cart_table import CartTable
from ..com.online import PreviewStreaming
from ..com.pipeline import automatic_qp_parameters, make_generator
from ..com.qp.params import QpParameters
from ..com.qp.soft import soft_cycle_jerks
from ..errors import NoSolutionFound, ParameterError
from ..params import PreviewWeights, WalkingParameters
from ..steps.footsteps import FootstepPlan
from ..steps.reference import zmp_reference
from .measurement import DelayedMeasurements, measure
from .model import build_model, mujoco_module
from .observer import InnovationNotch, SwayKalman, TrackingLag, drift_step
from .params import ControlParameters, Disturbances, SimulationParameters
from .recorder import Recorder
from .result import SimulationResult
from .setup import default_plan, robot_walking_parameters, standing_plan
from .stabilizer import DcmStabilizer, StabilizerParameters
from .stepping import StepAdjuster
from .sway import IDENTIFICATION_TIME, SwayModel, multisine, sway_models
from .tracking import InverseDynamics, WholeBodyTracker, weight_shares

#: QP back end of the loop when no QP settings are given (daqp with a persistent model: the
#: fastest here, see the README's performance section).
DEFAULT_QP_SOLVER = "daqp-direct"

#: CoM height, as a fraction of the start's, below which the robot has fallen.
FALL_HEIGHT_RATIO = 0.6


class LoopGenerator:
    """The CoM generator of the closed loop: its law on the observed state, its model advanced by it."""

    def __init__(self, name: str, params: WalkingParameters, qp: QpParameters | None,
                 every_cycle: bool = False, weights: PreviewWeights | None = None, soften: bool = True):
        generator = make_generator(name, params, qp, weights)
        self.solve_every = 1 if every_cycle or name == "preview" else generator.cycle_samples
        self.held = 0  # samples left on the current QP jerk
        self.streaming = PreviewStreaming(generator) if name == "preview" else generator
        if hasattr(self.streaming, "reset"):
            self.streaming.reset()
        self.name = name
        self.ratio = params.zmp_to_com_ratio
        model = CartTable(params.sampling_period, params.com_height, params.gravity)
        self.state_matrix, self.input_matrix = model.state_matrix, model.input_matrix
        self.failures: list[str] = []
        self.soften, self.softened = soften, 0  # softened QP when the hard one has no solution

    def start(self, com_xy: np.ndarray) -> Any:
        """The generator's state at rest above ``com_xy`` [m]."""
        return self.streaming.initial_state(com_xy)

    def cycle(self, state: Any, observed: np.ndarray, reference: Any) -> tuple[Any, np.ndarray]:
        """The law of the generator applied to ``observed`` ``(3, 2)``; its model advanced by it.

        The jerk is the generator's answer to the observed state (the QP solved from it, preview
        control's law evaluated on it); the generator's own cart-table state ``state.com_state``
        (the command, the Smith predictor's undelayed model) is advanced by that jerk.

        Returns:
            The generator's state at the next sample and the ZMP of the observed state.
        """
        internal = state.com_state
        zmp = observed[0] - self.ratio * observed[2]
        if self.name == "preview":
            query = type(state)(observed, state.error_sum, state.sample)
        else:
            query = type(state)(observed, state.previous_jerk, state.sample, state.cycle)
        if self.held > 0:  # within an MPC period: the QP's jerk is held
            self.held -= 1
            jerk = state.previous_jerk
            following = self.state_matrix @ internal + np.outer(self.input_matrix, jerk)
            return type(state)(following, jerk, state.sample + 1, state.cycle), zmp
        try:
            output = self.streaming.cycle(query, reference)
            self.held = self.solve_every - 1
        except NoSolutionFound as error:
            self.failures.append(f"sample {state.sample}: {error.status}")
            jerk = state.previous_jerk  # hold the last jerk (counted in the summary) ...
            if self.soften and self.name == "qp":  # ... or the softened QP's (com/qp/soft.py)
                try:
                    jerk = soft_cycle_jerks(self.streaming, query, reference)[0][0].copy()
                    self.softened += 1
                    self.held = self.solve_every - 1
                except NoSolutionFound:
                    pass
            following = self.state_matrix @ internal + np.outer(self.input_matrix, jerk)
            return type(state)(following, jerk, state.sample + 1, state.cycle + 1), zmp
        jerk = output.jerks[0].copy()
        following = self.state_matrix @ internal + np.outer(self.input_matrix, jerk)
        if self.name == "preview":
            error_sum = output.state.error_sum
            return type(output.state)(following, error_sum, state.sample + 1), zmp
        return type(output.state)(following, jerk, state.sample + 1, state.cycle + 1), zmp


def simulate(plan: FootstepPlan | None = None, params: WalkingParameters | None = None, *,
             robot: str = "hrp2like", generator: str = "qp", open_loop: bool = False,
             qp: QpParameters | None = None, sim: SimulationParameters | None = None,
             disturbances: Disturbances | None = None,
             stabilizer: StabilizerParameters | None = None, control: ControlParameters | None = None,
             wholebody: WholeBodyParameters | None = None, progress: bool = False,
             fit_to_robot: bool = True,
             command_excitation: Callable[[float], np.ndarray] | None = None) -> SimulationResult:
    """Walk a footstep plan in MuJoCo, closed loop (or open loop), with disturbances.

    Args:
        plan: Footsteps (None: the default walk, built with the robot's parameters).
        params: Walking parameters; the CoM height, sole size, feet spacing and step height become
            the robot's (:func:`~mpcwalk.sim.setup.robot_walking_parameters`) unless
            ``fit_to_robot`` is False.
        robot: Robot name (``hrp2like``, ``talos``, ``g1``).
        generator: CoM generator, ``"qp"`` or ``"preview"``.
        open_loop: Replay the offline whole-body plan instead of closing the loop.
        qp: QP settings (None: :func:`~mpcwalk.com.pipeline.automatic_qp_parameters`).
        sim: Physics, measurement and fall settings.
        disturbances: Pushes and trunk model errors (simulator only).
        stabilizer: Stabilizer settings (off by default).
        control: How the measured state enters the generator's law, and the CoM corrections.
        wholebody: Whole-body IK weights.
        progress: Show a tqdm progress bar.
        fit_to_robot: Fit ``params`` to the robot (False: use them as they are).
        command_excitation: ``t -> (2,)`` offset added to the IK's CoM target at the command's
            time ``t`` [m] (closed loop only; for identifying the command-to-measurement
            transfer, :mod:`mpcwalk.sim.sway`). None: none.

    Returns:
        The record and its summary (:class:`~mpcwalk.sim.result.SimulationResult`).
    """
    mujoco = mujoco_module()
    pin = _optional.pinocchio()
    sim = sim or SimulationParameters()
    disturbances = disturbances or Disturbances()
    stabilizer = stabilizer or StabilizerParameters()
    control = control or ControlParameters()
    description = robot_description(robot)
    params = robot_walking_parameters(params, description) if fit_to_robot else \
        (params or WalkingParameters())
    plan = plan if plan is not None else default_plan(params)
    reference = zmp_reference(plan, params)
    check_generator(generator)
    if generator == "qp" and qp is None:
        qp = replace(automatic_qp_parameters(params)[0], solver=DEFAULT_QP_SOLVER)
    weights = None  # preview control's weights (the QP's are in its QpParameters)
    if control.jerk_weight is not None and not open_loop:
        weights = PreviewWeights(input_increment_weight=control.jerk_weight)
    planned = make_generator(generator, params, qp, weights).run(reference)
    body = WholeBodyGenerator(description, wholebody)
    period = params.sampling_period
    substeps = sim.substeps(period)
    omega = math.sqrt(params.gravity / params.com_height)
    model = build_model(description, body.joint_names, sim, disturbances)
    data = mujoco.MjData(model.model)
    count = reference.sample_count
    cycles = count + int(round(sim.settle_time / period))
    last = count - 1

    adjuster = None
    if open_loop:
        joints = body.solve(planned)
        plan_v, plan_a = finite_difference_motion(body.model, joints.q, period)
        q_command = joints.q[0]
    else:
        tracker = WholeBodyTracker(body, reference, period)
        q_command = tracker.start(planned.com_position[0])
        loop_generator = LoopGenerator(generator, params, qp, control.replan_every_cycle, weights,
                                       control.soft_fallback)
        follow = control.command_follow if generator == "qp" else None  # command_follow.py
        followed, shift = 0, np.zeros((3, 2))
        state = loop_generator.start(reference.zmp[0])
        stab = DcmStabilizer(stabilizer, omega, period)
        predicted = state.com_state.copy()
        correction, drift = np.zeros(2), np.zeros(2)
        pin_data = body.model.createData()
        com_target = planned.com_position[0].copy()
        lag = TrackingLag(control.tracking_lag, period, com_target[:2])
        expected = lag.expected(com_target[:2], np.zeros(2))
        innovation = np.zeros((2, 2))
        kalman = None
        if control.observer == "kalman":  # the sway mode identified once per robot and ground
            models = identify_sway(description.name, sim.timestep, sim.friction, sim.contact_time_constant)
            kalman = SwayKalman(models, period, com_target[:2], control.kalman_sway_excitation,
                                control.kalman_offset_acceleration, control.kalman_position_noise,
                                control.kalman_velocity_noise)
        notch = InnovationNotch(control.innovation_notch_frequency, control.innovation_notch_quality,
                                period) if control.innovation_notch_frequency > 0.0 else None
        planned_dcm = planned.com_position[:, :2] + planned.com_velocity[:, :2] / omega
        adjuster = StepAdjuster(reference, planned_dcm, omega, robot_kinematic_region(description.name),
                                control.step_reach(params), control.step_lock_time) \
            if control.step_adjustment else None
    inverse = InverseDynamics(body.model, (description.left_foot_frame, description.right_foot_frame))
    data.qpos[:] = model.qpos_from_configuration(q_command)
    mujoco.mj_forward(model.model, data)
    readings = DelayedMeasurements(sim.measurement_delay, sim.measurement_noise_com,
                                   sim.measurement_noise_velocity, sim.measurement_noise_cop, sim.seed)
    recorder = Recorder(cycles, model, reference, planned)
    start_height = float(data.subtree_com[model.root_body][2])
    fall_time, failure = None, None
    v_previous = np.zeros(body.model.nv)
    a_command = np.zeros(body.model.nv)
    kp, kv = model.servos.kp, model.servos.kv
    dt = sim.timestep
    joint_slice = slice(7, None)
    ticks = range(cycles)
    if progress:
        from tqdm import tqdm  # noqa: PLC0415

        ticks = tqdm(ticks, desc=f"sim {description.name} ({'open loop' if open_loop else generator})",
                     unit="cycle")
    wall_start = time.perf_counter()
    for k in ticks:
        t0 = time.perf_counter()
        reading = measure(model, data)
        recorder.state(k, data)
        if fall_time is None and (reading.tilt > math.radians(sim.fall_tilt_deg)
                                  or reading.com_in_world[2] < FALL_HEIGHT_RATIO * start_height):
            fall_time = reading.time
        if fall_time is not None and reading.time > fall_time + sim.stop_after_fall:
            break
        seen = readings(reading)
        kr = min(k, last)
        zmp_command = planned.zmp[kr]
        if open_loop:
            kn = min(k + 1, last)
            q_next = joints.q[kn]
            v_command, a_command = plan_v[kr], plan_a[kr]
            com_target = planned.com_position[kr]
        else:
            offset = stab.offset
            intended = predicted[:2] + offset  # CoM position and velocity meant for this sample
            measured = np.array([seen.com_in_world[:2], seen.com_velocity_in_world[:2]])
            error = measured - intended
            if adjuster is not None:  # footsteps moved by the measured capture point (stepping.py)
                moved = adjuster.update(k, reading.time, measured[0] + measured[1] / omega)
                if moved is not None:
                    reference = tracker.feet = moved
            if control.com_integral_time > 0.0:  # low-pass of the offset from command to real CoM
                rate = min(1.0, period / control.com_integral_time)
                if control.com_correction == "tracking":  # all between command and measurement
                    error_now = measured[0] - com_target[:2]
                else:  # what the planner's model gets wrong
                    q_measured = model.configuration_from_qpos(data.qpos)
                    error_now = measured[0] - pin.centerOfMass(body.model, pin_data, q_measured)[:2]
                correction += rate * (error_now - correction)
            if control.com_drift_time > 0.0:  # slow integral of what is left (compliance, slip)
                drift = drift_step(drift, error[0], period, control.com_drift_time, control.com_drift_limit)
            # The innovation: what the commands do not explain (Smith's predictor). The expectation
            # follows the generator's command without the corrections, which act on what they
            # remove from it.
            raw = measured - expected if kalman is None else kalman.offset(measured)
            filter_rate = min(1.0, period / control.innovation_filter_time) \
                if control.innovation_filter_time > 0.0 else 1.0
            if notch is not None:  # the band of the unmodelled sway mode removed
                raw = notch(raw)
            innovation += filter_rate * (raw - innovation)
            observed = predicted.copy()
            observed[0] += control.position_feedback * innovation[0]
            observed[1] += control.velocity_feedback * innovation[1]
            if control.acceleration_feedback and np.all(np.isfinite(seen.cop_in_world)):
                pendulum = omega**2 * (seen.com_in_world[:2] - seen.cop_in_world)
                observed[2] += control.acceleration_feedback * (pendulum - predicted[2])
            if follow is not None:  # the command towards the measured state beyond a band, QP only
                shift = follow.shift(measured - intended, omega, period, reference.support[kr],
                                     reference.left_foot[kr][5], reference.right_foot[kr][5])
                if shift.any():
                    state = replace(state, com_state=state.com_state + shift)
                    observed += shift
                    loop_generator.held, followed = 0, followed + 1
            state, zmp_plan = loop_generator.cycle(state, observed, reference)
            offset = stab.update(measured[0], measured[1], intended[0], intended[1], zmp_plan,
                                 reference.polygon(kr))
            zmp_command = stab.last_zmp_command
            predicted = state.com_state.copy()
            com_target = np.array([*(predicted[0] + offset[0] - correction - drift), params.com_height])
            if command_excitation is not None:
                com_target[:2] += command_excitation(reading.time + period)
            expected = lag.expected(predicted[0] + offset[0], predicted[1] + offset[1])
            if kalman is not None:
                kalman.command(predicted[0] + offset[0])
            t_generator = time.perf_counter()
            try:
                q_next = tracker.step(k + 1, com_target)
            except RuntimeError as error:
                failure = f"t = {reading.time:.3f} s: placo's IK failed: {error}"
                break
            v_command = pin.difference(body.model, q_command, q_next) / period
            filter_time = control.feedforward_filter_time
            rate = min(1.0, period / filter_time) if filter_time else 1.0
            if not shift.any():  # a followed command's velocity step is no acceleration
                a_command = a_command + rate * ((v_command - v_previous) / period - a_command)
            v_previous = v_command
        zmp_share = planned.zmp[kr]  # the plan's ZMP, moved with the footsteps
        if adjuster is not None and adjuster.adjustments:
            zmp_share = zmp_share + reference.zmp[kr] - adjuster.original_reference.zmp[kr]
        shares = weight_shares(reference.support[kr], zmp_share, reference.left_foot[kr],
                               reference.right_foot[kr])
        feedforward = inverse(q_command, v_command, a_command, shares)
        t_ik = time.perf_counter()
        joint_velocity = v_command[6:]
        bias = (kv * joint_velocity + feedforward) / kp
        force = np.zeros(3)
        for push in disturbances.pushes:
            if push.active(data.time + 0.5 * period):
                force += [push.force_x, push.force_y, 0.0]
        data.xfrc_applied[model.trunk_body, :3] = force
        for step in range(1, substeps + 1):
            data.ctrl[model.actuator_index] = q_command[joint_slice] + joint_velocity * (step * dt) + bias
            mujoco.mj_step(model.model, data)
        t_end = time.perf_counter()
        t_split = t0 if open_loop else t_generator
        recorder.add(k, reading, com_target, zmp_command, force,
                     (t_split - t0, t_ik - t_split, t_end - t_ik, t_end - t0))
        q_command = q_next
    wall = time.perf_counter() - wall_start
    recorder.reference = reference  # with the moved footsteps, if any
    if failure is not None and fall_time is None:
        fall_time = float(data.time)
    result = recorder.result(description.name, "open-loop" if open_loop else generator, fall_time,
                             disturbances.impulse, wall)
    result.summary["controller_failure"] = failure
    failures = [] if open_loop else loop_generator.failures
    result.summary["generator_failures"] = len(failures)
    result.summary["generator_failure_first"] = failures[0] if failures else None
    result.summary["generator_softened"] = 0 if open_loop else loop_generator.softened
    result.summary["command_followed"] = 0 if open_loop else followed
    moves = [] if adjuster is None else adjuster.adjustments
    result.summary["step_adjustments"] = [asdict(move) for move in moves]
    if moves:  # the final CoM error to the moved plan's end (its final feet's midpoint shift)
        shift = reference.zmp[-1] - adjuster.original_reference.zmp[-1]
        result.summary["com_error_final_moved"] = float(np.linalg.norm(
            result.com_measured[-1, :2] - planned.com_position[-1, :2] - shift))
    return result


def check_generator(name: str) -> None:
    """Raise :class:`ParameterError` unless ``name`` is a CoM generator the loop runs."""
    if name not in ("qp", "preview"):
        raise ParameterError("generator", name, "qp or preview")


@functools.lru_cache(maxsize=16)
def identify_sway(robot: str, timestep: float, friction: float,
                  contact_time_constant: float) -> tuple[SwayModel, SwayModel]:
    """The sway models ``(x, y)`` of a robot on a ground (:mod:`mpcwalk.sim.sway`), cached.

    The robot stands :data:`~mpcwalk.sim.sway.IDENTIFICATION_TIME` in this loop with its CoM
    corrections and step adjustment off, the identification multisine added to its command.
    """
    params = robot_walking_parameters(None, robot)
    sim = SimulationParameters(timestep=timestep, friction=friction, settle_time=IDENTIFICATION_TIME,
                               contact_time_constant=contact_time_constant)
    control = ControlParameters(com_integral_time=0.0, com_drift_time=0.0, step_adjustment=False)
    result = simulate(standing_plan(params), robot=robot, generator="preview", sim=sim, control=control,
                      command_excitation=multisine())
    return sway_models(result, params.sampling_period)
