"""Whole-body motion of a walk: placo's kinematics with resolved momentum (seed 2.3.4, 2.6).

Every sampling period the joint configuration :math:`q` is moved by :math:`\\Delta q` solving

.. math::

    \\min_{\\Delta q} \\; w_c \\|S_P (J_c \\Delta q - (c^{ref} - c))\\|^2
    + w_L \\|S_L (A_L \\Delta q / T - L^{ref})\\|^2
    + w_t \\|e_{trunk}\\|^2 + w_u \\|e_{upper}\\|^2 + w_p \\|q_j + \\Delta q_j - q_j^{hs}\\|^2

subject to the hard foot tasks :math:`J_{F_i} \\Delta q = \\log(T_{F_i}^{-1} T_{F_i}^{ref})`, the
joint limits and :math:`|\\Delta q| \\le \\dot q_{max} T`. It is the seed's resolved momentum
control (equations 2.36-2.39, 2.51-2.53) written as a weighted least-squares problem:

- the linear momentum :math:`P = m \\dot c` with
  :math:`P^{ref} = m (K_p (c^{ref} - c) + \\dot c^{ref})` is the CoM task (:math:`K_p = 1/T`, the
  feed-forward being the next sample's target);
- the angular momentum about the CoM, :math:`L = A_L \\dot q` (the angular rows of the centroidal
  momentum matrix), has the reference :math:`L^{ref} = 0`, placo's ``CentroidalMomentumTask``;
- the selection matrix :math:`S = [S_P; S_L]` is :attr:`WholeBodyParameters.momentum_selection`.

The posture term pulls every actuated joint (never the floating base) toward half-sitting. placo
bounds :math:`|\\Delta q|` at each of the ``iterations_per_sample`` solves; the first does nearly
all the motion (on the seed's walk the per-sample velocities stay within the URDF limits). The
walk modes (seed table 3.1) and the arm swing are in :mod:`mpcwalk.body.arm_swing`.
"""

from __future__ import annotations

import functools
import math
import time
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import optional as _optional
from ..errors import MpcwalkError, ParameterError
from ..trajectory import WalkTrajectory
from .arm_swing import ArmSwing, UpperBodyTargets, com_height_offsets
from .placo_urdf import placo_urdf
from .reach import check_leg_kinematics
from .robots import ROOT_JOINT, RobotDescription, load_model
from .wholebody_params import WholeBodyParameters

SIDES = ("left", "right")






@dataclass(frozen=True)
class JointTrajectory:
    """Joint motion of a walk, one row per sampling period, with the IK's diagnostics.

    Attributes:
        time: ``(K,)`` sample times [s].
        q: ``(K, nq)`` configurations, pinocchio layout: base position [m], base quaternion
            ``x y z w``, then the joints of ``joint_names`` [rad].
        joint_names: Actuated joints in the order of ``q[:, 7:]``.
        robot: Robot name.
        sampling_period: Time between samples [s].
        com_target: ``(K, 3)`` CoM target given to the IK [m], world frame.
        foot_position_error: ``(K, 2)`` left, right sole position error [m] (solver's model).
        foot_orientation_error: ``(K, 2)`` left, right sole orientation error [rad].
        com_error: ``(K,)`` CoM position error [m].
        solve_time: ``(K,)`` wall time of each IK cycle [s].
    """

    time: np.ndarray
    q: np.ndarray
    joint_names: tuple[str, ...]
    robot: str
    sampling_period: float
    com_target: np.ndarray
    foot_position_error: np.ndarray
    foot_orientation_error: np.ndarray
    com_error: np.ndarray
    solve_time: np.ndarray = field(compare=False)

    @property
    def sample_count(self) -> int:
        """Number of samples ``K``."""
        return len(self.time)

    def joint(self, name: str) -> np.ndarray:
        """``(K,)`` angle of one joint [rad]."""
        if name not in self.joint_names:
            raise ParameterError("joint", name, "one of " + ", ".join(self.joint_names))
        return self.q[:, 7 + self.joint_names.index(name)]


@functools.cache
def _pin():
    """``pinocchio``, imported once (``_optional.pinocchio`` goes through importlib each call)."""
    return _optional.pinocchio()


def _pose(row: np.ndarray) -> np.ndarray:
    """4x4 transform of a ``x, y, z, roll, pitch, yaw`` row (``R = Rz Ry Rx``)."""
    transform = np.eye(4)
    transform[:3, :3] = _pin().rpy.rpyToMatrix(*row[3:6])
    transform[:3, 3] = row[:3]
    return transform


def _heading(yaw_a: float, yaw_b: float) -> np.ndarray:
    """Rotation about z by the mean of two yaws [rad]."""
    yaw = math.atan2(math.sin(yaw_a) + math.sin(yaw_b), math.cos(yaw_a) + math.cos(yaw_b))
    return _pin().rpy.rpyToMatrix(0.0, 0.0, yaw)


def _axes(selection: tuple[bool, ...]) -> str:
    return "".join(axis for axis, chosen in zip("xyz", selection, strict=True) if chosen)


class WholeBodyGenerator:
    """Joint trajectories following a walk, by placo's ``KinematicsSolver``.

    Args:
        description: Robot description (frames, half-sitting posture).
        params: Whole-body parameters.
    """

    def __init__(self, description: RobotDescription,
                 params: WholeBodyParameters | None = None):
        placo = _optional.placo()
        self.description = description
        self.params = params or WholeBodyParameters()
        self.model = load_model(description)
        self.robot = placo.RobotWrapper(str(description.urdf_path.parent),
                                        placo.Flags.ignore_collisions, self._urdf_text())
        names = tuple(self.robot.joint_names())
        expected = tuple(self.model.names)[2:]
        if names != expected or self.robot.model.nq != self.model.nq:
            raise MpcwalkError(f"placo's model of {description.name} has joints {names[:4]}... "
                               f"but pinocchio's has {expected[:4]}...: cannot share q")
        self.joint_names = names
        self.frames = {role: description.frames[role] for role in
                       ("left_foot", "right_foot", "trunk", "left_hand", "right_hand")}

    def _urdf_text(self) -> str:
        """URDF without meshes, with the sole frames of the TOML added if the URDF lacks them."""
        robot = ElementTree.fromstring(placo_urdf(self.description))
        links = {link.get("name") for link in robot.findall("link")}
        for side in SIDES:
            sole = self.description.foot_frame(side)
            if sole in links:
                continue
            ElementTree.SubElement(robot, "link", name=sole)
            joint = ElementTree.SubElement(robot, "joint", name=f"{sole}_joint", type="fixed")
            ElementTree.SubElement(joint, "parent", link=self.description.ankle_frame(side))
            ElementTree.SubElement(joint, "child", link=sole)
            offset = self.description.sole_offset(side)
            ElementTree.SubElement(joint, "origin", xyz=" ".join(map(repr, map(float, offset))))
        return ElementTree.tostring(robot, encoding="unicode")

    def half_sitting(self) -> np.ndarray:
        """Half-sitting configuration, soles centred on the world origin."""
        from .robots import half_sitting_configuration  # noqa: PLC0415

        return half_sitting_configuration(self.description, self.model)

    def standing_com_height(self) -> float:
        """Height [m] of the CoM above the soles in half-sitting (the cart-table ``z_c``)."""
        pin = _optional.pinocchio()
        return float(pin.centerOfMass(self.model, self.model.createData(), self.half_sitting())[2])

    def start_configuration(self, trajectory: WalkTrajectory) -> np.ndarray:
        """Half-sitting moved so its feet midpoint and heading are those of the walk's start."""
        pin = _optional.pinocchio()
        q = self.half_sitting()
        left, right = trajectory.left_foot[0], trajectory.right_foot[0]
        middle = pin.SE3(_heading(left[5], right[5]),
                         np.array([*(0.5 * (left[:2] + right[:2])), 0.0]))
        base = middle * pin.XYZQUATToSE3(q[:7])
        q[:7] = pin.SE3ToXYZQUAT(base)
        return q

    def _tasks(self, solver: Any, trajectory: WalkTrajectory) -> _WalkTasks:
        p, frames = self.params, self.frames
        tasks = _WalkTasks(trajectory, com_height_offsets(trajectory, p),
                           UpperBodyTargets.from_parameters(p, self.joint_names))
        tasks.feet = [solver.add_frame_task(frames[f"{s}_foot"], np.eye(4)) for s in SIDES]
        for side, task in zip(SIDES, tasks.feet, strict=True):
            task.configure(f"{side}_foot", "hard", 1.0, 1.0)
        if any(p.momentum_selection[:3]):
            tasks.com = solver.add_com_task(trajectory.com_position[0])
            tasks.com.mask.set_axises(_axes(p.momentum_selection[:3]))
            tasks.com.configure("com", "hard" if p.com_hard else "soft", p.com_weight)
        for frame, weight in ((frames["trunk"], p.trunk_orientation_weight),
                              (ROOT_JOINT, p.waist_orientation_weight)):
            tasks.orientations.append(solver.add_orientation_task(frame, np.eye(3)))
            tasks.orientations[-1].configure(frame, "soft", weight)
        posture = solver.add_joints_task()
        hs = self.half_sitting()
        posture.set_joints({n: float(hs[7 + i]) for i, n in enumerate(self.joint_names)})
        posture.configure("posture", "soft", p.posture_weight)
        if tasks.upper.active:
            tasks.upper_task = solver.add_joints_task()
            tasks.upper_task.configure("upper_body", "soft", p.upper_body_weight)
        return tasks

    def _add_walking_tasks(self, solver: Any) -> ArmSwing | None:
        """Tasks added once the robot stands at the walk's start: momentum and arm swing."""
        p = self.params
        if any(p.momentum_selection[3:]) and p.momentum_weight > 0.0:
            momentum = solver.add_centroidal_momentum_task(np.zeros(3))
            momentum.mask.set_axises(_axes(p.momentum_selection[3:]))
            momentum.configure("angular_momentum", "soft", p.momentum_weight)
        if p.arm_swing_gain == 0.0:
            return None
        swing = ArmSwing(p.arm_swing_gain, self.robot, ROOT_JOINT, self.description)
        swing.add_tasks(solver, p.arm_swing_weight)
        return swing

    def solve(self, trajectory: WalkTrajectory, progress: bool | str = False) -> JointTrajectory:
        """Joint trajectory tracking the feet and CoM of a walk.

        Args:
            trajectory: CoM and feet every sampling period (a CoM generator's output).
            progress: Show a progress bar (tqdm); a string is the bar's label (its stage).

        Returns:
            The joint trajectory and the IK's diagnostics.

        Raises:
            LegReachError: If a leg cannot make the walk (checked before the IK, unless
                ``params.check_legs`` is False).
            MpcwalkError: If placo's QP fails at some sample.
        """
        p, robot = self.params, self.robot
        period = trajectory.params.sampling_period
        robot.state.q = self.start_configuration(trajectory)
        robot.state.qd = np.zeros(self.model.nv)
        robot.update_kinematics()
        solver = _optional.placo().KinematicsSolver(robot)
        solver.dt = period
        solver.enable_joint_limits(p.joint_limits)
        solver.enable_velocity_limits(p.velocity_limits)
        tasks = self._tasks(solver, trajectory)
        if p.check_legs:  # before any solve: a walk the legs cannot make is refused, not spiked
            check_leg_kinematics(self.description, self.model, trajectory, tasks.com_target)

        def iterate(count: int, k: int) -> None:
            for _ in range(count):
                try:
                    solver.solve(True)
                except RuntimeError as error:
                    raise MpcwalkError(f"placo's QP failed at sample {k} "
                                       f"(t = {k * period:.3f} s): {error}") from error
                robot.update_kinematics()

        tasks.set_targets(0, robot.state.q)
        iterate(p.initial_iterations, 0)
        swing = self._add_walking_tasks(solver)
        count = trajectory.sample_count
        q, solve_time = np.empty((count, self.model.nq)), np.empty(count)
        # Errors are gathered per sample and reduced to norms after the loop.
        foot_offsets, foot_rotations = np.empty((count, 2, 3)), np.empty((count, 2, 3))
        com_reached = np.empty((count, 3))
        com_target = tasks.com_target
        log3 = _pin().log3
        foot_frames = [self.frames[f"{side}_foot"] for side in SIDES]
        get_frame, com_world = robot.get_T_world_frame, robot.com_world
        samples: Any = range(count)
        if progress:
            from tqdm import tqdm  # noqa: PLC0415

            label = progress if isinstance(progress, str) else f"whole-body IK ({self.description.name})"
            samples = tqdm(samples, desc=label, unit="sample")
        for k in samples:
            start = time.perf_counter()
            tasks.set_targets(k, robot.state.q)
            if swing is not None:
                swing.update(trajectory.left_foot[k], trajectory.right_foot[k])
            iterate(p.iterations_per_sample, k)
            solve_time[k] = time.perf_counter() - start
            q[k] = robot.state.q
            for index in range(2):
                reached = get_frame(foot_frames[index])
                target = tasks.feet[index].T_world_frame
                foot_offsets[k, index] = reached[:3, 3] - target[:3, 3]
                foot_rotations[k, index] = log3(target[:3, :3].T @ reached[:3, :3])
            com_reached[k] = com_world()
        foot_position = np.linalg.norm(foot_offsets, axis=2)
        foot_orientation = np.linalg.norm(foot_rotations, axis=2)
        com_error = np.linalg.norm(com_reached - com_target, axis=1)
        return JointTrajectory(
            time=np.asarray(trajectory.time, dtype=float).copy(), q=q,
            joint_names=self.joint_names, robot=self.description.name, sampling_period=period,
            com_target=com_target, foot_position_error=foot_position,
            foot_orientation_error=foot_orientation, com_error=com_error, solve_time=solve_time)


@dataclass
class _WalkTasks:
    """The solver's tasks of one walk and their targets at each sample."""

    trajectory: WalkTrajectory
    heights: np.ndarray
    upper: UpperBodyTargets
    feet: list[Any] = field(default_factory=list)
    com: Any = None
    orientations: list[Any] = field(default_factory=list)
    upper_task: Any = None

    @property
    def com_target(self) -> np.ndarray:
        """``(K, 3)`` CoM targets [m] (the walk's CoM plus the height offsets)."""
        return self.trajectory.com_position + np.outer(self.heights, [0.0, 0.0, 1.0])

    def set_targets(self, k: int, q: np.ndarray) -> None:
        """Targets of sample ``k`` (``q``: the current configuration, for the hooks)."""
        walk = self.trajectory
        self.feet[0].T_world_frame = _pose(walk.left_foot[k])
        self.feet[1].T_world_frame = _pose(walk.right_foot[k])
        if self.com is not None:
            self.com.target_world = walk.com_position[k] + [0.0, 0.0, self.heights[k]]
        heading = _heading(walk.left_foot[k, 5], walk.right_foot[k, 5])
        for task in self.orientations:
            task.R_world_frame = heading
        if self.upper_task is not None:
            self.upper_task.set_joints(self.upper.targets(walk.time[k], q))
