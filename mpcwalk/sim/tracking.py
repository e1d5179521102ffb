"""Whole-body tracking in the loop: placo's IK one control cycle at a time, and the feedforward.

:class:`WholeBodyTracker` runs the IK of :class:`~mpcwalk.body.wholebody.WholeBodyGenerator`
(the same placo robot, half-sitting start and task weights: feet hard, CoM, trunk and waist
orientation, half-sitting posture, angular momentum) but one cycle at a time, on targets the
controller chooses as it goes: the corrected CoM and the planned feet. Its configurations are
commands; the simulated robot's state is never written into the IK.

:func:`inverse_dynamics_feedforward` gives the joint torques of a commanded motion by
pinocchio's RNEA, the contact wrenches being those that balance the floating base:

.. math::

    \\tau = \\tau^{RNEA}_{j}(q, v, a) - \\sum_i J_{i,j}^T w_i, \\qquad
    \\sum_i J_{i,b}^T w_i = \\tau^{RNEA}_{b}(q, v, a),

where :math:`J_i` is the sole ``i``'s Jacobian (``LOCAL_WORLD_ALIGNED``), :math:`b` the six base
rows and :math:`j` the joints. In single support the stance sole takes the whole wrench; in double
support the wrenches are the minimum of :math:`\\sum_i \\|w_i\\|^2 / \\alpha_i` under the
balance equation, :math:`\\alpha_i` the share of the weight on foot ``i`` (from where the planned
ZMP lies between the soles).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .. import optional as _optional
from ..body.robots import ROOT_JOINT
from ..body.wholebody import WholeBodyGenerator

SIDES = ("left", "right")


def _pose(row: np.ndarray) -> np.ndarray:
    """4x4 transform of a ``x, y, z, roll, pitch, yaw`` row (``R = Rz Ry Rx``)."""
    pin = _optional.pinocchio()
    transform = np.eye(4)
    transform[:3, :3] = pin.rpy.rpyToMatrix(*row[3:6])
    transform[:3, 3] = row[:3]
    return transform


def _heading(yaw_a: float, yaw_b: float) -> np.ndarray:
    yaw = math.atan2(math.sin(yaw_a) + math.sin(yaw_b), math.cos(yaw_a) + math.cos(yaw_b))
    return _optional.pinocchio().rpy.rpyToMatrix(0.0, 0.0, yaw)


class WholeBodyTracker:
    """placo IK stepped once per control cycle.

    Args:
        generator: The whole-body generator (robot, weights, half-sitting).
        feet: Object with ``left_foot`` and ``right_foot`` ``(K, 6)`` pose arrays (a reference).
        period: Control period [s].
    """

    def __init__(self, generator: WholeBodyGenerator, feet: Any, period: float):
        placo = _optional.placo()
        self.generator = generator
        self.feet = feet
        p = generator.params
        robot = self.robot = generator.robot
        robot.state.q = generator.start_configuration(feet)
        robot.state.qd = np.zeros(generator.model.nv)
        robot.update_kinematics()
        solver = self.solver = placo.KinematicsSolver(robot)
        solver.dt = period
        solver.enable_joint_limits(p.joint_limits)
        solver.enable_velocity_limits(p.velocity_limits)
        frames = generator.frames
        self.foot_tasks = [solver.add_frame_task(frames[f"{s}_foot"], np.eye(4)) for s in SIDES]
        for side, task in zip(SIDES, self.foot_tasks, strict=True):
            task.configure(f"{side}_foot", "hard", 1.0, 1.0)
        self.com_task = solver.add_com_task(np.zeros(3))
        self.com_task.configure("com", "hard" if p.com_hard else "soft", p.com_weight)
        self.orientation_tasks = []
        for frame, weight in ((frames["trunk"], p.trunk_orientation_weight),
                              (ROOT_JOINT, p.waist_orientation_weight)):
            task = solver.add_orientation_task(frame, np.eye(3))
            task.configure(frame, "soft", weight)
            self.orientation_tasks.append(task)
        posture = solver.add_joints_task()
        half_sitting = generator.half_sitting()
        posture.set_joints({n: float(half_sitting[7 + i]) for i, n in enumerate(generator.joint_names)})
        posture.configure("posture", "soft", p.posture_weight)
        self.started = False

    def _set_targets(self, k: int, com_target: np.ndarray) -> None:
        last = len(self.feet.left_foot) - 1
        left, right = self.feet.left_foot[min(k, last)], self.feet.right_foot[min(k, last)]
        self.foot_tasks[0].T_world_frame = _pose(left)
        self.foot_tasks[1].T_world_frame = _pose(right)
        self.com_task.target_world = np.asarray(com_target, dtype=float)
        heading = _heading(left[5], right[5])
        for task in self.orientation_tasks:
            task.R_world_frame = heading

    def _iterate(self, count: int) -> None:
        for _ in range(count):
            self.solver.solve(True)
            self.robot.update_kinematics()

    def start(self, com_target: np.ndarray) -> np.ndarray:
        """Bring half-sitting onto the walk's first sample; returns the configuration."""
        p = self.generator.params
        self._set_targets(0, com_target)
        self._iterate(p.initial_iterations)
        if any(p.momentum_selection[3:]) and p.momentum_weight > 0.0:
            momentum = self.solver.add_centroidal_momentum_task(np.zeros(3))
            momentum.mask.set_axises("".join(a for a, s in zip("xyz", p.momentum_selection[3:],
                                                                strict=True) if s))
            momentum.configure("angular_momentum", "soft", p.momentum_weight)
        self.started = True
        return np.array(self.robot.state.q)

    def step(self, k: int, com_target: np.ndarray) -> np.ndarray:
        """The configuration reaching the feet of sample ``k`` and ``com_target`` [m]."""
        self._set_targets(k, com_target)
        self._iterate(self.generator.params.iterations_per_sample)
        return np.array(self.robot.state.q)


class InverseDynamics:
    """Joint torques of a commanded motion (module docstring), on the planner's pinocchio model.

    Args:
        model: Pinocchio model with free-flyer root (:func:`mpcwalk.body.robots.load_model`).
        foot_frames: Names of the left and right sole frames.
    """

    def __init__(self, model: Any, foot_frames: tuple[str, str]):
        self.pin = _optional.pinocchio()
        self.model = model
        self.data = model.createData()
        self.frames = [model.getFrameId(name) for name in foot_frames]

    def __call__(self, q: np.ndarray, v: np.ndarray, a: np.ndarray,
                 shares: tuple[float, float]) -> np.ndarray:
        """``(nv - 6,)`` joint torques [N m].

        Args:
            q: Configuration (pinocchio layout).
            v: Velocity.
            a: Acceleration.
            shares: Weight shares ``(alpha_left, alpha_right)``; 0 for a foot in the air.
        """
        pin, model, data = self.pin, self.model, self.data
        tau = pin.rnea(model, data, q, v, a)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        frame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        jacobians = [pin.getFrameJacobian(model, data, f, frame) for f in self.frames]
        active = [i for i in range(2) if shares[i] > 1e-6]
        if not active:
            return tau[6:]
        if len(active) == 1:
            j = jacobians[active[0]]
            wrench = np.linalg.solve(j[:, :6].T, tau[:6])
            return tau[6:] - j[:, 6:].T @ wrench
        base = np.hstack([jacobians[0][:, :6].T, jacobians[1][:, :6].T])  # (6, 12)
        weights = np.repeat([max(shares[0], 1e-3), max(shares[1], 1e-3)], 6)
        scaled = base * weights
        wrenches = weights * (base.T @ np.linalg.solve(scaled @ base.T, tau[:6]))
        return tau[6:] - jacobians[0][:, 6:].T @ wrenches[:6] - jacobians[1][:, 6:].T @ wrenches[6:]


def weight_shares(support: str, zmp: np.ndarray, left: np.ndarray, right: np.ndarray) -> tuple[float, float]:
    """Share of the weight on each foot ``(left, right)``.

    In single support the stance foot takes it all; in double support the shares follow where the
    ZMP lies on the segment from the right sole to the left one.
    """
    if support == "left":
        return 1.0, 0.0
    if support == "right":
        return 0.0, 1.0
    axis = left[:2] - right[:2]
    share = float(np.clip((zmp - right[:2]) @ axis / max(axis @ axis, 1e-12), 0.0, 1.0))
    return share, 1.0 - share
