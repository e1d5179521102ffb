r"""Can the legs make the walk? A kinematic check of the whole walk, run before the whole-body IK.

A walk the legs cannot make (steps too long, a CoM too high, a swing foot lifted higher than an
ankle or knee joint allows) makes the whole-body IK stretch a knee to its singularity or drive a
joint onto its limit: the joints jump and the multibody ZMP spikes. This check finds it first,
from the walk alone and the robot's model, and raises :class:`LegReachError`.

**Where the waist is.** The whole-body IK holds the CoM on its target :math:`c(k)` (a hard task)
and keeps the waist upright, heading along the mean of the feet yaws :math:`\psi(k)`. The waist
is predicted as the half-sitting waist carried rigidly with the CoM:

.. math::

    p_{waist}(k) = c(k) + R_z(\psi(k))\, (p^{hs}_{waist} - c^{hs}), \qquad
    R_{waist}(k) = R_z(\psi(k)).

**Each leg alone.** With the waist there and the other joints at half-sitting, the six joints
of each leg are solved for the sole target (damped Gauss-Newton on pinocchio's frame Jacobian
restricted to the leg's columns, warm-started from the previous sample, every
:data:`CHECK_STRIDE`-th sample and at the last one). The walk passes when every solution
reaches its sole pose (to :data:`POSE_TOLERANCE`) and keeps every leg joint within its URDF
limits, less :data:`LIMIT_MARGIN`. The joint limits are not imposed on the solution: a target
that needs a joint past its limit is reported, with the joint and the angle.

The prediction ignores what the whole-body IK may add (arm and waist motion moves the waist by
a few millimetres). Measured on the default walk: G1 with HRP-2's 0.12 m step height needs its
left ankle pitch 0.009 rad past its limit at t = 4.28 s (the whole-body IK reaches that limit at
4.27 s and the multibody ZMP error jumps to 28 cm); with its own 0.05 m step height every leg
joint keeps 0.11 rad from its limits. The check takes about 0.1 s for a 7 s walk.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import optional as _optional
from ..errors import MpcwalkError
from ..trajectory import WalkTrajectory
from .robots import RobotDescription, half_sitting_configuration

#: Samples between two checked samples (the last sample is always checked).
CHECK_STRIDE = 4

#: Largest sole pose error [m or rad] of a leg solution that counts as reached.
POSE_TOLERANCE = 1e-4

#: Distance [rad] a leg joint must keep from its limits.
LIMIT_MARGIN = 0.0

#: Gauss-Newton iterations per checked sample (first sample: ten times more).
ITERATIONS = 12


class LegReachError(MpcwalkError, ValueError):
    """A sample of the walk asks a leg for a pose it cannot take.

    Attributes:
        robot: Robot name.
        side: ``"left"`` or ``"right"``.
        sample: Index of the offending sample.
        time: Its time [s].
        reason: What the leg cannot do.
    """

    def __init__(self, robot: str, side: str, sample: int, time: float, reason: str, hint: str):
        self.robot, self.side, self.sample, self.time, self.reason = robot, side, sample, time, reason
        super().__init__(f"{robot}: the {side} leg cannot make the walk at t = {time:.3f} s "
                         f"(sample {sample}): {reason}; {hint} (checked before the whole-body IK)")


def _predicted_waists(trajectory: WalkTrajectory, waist_from_com: np.ndarray,
                      com: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(K, 3)`` waist positions and ``(K,)`` headings of the module docstring."""
    left, right = trajectory.left_foot[:, 5], trajectory.right_foot[:, 5]
    heading = np.arctan2(np.sin(left) + np.sin(right), np.cos(left) + np.cos(right))
    c, s = np.cos(heading), np.sin(heading)
    offset = np.column_stack([c * waist_from_com[0] - s * waist_from_com[1],
                              s * waist_from_com[0] + c * waist_from_com[1],
                              np.full_like(heading, waist_from_com[2])])
    return com + offset, heading


def check_leg_kinematics(description: RobotDescription, model: Any, trajectory: WalkTrajectory,
                         com: np.ndarray | None = None) -> dict[str, float]:
    """Check that each leg can take every sole pose of the walk (module docstring).

    Args:
        description: Robot description (leg joints, sole frames).
        model: Its pinocchio model (:func:`mpcwalk.body.robots.load_model`).
        trajectory: The walk (CoM and feet).
        com: ``(K, 3)`` CoM targets [m] to use instead of ``trajectory.com_position``.

    Returns:
        ``{side: smallest distance [rad] of a leg joint to its limits}`` when the walk passes.

    Raises:
        LegReachError: For the first sample a leg cannot make, naming the leg, the time and the
            joint past its limit (or the distance left to the sole target).
    """
    pin = _optional.pinocchio()
    data = model.createData()
    q_half = half_sitting_configuration(description, model)
    waist_hs = pin.XYZQUATToSE3(q_half[:7])  # level, heading 0
    com_hs = pin.centerOfMass(model, data, q_half)
    com = trajectory.com_position if com is None else np.asarray(com, dtype=float)
    waists, headings = _predicted_waists(trajectory, waist_hs.translation - com_hs, com)
    count = trajectory.sample_count
    samples = sorted(set(range(0, count, CHECK_STRIDE)) | {count - 1})
    params = trajectory.params
    hint = (f"lower --step-height (now {params.step_height:.3f} m) or --com-height (now "
            f"{params.com_height:.3f} m), or take shorter steps")
    margins = {}
    for side, poses in (("left", trajectory.left_foot), ("right", trajectory.right_foot)):
        joints = [model.joints[model.getJointId(name)] for name in description.leg_joints(side)]
        iq = np.array([j.idx_q for j in joints])
        iv = np.array([j.idx_v for j in joints])
        lower = model.lowerPositionLimit[iq] + LIMIT_MARGIN
        upper = model.upperPositionLimit[iq] - LIMIT_MARGIN
        frame = model.getFrameId(description.foot_frame(side))
        q = q_half.copy()
        margin = np.inf
        for index, k in enumerate(samples):
            turn = pin.rpy.rpyToMatrix(0.0, 0.0, headings[k])
            q[:7] = pin.SE3ToXYZQUAT(pin.SE3(turn @ waist_hs.rotation, waists[k]))
            target = pin.SE3(pin.rpy.rpyToMatrix(*poses[k, 3:6]), poses[k, :3])
            error = _solve_leg(pin, model, data, q, iq, iv, frame, target,
                               ITERATIONS * (10 if index == 0 else 1))
            angles = q[iq]
            if error > POSE_TOLERANCE:
                raise LegReachError(description.name, side, k, float(trajectory.time[k]),
                                    f"its sole stays {error * 1e3:.1f} mm from the target (out "
                                    "of reach: the leg would have to stretch further)", hint)
            past = np.maximum(lower - angles, angles - upper)
            worst = int(np.argmax(past))
            if past[worst] > 0.0:
                name = description.leg_joints(side)[worst]
                raise LegReachError(
                    description.name, side, k, float(trajectory.time[k]),
                    f"{name} would need {angles[worst]:.3f} rad, {past[worst]:.3f} rad past its "
                    f"limits [{lower[worst]:.3f}, {upper[worst]:.3f}] rad", hint)
            margin = min(margin, float(-past.max()))
        margins[side] = margin
    return margins


def _solve_leg(pin: Any, model: Any, data: Any, q: np.ndarray, iq: np.ndarray, iv: np.ndarray,
               frame: int, target: Any, iterations: int) -> float:
    """Damped Gauss-Newton on the leg joints only (``q`` updated in place); final pose error."""
    error = np.inf
    for _ in range(iterations):
        pin.forwardKinematics(model, data, q)
        current = pin.updateFramePlacement(model, data, frame)
        residual = pin.log6(current.inverse() * target).vector
        error = float(np.linalg.norm(residual))
        if error < 1e-9:
            break
        jacobian = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL)[:, iv]
        step = np.linalg.solve(jacobian.T @ jacobian + 1e-8 * np.eye(len(iv)), jacobian.T @ residual)
        q[iq] += step
    return error
