"""Footsteps along arcs: the seed's ``arc`` and ``arccentered`` commands (section 1.3.2).

Both split the arc as the seed's equation 1.1 does: with ``R`` the radius and ``StepMax`` the
largest step along the arc, ``NbOfSteps = theta R / StepMax`` steps of ``theta_steps = StepMax / R``
each, then a last step of ``theta_last = theta - theta_steps * floor(NbOfSteps)``.

The ``Foot`` argument (``first_support`` here). The seed has two sentences about it: "Foot the
starting support foot (-1: Right, 1: Left)", and, for the footprint formula, "SF = -1 if the
support is the left foot, and SF = 1 if the support foot is the right foot". The reading taken is
jrl-walkgen's (the seed's C++ descendant): ``Foot`` is the first support foot of the arc's stack,
that is the FIRST FOOT PLACED by the arc (jrl-walkgen sets the first relative step to
``dy = Foot * feet spacing``, so ``Foot = -1`` puts the right foot down first, the robot standing
on its left foot). The seed's ``SF`` is only the sign of that foot's lateral offset in its
footprint formula, which is implemented here in closed form (feet on the ``R -+ spacing/2``
circles, headings tangent).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..errors import FootstepError
from ..geometry import rotation_2d
from ..params import FeasibilityLimits, WalkingParameters
from .footsteps import (
    DEFAULT_LIMITS,
    DEFAULT_PARAMETERS,
    LENGTH_TOLERANCE,
    Footstep,
    FootstepPlan,
    Side,
    absolute_plan,
    standing_feet,
)

#: Largest number of steps of one arc (the default :attr:`FeasibilityLimits.max_steps`).
MAX_ARC_STEPS = FeasibilityLimits().max_steps


def _arc_angles(angle: float, radius: float, max_arc_step: float) -> list[float]:
    """Signed arc angles [rad] of the successive robot frames (seed equation 1.1)."""
    total, theta_step = abs(angle), max_arc_step / radius
    if not total * radius / max_arc_step <= MAX_ARC_STEPS:
        raise FootstepError(None, f"an arc of {math.degrees(angle):.4g} deg at radius {radius:.4g} m needs "
                            f"more than {MAX_ARC_STEPS} steps of {max_arc_step:g} m")
    count = math.floor(total * radius / max_arc_step + LENGTH_TOLERANCE)
    angles = [k * theta_step for k in range(1, count + 1)]
    if total - count * theta_step > LENGTH_TOLERANCE:
        angles.append(total)
    elif angles:
        angles[-1] = total  # exact total turn despite rounding
    return [math.copysign(a, angle) for a in angles]


def _arc_frames(
    name: str,
    centre_in_robot: tuple[float, float],
    rotations: Sequence[float],
    facing: float,
    first_support: Side,
    params: WalkingParameters,
    plan: FootstepPlan | None,
    hint: str = "",
) -> tuple[Footstep, Footstep, tuple[Footstep, ...], list[Footstep]]:
    """Standing feet, supports so far, and the robot frames of an arc.

    ``first_support`` is the first foot the arc places, so the robot stands on the other foot
    (the plan's last support must be that other foot). The frames (as left Footsteps) are the
    start frame turned by ``rotations`` [rad] about the centre, with heading ``facing`` [rad] from
    the outward radius.
    """
    if not isinstance(first_support, Side):
        raise FootstepError(None, f"{name}: first_support must be a Side, not {first_support!r}")
    standing = first_support.other
    if plan is None:
        left, right = standing_feet(feet_spacing=params.feet_spacing)
        supports, origin, yaw = (left if standing is Side.LEFT else right,), np.zeros(2), 0.0
    else:
        last = plan.supports[-1]
        if last.side is not standing:
            raise FootstepError(
                len(plan.supports) - 1,
                f"{name} continues from the plan's last support, the {last.side.value} foot, so "
                f"the first foot it places (first_support, Foot) must be {last.side.other.name} "
                f"({last.side.other.sign:+d}), not {first_support.name}{hint}",
            )
        left, right, supports = plan.left_start, plan.right_start, plan.supports
        feet = plan.final_feet()
        origin, yaw = 0.5 * (feet[0].position + feet[1].position), last.yaw
    centre = origin + rotation_2d(yaw) @ np.asarray(centre_in_robot, dtype=float)
    radius = float(np.linalg.norm(origin - centre))
    polar = math.atan2(origin[1] - centre[1], origin[0] - centre[0])
    heading = yaw + math.remainder(polar + facing - yaw, 2 * math.pi)  # continuous yaw
    frames = []
    for rotation in rotations:
        x, y = centre + radius * np.array([math.cos(polar + rotation), math.sin(polar + rotation)])
        frames.append(Footstep(float(x), float(y), heading + rotation, Side.LEFT))
    return left, right, supports, frames


def _foot_in(frame: Footstep, side: Side, feet_spacing: float) -> Footstep:
    return frame.relative(0.0, side.sign * feet_spacing / 2, 0.0, side)


def arc(
    x: float,
    y: float,
    angle_deg: float,
    first_support: Side,
    params: WalkingParameters = DEFAULT_PARAMETERS,
    limits: FeasibilityLimits = DEFAULT_LIMITS,
    plan: FootstepPlan | None = None,
) -> FootstepPlan:
    r"""Walk tangent to an arc, the seed's ``:arc``.

    The centre ``c = (x, y)`` is given in the robot frame: the origin with heading 0 (feet at
    ``±feet_spacing/2``) without ``plan``, else the midpoint of the last two feet with the last
    support's heading. The arc is split as in the seed (equation 1.1), with ``StepMax =
    params.max_arc_step``:

    .. math::

        R = \sqrt{x^2 + y^2}, \quad n = \lfloor |\theta| R / \mathrm{StepMax} \rfloor, \quad
        \theta_s = \mathrm{StepMax} / R, \quad \theta_l = |\theta| - n \theta_s

    Robot frame ``k`` is the start frame turned about ``c`` by ``s \phi_k``, with ``\phi_k = k
    \theta_s`` for ``k <= n`` and a last ``\phi = \theta`` if ``\theta_l > 0``; ``s = +1``
    (counter-clockwise) when the centre is on the left (``y > 0``), ``-1`` on the right; a
    negative angle walks backwards. With ``\alpha_0`` the polar angle of the robot about ``c``,
    frame ``k`` and the foot of side ``\sigma`` (``+1`` left, ``-1`` right) are

    .. math::

        p_k = c + R \begin{bmatrix} \cos(\alpha_0 + s\phi_k) \\ \sin(\alpha_0 + s\phi_k)
        \end{bmatrix}, \quad \psi_k = \alpha_0 + s\phi_k + s\frac{\pi}{2}, \quad
        f_k = p_k + \sigma \frac{\Delta}{2} \begin{bmatrix} -\sin\psi_k \\ \cos\psi_k
        \end{bmatrix}

    (``\Delta`` = ``feet_spacing``): the foot on the centre's side lies on the circle ``R -
    \Delta/2``, the other on ``R + \Delta/2``, both heading along the tangent. For ``x = 0``,
    ``y = sR`` this reads ``f_k = (r \sin\phi_k,\ s(R - r\cos\phi_k))``, ``\psi_k = s\phi_k``,
    with ``r = R - s\sigma\Delta/2`` (the seed's printed formula garbles it). Landing ``k`` is
    the foot of alternating side, ``first_support`` first (the robot starts on the other foot;
    see the module docstring for this reading of the seed's ``Foot``). For ``x !=
    0`` the start heading is not tangent and the first landing turns onto the tangent. The last
    two feet end ``\theta_s`` apart: finish with :func:`last_support`.

    Args:
        x: Centre abscissa in the robot frame [m].
        y: Centre ordinate in the robot frame [m], nonzero.
        angle_deg: Arc angle in degrees, negative to walk backwards.
        first_support: The first foot placed (the seed's ``Foot``: ``Side.RIGHT`` for -1); the
            robot stands on the other one, which with ``plan`` must be its last support.
        params: Walking parameters (``max_arc_step``, ``feet_spacing``, foot size).
        limits: Step limits.
        plan: Plan to continue, or None.

    Raises:
        FootstepError: If the centre is on the heading line or within half the feet spacing,
            ``first_support`` does not match ``plan``, or a step is infeasible.
    """
    radius = math.hypot(x, y)
    if y == 0.0:
        raise FootstepError(None, f"arc: the centre ({x:g}, 0) m is on the robot's heading line; "
                            "put it on the left (y > 0) or the right (y < 0)")
    if radius <= params.feet_spacing / 2:
        raise FootstepError(None, f"arc: radius {radius:.4g} m must exceed half the feet spacing "
                            f"({params.feet_spacing / 2:g} m)")
    turn = 1.0 if y > 0.0 else -1.0
    angles = _arc_angles(math.radians(angle_deg), radius, params.max_arc_step)
    rotations = [turn * phi for phi in angles]
    left, right, supports, frames = _arc_frames(
        "arc", (x, y), rotations, turn * math.pi / 2, first_support, params, plan
    )
    sides = [first_support if k % 2 == 0 else first_support.other for k in range(len(frames))]
    landings = [_foot_in(f, s, params.feet_spacing) for f, s in zip(frames, sides, strict=True)]
    return absolute_plan(left, right, supports + tuple(landings), params, limits)


def arc_centered(
    x: float,
    y: float,
    angle_deg: float,
    first_support: Side,
    params: WalkingParameters = DEFAULT_PARAMETERS,
    limits: FeasibilityLimits = DEFAULT_LIMITS,
    plan: FootstepPlan | None = None,
) -> FootstepPlan:
    r"""Face the centre of an arc and step sideways along it, the seed's ``:arccentered``.

    Same robot frame and split ``n, \theta_s, \theta_l`` as :func:`arc`, but the robot turns
    about ``c`` by ``+\phi_k`` (counter-clockwise for a positive angle, which moves it to its
    right) with its heading pointing at the centre:

    .. math::

        p_k = c + R \begin{bmatrix} \cos(\alpha_0 + \phi_k) \\ \sin(\alpha_0 + \phi_k)
        \end{bmatrix}, \quad \psi_k = \alpha_0 + \phi_k + \pi

    The feet sit at ``±\Delta/2`` along the tangent, at ``\sqrt{R^2 + \Delta^2/4}`` from ``c``.
    Each increment is two landings: the leading foot (on the side of travel: right for a positive
    angle, left for a negative one) then the trailing foot beside it, so the feet never cross and
    end side by side. ``first_support`` is the first foot placed (the reading of the seed's
    ``Foot`` in the module docstring), so it must be the leading foot, and the robot stands on
    the trailing foot (with ``plan``, its last support).

    Args:
        x: Centre abscissa in the robot frame [m].
        y: Centre ordinate in the robot frame [m].
        angle_deg: Arc angle in degrees (positive: counter-clockwise seen from above).
        first_support: The first foot placed, the leading foot (``Side.RIGHT``, the seed's -1,
            for a positive angle).
        params: Walking parameters.
        limits: Step limits.
        plan: Plan to continue, or None.

    Raises:
        FootstepError: If the centre is at the robot, ``first_support`` is the trailing foot or
            does not match ``plan``, or a step is infeasible.
    """
    radius = math.hypot(x, y)
    if radius <= 0.0:
        raise FootstepError(None, "arc_centered: the centre must not be at the robot (R > 0)")
    angle = math.radians(angle_deg)
    rotations = _arc_angles(angle, radius, params.max_arc_step)
    lead = Side.RIGHT if angle > 0.0 else Side.LEFT
    if rotations and isinstance(first_support, Side) and first_support is not lead:
        raise FootstepError(
            None if plan is None else len(plan.supports) - 1,
            f"arc_centered with angle_deg={angle_deg:g} moves the robot to its {lead.value}, so "
            f"the {lead.value} foot leads and steps first: first_support (Foot) must be "
            f"{lead.name} ({lead.sign:+d}), not the {first_support.value} (trailing) foot",
        )
    left, right, supports, frames = _arc_frames(
        "arc_centered", (x, y), rotations, math.pi, first_support, params, plan,
        hint=" (put the trailing foot down first, e.g. with last_support)",
    )
    landings = [_foot_in(f, s, params.feet_spacing) for f in frames for s in (lead, lead.other)]
    return absolute_plan(left, right, supports + tuple(landings), params, limits)
