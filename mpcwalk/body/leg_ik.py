r"""Closed-form inverse kinematics of a 6-DoF humanoid leg (seed section 2.1, Kajita's book).

The leg is, from the waist down, hip yaw (z), hip roll (x), hip pitch (y), knee (y), ankle pitch
(y), ankle roll (x). The three hip axes meet at the hip centre ``H`` (``hip_offset`` in the waist
frame), the two ankle axes at the ankle centre ``P``. As on HRP-2, the knee may sit a distance
``knee_offset`` = :math:`D` along the hip pitch axis from the hip centre (the leg plane is offset
sideways); the thigh :math:`A` and shank :math:`B` lie in that plane. With the hip rotation
:math:`R_1 = R_z(q_1) R_x(q_2) R_y(q_3)` relative to the waist:

.. math::

    K = H + R_1 (0, D, -A)^T, \qquad
    P = K + R_1 R_y(q_4) (0, 0, -B)^T, \qquad
    R_{ankle} = R_1 R_y(q_4) R_y(q_5) R_x(q_6).

**Solution.** Let :math:`r = R_{ankle}^T (H - P)` be the vector from the ankle to the hip in the
ankle frame. Pitch rotations leave the y component alone, so
:math:`r = R_x(-q_6)\,(w_x, -D, w_z)` where :math:`(w_x, w_z)` is the planar two-link vector.
Hence

.. math::

    w_z = \sqrt{r_y^2 + r_z^2 - D^2}, \quad w_x = r_x, \quad
    q_6 = \operatorname{atan2}(w_z, -D) - \operatorname{atan2}(r_z, r_y),

    C^2 = w_x^2 + w_z^2, \quad
    q_4 = \arccos\frac{C^2 - A^2 - B^2}{2AB}, \quad
    q_5 = \operatorname{atan2}(-w_x, w_z) - \operatorname{atan2}(A \sin q_4, A \cos q_4 + B),

    R_1 = R_{waist}^T R_{ankle}^{world} R_x(-q_6) R_y(-q_4 - q_5), \quad
    q_1 = \operatorname{atan2}(-R_{12}, R_{22}), \quad
    q_2 = \operatorname{atan2}(R_{32}, c_1 R_{22} - s_1 R_{12}), \quad
    q_3 = \operatorname{atan2}(-R_{31}, R_{33}).

With :math:`D = 0` this is Kajita's ``IK_leg``. Of the several solutions the one returned has
the knee bent forward (:math:`q_4 \ge 0`), the hip roll within :math:`(-\pi/2, \pi/2)` and the
hip above the ankle in the ankle frame (:math:`w_z > 0`), which covers every walking posture.

Poses are 4x4 homogeneous matrices (or anything with a ``homogeneous`` attribute, such as a
:class:`pinocchio.SE3`). Only numpy is needed, except by :func:`whole_legs_ik`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import MpcwalkError, ParameterError
from ..steps.footsteps import Side
from .leg_geometry import LegGeometry

if TYPE_CHECKING:  # pragma: no cover
    from .robots import RobotDescription

#: Distance [m] by which a target may exceed the leg length and still be treated as stretched.
REACH_TOLERANCE = 1e-9


class LegPoseUnreachable(MpcwalkError, ValueError):
    """The sole pose asked for cannot be reached by the leg.

    Attributes:
        side: Leg side (``"left"`` or ``"right"``), or None.
        distance: Hip-centre to ankle-centre distance in the leg plane that was asked for [m].
        limit: Largest (or smallest) distance the leg can reach [m].
        reason: What is wrong.
    """

    def __init__(self, distance: float, limit: float, reason: str, side: str | None = None):
        self.side = side
        self.distance = distance
        self.limit = limit
        self.reason = reason
        leg = f"{side} leg" if side else "leg"
        super().__init__(
            f"{leg}: {reason} (distance {distance:.6f} m, limit {limit:.6f} m)"
        )


def _matrix(pose: Any, name: str) -> np.ndarray:
    matrix = np.asarray(getattr(pose, "homogeneous", pose), dtype=float)
    if matrix.shape != (4, 4) or not np.all(np.isfinite(matrix)):
        raise ParameterError(name, pose, "must be a finite 4x4 homogeneous transform or an SE3")
    return matrix


def _rot_x(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rot_y(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def leg_inverse_kinematics(
    transform_waist_to_world: Any,
    transform_sole_to_world: Any,
    geometry: LegGeometry,
    side: Side | str | None = None,
) -> np.ndarray:
    """Joint angles of one leg that put its sole at a given pose (closed form).

    Args:
        transform_waist_to_world: Pose of the waist (floating base) in the world, 4x4 or SE3.
        transform_sole_to_world: Desired pose of the sole frame in the world, 4x4 or SE3. Give
            ``sole_offset_in_ankle = (0, 0, 0)`` in the geometry to target the ankle instead.
        geometry: Leg dimensions (the right leg is the mirror of the left one, see
            :meth:`LegGeometry.mirrored`).
        side: Only used in error messages.

    Returns:
        ``(6,)`` angles [rad]: hip yaw, hip roll, hip pitch, knee, ankle pitch, ankle roll.

    Raises:
        LegPoseUnreachable: If the hip-to-ankle distance exceeds ``thigh + shank`` (or is below
            ``|thigh - shank|``, or the lateral offset cannot be met).
    """
    side_name = Side(side).value if side is not None else None
    waist = _matrix(transform_waist_to_world, "transform_waist_to_world")
    sole = _matrix(transform_sole_to_world, "transform_sole_to_world")
    rotation_waist, position_waist = waist[:3, :3], waist[:3, 3]
    rotation_ankle, position_sole = sole[:3, :3], sole[:3, 3]
    a, b, d = geometry.thigh_length, geometry.shank_length, geometry.knee_offset

    hip_in_world = position_waist + rotation_waist @ np.asarray(geometry.hip_offset_in_waist)
    ankle_in_world = position_sole - rotation_ankle @ np.asarray(geometry.sole_offset_in_ankle)
    r = rotation_ankle.T @ (hip_in_world - ankle_in_world)  # ankle -> hip, ankle frame

    lateral_squared = r[1] ** 2 + r[2] ** 2 - d**2
    if lateral_squared < 0.0:
        raise LegPoseUnreachable(float(np.hypot(r[1], r[2])), abs(d),
                                 "hip closer to the ankle roll axis than the knee offset",
                                 side_name)
    w_x, w_z = r[0], np.sqrt(lateral_squared)
    ankle_roll = np.arctan2(w_z, -d) - np.arctan2(r[2], r[1])
    ankle_roll = (ankle_roll + np.pi) % (2.0 * np.pi) - np.pi

    distance = float(np.hypot(w_x, w_z))
    if distance > a + b + REACH_TOLERANCE:
        raise LegPoseUnreachable(distance, a + b, "sole too far from the hip: beyond thigh + "
                                 "shank", side_name)
    if distance < abs(a - b) - REACH_TOLERANCE:
        raise LegPoseUnreachable(distance, abs(a - b), "sole too close to the hip: below "
                                 "|thigh - shank|", side_name)
    cos_knee = np.clip((distance**2 - a**2 - b**2) / (2.0 * a * b), -1.0, 1.0)
    knee = np.arccos(cos_knee)
    ankle_pitch = np.arctan2(-w_x, w_z) - np.arctan2(a * np.sin(knee), a * np.cos(knee) + b)

    hip = rotation_waist.T @ rotation_ankle @ _rot_x(-ankle_roll) @ _rot_y(-knee - ankle_pitch)
    hip_yaw = np.arctan2(-hip[0, 1], hip[1, 1])
    c1, s1 = np.cos(hip_yaw), np.sin(hip_yaw)
    hip_roll = np.arctan2(hip[2, 1], c1 * hip[1, 1] - s1 * hip[0, 1])
    hip_pitch = np.arctan2(-hip[2, 0], hip[2, 2])
    return np.array([hip_yaw, hip_roll, hip_pitch, knee, ankle_pitch, ankle_roll])


def whole_legs_ik(
    model: Any,
    description: RobotDescription,
    base_pose: Any,
    left_sole_pose: Any,
    right_sole_pose: Any,
    q_upper: np.ndarray | Mapping[str, float] | None = None,
) -> np.ndarray:
    """Full configuration for a given base pose and two sole poses (analytic legs).

    The floating base is set to ``base_pose``; both legs are solved by
    :func:`leg_inverse_kinematics`; the other joints are taken from ``q_upper``. The result is
    meant to cross-check a numerical whole-body solver (placo) on the legs.

    Args:
        model: :class:`pinocchio.Model` of the robot with a free-flyer root joint
            (:func:`mpcwalk.body.robots.load_model`).
        description: Robot description; must have a ``[leg_geometry]`` table.
        base_pose: Pose of the floating base (waist) in the world, 4x4 or SE3.
        left_sole_pose: Desired pose of the left sole frame in the world, 4x4 or SE3.
        right_sole_pose: Desired pose of the right sole frame in the world, 4x4 or SE3.
        q_upper: Other joints: a full ``(nq,)`` configuration whose non-leg entries are copied,
            a mapping joint name -> angle [rad] over the half-sitting posture, or None for the
            half-sitting posture.

    Returns:
        ``(nq,)`` configuration (pinocchio layout: base position, base quaternion x y z w,
        joints).

    Raises:
        LegPoseUnreachable: If a sole pose is out of reach.
        ParameterError: If the robot has no leg geometry or ``q_upper`` is malformed.
    """
    import pinocchio as pin

    from .robots import half_sitting_configuration, joint_q_index

    base = _matrix(base_pose, "base_pose")
    if isinstance(q_upper, Mapping):
        q = half_sitting_configuration(description, model, posture=dict(q_upper))
    elif q_upper is None:
        q = half_sitting_configuration(description, model)
    else:
        q = np.array(q_upper, dtype=float)
        if q.shape != (model.nq,):
            raise ParameterError("q_upper", q_upper.shape, f"must have shape ({model.nq},)")
    q[:3] = base[:3, 3]
    q[3:7] = pin.Quaternion(base[:3, :3]).normalized().coeffs()
    for side, sole_pose in ((Side.LEFT, left_sole_pose), (Side.RIGHT, right_sole_pose)):
        angles = leg_inverse_kinematics(base, sole_pose, description.leg_geometry(side), side)
        for name, angle in zip(description.leg_joints(side), angles, strict=True):
            q[joint_q_index(model, name)] = angle
    return q
