r"""Online step adjustment from the measured capture point (divergent component of motion).

On the linear inverted pendulum :math:`\ddot c = \omega^2 (c - p)`, the divergent component of
motion (the instantaneous capture point, Englsberger et al. 2011, "Bipedal walking control based
on Capture Point dynamics", IROS) :math:`\xi = c + \dot c / \omega` obeys
:math:`\dot \xi = \omega (\xi - p)`; with the ZMP held at :math:`z` for the remaining single
support time :math:`T`, it reaches

.. math::

    \xi_T = z + (\xi - z)\, e^{\omega T}

at touchdown (:func:`touchdown_dcm`). The landing is where the capture point must be caught: the
plan lands its foot at some offset from its own touchdown capture point, and the adjusted
landing keeps that offset from the predicted one: a capture point off the plan's by
:math:`\delta` (both under the same ZMP, which cancels) arrives off by :math:`\delta e^{\omega T}`
and the landing is moved by the part of it that the ankle cannot take by moving the ZMP inside
the stance sole (:func:`landing_move`; the capture points it can take form a tube around the
plan's, wide early in the swing and narrow at its end, that the sway of a nominal walk stays in).
This is the step adjustment of Khadiv et al. 2016
("Step timing adjustment: a step toward generating robust gaits", Humanoids) and Jeong et al.
2019 ("A robust walking controller based on online optimization of ankle, hip, and stepping
strategies", T-RO) with the step time fixed and the offset solved in closed form instead of by a
QP. The moved landing is clamped to the robot's kinematic step region relative to the stance foot
(:class:`~mpcwalk.com.velocity.params.KinematicRegion`, in the new foot's frame, whose lowest
lateral offset keeps the feet apart: no crossing) by the nearest point of that polygon
(:func:`clamp_landing`).

:class:`StepAdjuster` is what the closed loop (:mod:`mpcwalk.sim.loop`) calls every cycle: when the
measured capture point leaves a tube around the plan's, the landing of the coming swing
(and every later support, by the same displacement, so that the steps after it keep their
lengths) is moved, the ZMP reference and the support polygons are rebuilt from it, and the swing
foot is retargeted to the new landing over the remaining swing time, its position and velocity
continuous (:func:`retargeted_reference`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..com.velocity.params import KinematicRegion
from ..errors import ParameterError
from ..geometry import convex_hull, rotation_2d, signed_distance_inside
from ..steps.footsteps import Footstep, FootstepPlan
from ..steps.reference import ZmpReference, quintic, zmp_reference
from ..steps.schedule import PhaseKind
from .stabilizer import clamp_to_polygon


def touchdown_dcm(dcm: np.ndarray, zmp: np.ndarray, omega: float, remaining: float) -> np.ndarray:
    r"""Capture point ``remaining`` seconds on, ZMP held at ``zmp``: :math:`z + (\xi - z) e^{\omega T}`."""
    if not remaining >= 0.0:
        raise ParameterError("remaining", remaining, "a time >= 0 [s]")
    zmp = np.asarray(zmp, dtype=float)
    return zmp + (np.asarray(dcm, dtype=float) - zmp) * math.exp(omega * remaining)


def landing_move(deviation: np.ndarray, reach: np.ndarray, yaw: float, omega: float,
                 remaining: float) -> np.ndarray:
    r"""``(2,)`` move of the landing [m] for a capture point off the plan's by ``deviation`` :math:`\delta`.

    The ankle acts first (Jeong et al. 2019's ankle and stepping strategies): with the ZMP held
    at :math:`z_p + u` instead of the plan's :math:`z_p` until touchdown, the touchdown capture
    point is off the plan's by :math:`\delta e^{\omega T} - u (e^{\omega T} - 1)`; it is on it
    for :math:`u^* = \delta e^{\omega T} / (e^{\omega T} - 1)`. The ZMP offset is limited to the
    box ``reach`` (half sizes along the stance foot's axes, ``yaw`` its heading), so the ankle
    takes :math:`u = \mathrm{clip}(u^*)` and the step the rest,
    :math:`(u^* - u)(e^{\omega T} - 1)`: zero while :math:`u^*` is in the box, which is the tube
    of capture points the ankle brings back alone (wide early in the swing, narrow at its end).
    """
    deviation = np.asarray(deviation, dtype=float)
    growth = math.expm1(omega * remaining)
    if not growth > 0.0:
        return np.zeros(2)
    rotation = rotation_2d(yaw)
    wanted = rotation.T @ deviation * (growth + 1.0) / growth  # u* in the stance foot's frame
    taken = np.clip(wanted, -np.asarray(reach, dtype=float), np.asarray(reach, dtype=float))
    return rotation @ (wanted - taken) * growth


def clamp_landing(landing: Footstep, stance: Footstep, region: KinematicRegion,
                  planned: Footstep | None = None) -> Footstep:
    """``landing`` (itself if inside) or the nearest point of the step region of its side.

    The region is expressed, as in :meth:`~mpcwalk.steps.footsteps.Footstep.in_frame_of` and the
    velocity walk, in the frame of the new foot: the offset from the stance foot rotated by the
    landing's heading. A ``planned`` landing outside the region (the plan's own step) widens it
    to the convex hull of both, so that the plan's steps stay allowed.
    """
    rotation = rotation_2d(landing.yaw)
    local = rotation.T @ (landing.position - stance.position)
    polygon = region.vertices(landing.side)
    if planned is not None:
        extra = rotation.T @ (planned.position - stance.position)
        if signed_distance_inside(extra, polygon) < 0.0:
            polygon = convex_hull(np.vstack([polygon, extra]))
    nearest = clamp_to_polygon(local, polygon)
    if nearest is local:
        return landing
    x, y = stance.position + rotation @ nearest
    return replace(landing, x=float(x), y=float(y))


def shifted_plan(plan: FootstepPlan, index: int, displacement: np.ndarray) -> FootstepPlan:
    """The plan with ``supports[index:]`` moved by ``displacement`` ``(2,)`` [m] (``index >= 1``)."""
    if not 1 <= index < len(plan.supports):
        raise ParameterError("index", index, f"a landing, 1..{len(plan.supports) - 1}")
    dx, dy = (float(v) for v in displacement)
    supports = list(plan.supports)
    for i in range(index, len(supports)):
        supports[i] = replace(supports[i], x=supports[i].x + dx, y=supports[i].y + dy)
    return FootstepPlan(plan.left_start, plan.right_start, tuple(supports))


def retargeted_reference(reference: ZmpReference, plan: FootstepPlan, sample: int) -> ZmpReference:
    """The reference of ``plan`` from row ``sample`` on, ``reference``'s rows before it.

    If ``sample`` falls in a single support, the swing foot keeps the motion ``reference`` gave
    it, plus the landing's move blended in along the rest-to-rest quintic over the phase's
    remaining samples: its position and velocity stay continuous at ``sample`` and it lands on
    the new landing; height and pitch do not depend on the landing. ``plan`` must have as many
    supports as the reference's (same timing).
    """
    new = zmp_reference(plan, reference.params)
    if new.sample_count != reference.sample_count:
        raise ParameterError("plan", plan.step_count, f"{reference.schedule.plan.step_count} steps "
                             "(the timing of the reference)")
    zmp, left, right = new.zmp.copy(), new.left_foot.copy(), new.right_foot.copy()
    zmp[:sample], left[:sample], right[:sample] = (reference.zmp[:sample], reference.left_foot[:sample],
                                                   reference.right_foot[:sample])
    phase = new.schedule.phases[new.phase_index[sample]]
    if phase.kind is PhaseKind.SINGLE and sample > phase.start_sample:
        swing_left = phase.support_side.value == "right"
        feet, old = (left, reference.left_foot) if swing_left else (right, reference.right_foot)
        rows = np.arange(sample, phase.end_sample)
        s = quintic((rows - sample + 1.0) / len(rows))[:, None]
        move = np.array([phase.swing_target.x, phase.swing_target.y]) - old[phase.end_sample - 1, :2]
        feet[rows, :2] = old[rows, :2] + s * move
        dyaw = math.remainder(phase.swing_target.yaw - old[phase.end_sample - 1, 5], 2 * math.pi)
        feet[rows, 5] = old[rows, 5] + s[:, 0] * dyaw
    return ZmpReference(new.schedule, new.time, zmp, new.phase_index, left, right, new.first_sample)


@dataclass(frozen=True)
class StepAdjustment:
    """One move of the footsteps.

    Attributes:
        time: When it was decided [s].
        sample: Its control cycle.
        step_index: Index in the plan's supports of the landing moved (later ones moved with it).
        displacement: ``(dx, dy)`` of the landing [m], world frame.
        landing: ``(x, y)`` of the landing after the move [m], world frame.
    """

    time: float
    sample: int
    step_index: int
    displacement: tuple[float, float]
    landing: tuple[float, float]


class StepAdjuster:
    r"""The loop's footsteps, moved when the measured capture point leaves its tube (module docstring).

    At sample ``k``, with :math:`T` the time to the coming touchdown (of the single support under
    way, or of the one after the double support under way), :math:`D` how far the stance foot of
    that single support has been moved already and :math:`\xi^{plan}_k` the offline plan's capture
    point, the deviation is :math:`\delta = \xi_k - (\xi^{plan}_k + D)` (the LIPM is invariant by
    translation: moved footsteps carry the plan's capture point with them), and the landing
    wanted is the plan's landing, moved by :math:`D` and by :func:`landing_move`, clamped to the
    step region (:func:`clamp_landing`). The footsteps move when it is at least ``min_change``
    from the current landing.

    Args:
        reference: The walk's reference (its plan is the one adjusted).
        planned_dcm: ``(K, 2)`` the offline plan's capture point at every sample [m].
        omega: LIPM natural frequency [1/s].
        region: Kinematic step region of the robot.
        reach: ``(2,)`` half sizes of the box of ZMP offsets the ankle may take, along the
            stance foot's axes [m] (:func:`landing_move`).
        lock_time: No move when the coming touchdown is less than this away [s].
        min_change: Smallest landing move applied [m].
    """

    def __init__(self, reference: ZmpReference, planned_dcm: np.ndarray, omega: float,
                 region: KinematicRegion, reach: np.ndarray, lock_time: float, min_change: float = 0.01):
        self.reference, self.planned_dcm, self.omega, self.region = reference, planned_dcm, omega, region
        self.reach, self.lock_time, self.min_change = np.asarray(reach, dtype=float), lock_time, min_change
        self.original_reference, self.original = reference, reference.schedule.plan
        self.adjustments: list[StepAdjustment] = []

    def coming_swing(self, sample: int) -> tuple[int, int] | None:
        """``(phase index, landing index)`` of the single support under way or next, None past the last."""
        phases = self.reference.schedule.phases
        row = min(sample, self.reference.sample_count - 1)
        singles = 0
        for index, phase in enumerate(phases):
            if phase.kind is PhaseKind.SINGLE:
                if phase.end_sample > row:
                    return index, singles + 1
                singles += 1
        return None

    def update(self, sample: int, time: float, measured_dcm: np.ndarray) -> ZmpReference | None:
        """The new reference if the footsteps move at ``sample``, None otherwise."""
        coming = self.coming_swing(sample)
        if coming is None:
            return None
        phase_index, landing_index = coming
        phase = self.reference.schedule.phases[phase_index]
        params = self.reference.params
        remaining = (phase.end_sample - sample) * params.sampling_period
        if not self.lock_time <= remaining <= params.single_support_time + params.double_support_time + 1e-9:
            return None  # too late to move the foot, or before the double support that starts the step
        plan = self.reference.schedule.plan
        landing, stance = plan.supports[landing_index], plan.supports[landing_index - 1]
        moved_by = stance.position - self.original.supports[landing_index - 1].position
        original = self.original.supports[landing_index]
        planned_landing = replace(original, x=float(original.x + moved_by[0]),
                                  y=float(original.y + moved_by[1]))
        planned = self.planned_dcm[min(sample, len(self.planned_dcm) - 1)] + moved_by
        move = landing_move(np.asarray(measured_dcm) - planned, self.reach, stance.yaw, self.omega, remaining)
        wanted = planned_landing.position + move
        moved = replace(landing, x=float(wanted[0]), y=float(wanted[1]))
        if move.any():  # the planned landing is inside its own (widened) region: no clamp needed
            moved = clamp_landing(moved, stance, self.region, planned_landing)
        displacement = moved.position - landing.position
        if np.linalg.norm(displacement) < self.min_change:
            return None
        self.reference = retargeted_reference(self.reference, shifted_plan(plan, landing_index, displacement),
                                              sample)
        self.adjustments.append(StepAdjustment(float(time), int(sample), int(landing_index),
                                               (float(displacement[0]), float(displacement[1])),
                                               (float(moved.x), float(moved.y))))
        return self.reference
