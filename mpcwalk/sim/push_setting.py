"""Where and when the study pushes: the push time, direction and support polygon of each case.

The study walks a short straight walk (:func:`study_steps`) and pushes during one steady-state
step, the single support number ``support_index`` (0-based) and the double support just before
it. Push times (the push starts then):

- ``single_start``: the first sample of the single support;
- ``single_middle``: its middle sample;
- ``double``: the middle sample of the double support before it.

Directions are taken in the frame of the stance foot of that single support: ``forward`` along
its heading, ``lateral`` towards its outer side (``+y`` of the foot for a left stance, ``-y`` for
a right one), the side where a fixed stance has the most room.

The capture-point limit uses the planned CoM (preview control on the cart-table model) at the push
time and the support polygon of that sample: the same figure for every generator.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..com.pipeline import generate, plan_from_steps
from ..errors import ParameterError
from ..geometry import rotation_2d
from ..params import WalkingParameters
from ..steps.reference import ZmpReference, zmp_reference
from ..steps.schedule import PhaseKind
from .capture import capture_point_limit, lipm_omega

#: A straight walk of three 0.2 m steps after a first half step, first support left, feet brought
#: together at the end (``dx dy dtheta_deg`` triples [m m deg]), for feet 0.19 m apart.
STUDY_STEPS = "0 0.095 0  0.2 -0.19 0  0.2 0.19 0  0.2 -0.19 0  0 0.19 0"


def study_steps(feet_spacing: float = 0.19) -> str:
    """:data:`STUDY_STEPS` for feet ``feet_spacing`` [m] apart (the lateral values scaled)."""
    s, half = f"{feet_spacing:.6g}", f"{feet_spacing / 2:.6g}"
    return f"0 {half} 0  0.2 -{s} 0  0.2 {s} 0  0.2 -{s} 0  0 {s} 0"

#: Push times within the pushed step.
PHASES = ("single_start", "single_middle", "double")

#: Push directions in the stance foot's frame.
DIRECTIONS = ("forward", "lateral")


@dataclass(frozen=True)
class PushSetting:
    """One push case on the planned walk.

    Attributes:
        phase: One of :data:`PHASES`.
        direction_name: One of :data:`DIRECTIONS`.
        sample: Index of the sample at which the push starts.
        time: Push start time [s].
        direction: ``(2,)`` unit push direction, world frame.
        stance: ``'left'``/``'right'`` (single support) or ``'double'`` at the push time.
        polygon: ``(M, 2)`` support polygon at the push time [m], world frame.
        com_position: ``(2,)`` planned CoM ground projection at the push time [m].
        com_velocity: ``(2,)`` planned CoM velocity [m/s].
        omega: LIPM natural frequency ``sqrt(g / z_c)`` [1/s].
    """

    phase: str
    direction_name: str
    sample: int
    time: float
    direction: np.ndarray
    stance: str
    polygon: np.ndarray
    com_position: np.ndarray
    com_velocity: np.ndarray
    omega: float

    def limits(self, mass: float) -> dict[str, float]:
        """Capture-point limits [N s] and edge distances [m], from the CoM and from the capture point."""
        limit, distance = capture_point_limit(mass, self.omega, self.com_position, self.direction,
                                              self.polygon)
        limit_dcm, distance_dcm = capture_point_limit(mass, self.omega, self.com_position, self.direction,
                                                      self.polygon, self.com_velocity)
        return {"edge_distance": distance, "capture_point_limit": limit,
                "edge_distance_dcm": distance_dcm, "capture_point_limit_dcm": limit_dcm}


def planned_walk(steps: str, params: WalkingParameters):
    """``(reference, trajectory)`` of the walk: the ZMP reference and preview control's CoM."""
    reference = zmp_reference(plan_from_steps(steps, params), params)
    return reference, generate(reference, params, "preview")


def push_setting(reference: ZmpReference, com_trajectory, phase: str, direction: str,
                 support_index: int = 2) -> PushSetting:
    """The push case ``phase`` x ``direction`` on a planned walk.

    Args:
        reference: The walk's ZMP reference (its schedule gives the phases).
        com_trajectory: A :class:`~mpcwalk.trajectory.WalkTrajectory` of the planned CoM.
        phase: One of :data:`PHASES`.
        direction: One of :data:`DIRECTIONS`.
        support_index: Which single support (0-based) is pushed; it must be preceded by a double
            support.

    Raises:
        ParameterError: For an unknown phase or direction, or a walk without that single support.
    """
    if phase not in PHASES:
        raise ParameterError("phase", phase, f"one of {', '.join(PHASES)}")
    if direction not in DIRECTIONS:
        raise ParameterError("direction", direction, f"one of {', '.join(DIRECTIONS)}")
    phases = reference.schedule.phases
    singles = [i for i, p in enumerate(phases) if p.kind is PhaseKind.SINGLE]
    if not 0 <= support_index < len(singles):
        raise ParameterError("support_index", support_index,
                             f"0 <= support_index < {len(singles)} (the walk's single supports)")
    single = phases[singles[support_index]]
    double = phases[singles[support_index] - 1]
    if phase == "single_start":
        sample = single.start_sample
    elif phase == "single_middle":
        sample = single.start_sample + single.sample_count // 2
    else:
        sample = double.start_sample + double.sample_count // 2
    stance_foot = single.left_foot if single.support_side.value == "left" else single.right_foot
    local = np.array([1.0, 0.0]) if direction == "forward" else np.array([0.0, single.support_side.sign])
    params = reference.params
    return PushSetting(
        phase=phase, direction_name=direction, sample=int(sample), time=float(reference.time[sample]),
        direction=rotation_2d(stance_foot.yaw) @ local, stance=str(reference.support[sample]),
        polygon=np.array(reference.polygon(sample)),
        com_position=np.array(com_trajectory.com_position[sample, :2]),
        com_velocity=np.array(com_trajectory.com_velocity[sample, :2]),
        omega=lipm_omega(params.com_height, params.gravity))
