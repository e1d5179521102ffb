"""Footsteps: the support-foot stack of the seed (section 1.3.2).

A walk is a :class:`FootstepPlan`: the two feet where the robot stands, then the successive
support feet. ``supports[0]`` is one of the standing feet (the first foot the ZMP moves to); each
following support is where the swing foot lands, alternating sides.

The relative commands of the seed are pure functions over immutable plans; each returns a new
plan, checked by :func:`check_feasibility`:

- :func:`stepseq` -- relative steps ``(dx, dy, dtheta_deg)``;
- :func:`mpcwalk.steps.arcs.arc` -- walking tangent to an arc;
- :func:`mpcwalk.steps.arcs.arc_centered` -- facing the centre of an arc and stepping sideways along it;
- :func:`last_support` -- bringing the feet side by side;
- :func:`absolute_plan` -- absolute footsteps from a planner.

Every :class:`~mpcwalk.errors.FootstepError` raised here has ``step_index`` equal to the index in
``plan.supports`` of the offending support (0 for the standing feet), or None for an argument
that names no step.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import FootstepError
from ..geometry import polygons_overlap, rotation_2d, sole_rectangle
from ..params import FeasibilityLimits, WalkingParameters
from .plausible import check_plausible


class Side(enum.Enum):
    """Which foot."""

    LEFT = "left"
    RIGHT = "right"

    @property
    def other(self) -> Side:
        """The opposite foot."""
        return Side.RIGHT if self is Side.LEFT else Side.LEFT

    @property
    def sign(self) -> int:
        """``+1`` for the left foot, ``-1`` for the right foot (its side along the y axis)."""
        return 1 if self is Side.LEFT else -1


@dataclass(frozen=True)
class Footstep:
    """Pose of a foot on the ground, world frame.

    Attributes:
        x: Sole centre abscissa [m].
        y: Sole centre ordinate [m].
        yaw: Heading [rad].
        side: Which foot.
    """

    x: float
    y: float
    yaw: float
    side: Side

    def __post_init__(self) -> None:
        if not all(math.isfinite(v) for v in (self.x, self.y, self.yaw)):
            raise FootstepError(None, f"footstep ({self.x}, {self.y}, {self.yaw}) must be finite")
        if not isinstance(self.side, Side):
            raise FootstepError(None, f"side must be a Side, not {self.side!r}")

    @property
    def position(self) -> np.ndarray:
        """``(2,)`` sole centre in the world frame [m]."""
        return np.array([self.x, self.y])

    def transform_foot_to_world(self) -> np.ndarray:
        """Homogeneous 3x3 planar transform from this foot's frame to the world frame."""
        transform = np.eye(3)
        transform[:2, :2] = rotation_2d(self.yaw)
        transform[:2, 2] = self.position
        return transform

    def relative(self, dx: float, dy: float, dyaw: float, side: Side) -> Footstep:
        """The next footstep of a ``stepseq`` triple ``(dx, dy, dyaw)`` [m, m, rad] from this foot.

        Its heading is this heading plus ``dyaw``, and ``(dx, dy)`` is expressed in the frame of
        the NEW foot (the seed's "v_i ... expressed in the reference frame of support foot k"; its
        descendant jrl-walkgen composes the rotation first, then the translation):
        ``p_new = p + R(yaw + dyaw) (dx, dy)``. :meth:`in_frame_of` is the inverse.
        """
        yaw = self.yaw + dyaw
        x, y = self.position + rotation_2d(yaw) @ np.array([dx, dy])
        return Footstep(float(x), float(y), yaw, side)

    def in_frame_of(self, reference: Footstep) -> tuple[float, float, float]:
        """This footstep as the triple ``(dx, dy, dyaw)`` [m, m, rad] that reaches it from ``reference``.

        ``dyaw`` is the change of heading (wrapped to ``[-pi, pi]``) and ``(dx, dy)`` the
        displacement from ``reference`` expressed in THIS foot's frame, so that
        ``reference.relative(*self.in_frame_of(reference), self.side) == self``.
        """
        dx, dy = rotation_2d(self.yaw).T @ (self.position - reference.position)
        dyaw = math.remainder(self.yaw - reference.yaw, 2 * math.pi)
        return float(dx), float(dy), dyaw

    def sole(self, length: float, width: float) -> np.ndarray:
        """``(4, 2)`` corners of the sole rectangle in the world frame [m]."""
        return sole_rectangle(self.x, self.y, self.yaw, length, width)


@dataclass(frozen=True)
class FootstepPlan:
    """Standing feet and the sequence of support feet.

    Attributes:
        left_start: Where the left foot stands at the start.
        right_start: Where the right foot stands at the start.
        supports: Successive support feet. ``supports[0]`` equals the start foot of its side;
            sides alternate; ``supports[k]`` for ``k >= 1`` is a landing of the swing foot.
    """

    left_start: Footstep
    right_start: Footstep
    supports: tuple[Footstep, ...]

    def __post_init__(self) -> None:
        if self.left_start.side is not Side.LEFT or self.right_start.side is not Side.RIGHT:
            raise FootstepError(None, "left_start must be a left foot and right_start a right foot")
        object.__setattr__(self, "supports", tuple(self.supports))
        if not self.supports:
            raise FootstepError(None, "a plan needs at least one support foot")
        first = self.supports[0]
        start = self.start(first.side)
        if not np.allclose([first.x, first.y, first.yaw], [start.x, start.y, start.yaw], atol=1e-9):
            raise FootstepError(
                0, f"the first support ({first.side.value}) must be where that foot stands: "
                f"({start.x:.4g}, {start.y:.4g}, {start.yaw:.4g} rad)"
            )
        for index in range(1, len(self.supports)):
            if self.supports[index].side is self.supports[index - 1].side:
                raise FootstepError(
                    index,
                    f"two consecutive supports on the {self.supports[index].side.value} foot; "
                    "support sides must alternate",
                )

    def start(self, side: Side) -> Footstep:
        """The standing pose of one foot."""
        return self.left_start if side is Side.LEFT else self.right_start

    @property
    def step_count(self) -> int:
        """Number of swing motions (landings) in the plan."""
        return len(self.supports) - 1

    def swing_start(self, index: int) -> Footstep:
        """Where the foot that lands on ``supports[index]`` (index >= 1) lifts off."""
        if index < 1 or index >= len(self.supports):
            raise IndexError(f"landing index {index} out of 1..{len(self.supports) - 1}")
        if index == 1:
            return self.start(self.supports[1].side)
        return self.supports[index - 2]

    def final_feet(self) -> tuple[Footstep, Footstep]:
        """The last pose of each foot, as ``(left, right)``."""
        last = {Side.LEFT: self.left_start, Side.RIGHT: self.right_start}
        for step in self.supports:
            last[step.side] = step
        return last[Side.LEFT], last[Side.RIGHT]

    @property
    def initial_com_xy(self) -> np.ndarray:
        """``(2,)`` midpoint of the standing feet, where the CoM starts [m]."""
        return 0.5 * (self.left_start.position + self.right_start.position)


def standing_feet(
    x: float = 0.0, y: float = 0.0, yaw: float = 0.0, feet_spacing: float = 0.19
) -> tuple[Footstep, Footstep]:
    """Left and right feet side by side around ``(x, y)`` with heading ``yaw``."""
    centre = Footstep(x, y, yaw, Side.LEFT)
    return (
        centre.relative(0.0, feet_spacing / 2, 0.0, Side.LEFT),
        centre.relative(0.0, -feet_spacing / 2, 0.0, Side.RIGHT),
    )


def steps_as_triples(values: Sequence[float]) -> list[tuple[float, float, float]]:
    """Group a flat ``dx dy dtheta_deg ...`` sequence into triples (raises unless 3 divides it)."""
    values = list(values)
    if len(values) % 3 != 0 or not values:
        raise FootstepError(
            None, f"stepseq needs groups of three numbers (dx dy dtheta_deg), got {len(values)}"
        )
    return [tuple(float(v) for v in values[i : i + 3]) for i in range(0, len(values), 3)]


DEFAULT_PARAMETERS = WalkingParameters()
DEFAULT_LIMITS = FeasibilityLimits()

#: Slack [m or rad] on the feasibility bounds, so values computed exactly at a bound pass.
LENGTH_TOLERANCE = 1e-9


def _step_problem(
    step: Footstep,
    previous: Footstep,
    params: WalkingParameters,
    limits: FeasibilityLimits,
    standing: bool = False,
) -> str | None:
    """Why ``step`` after ``previous`` is infeasible, or None if it is feasible.

    With ``standing``, only the crossing and the overlap of the two standing feet are checked.
    """
    dx, dy, dyaw = step.in_frame_of(previous)
    side, lateral = step.side, step.side.sign * dy
    foot = f"the {side.value} foot {'stands' if standing else 'would land'}"
    ref = f"the {previous.side.value} {'foot' if standing else 'support'}"
    low, high = sorted((side.sign * limits.min_width, side.sign * limits.max_width))
    need = f"a {side.value} step needs {low:g} m <= dy <= {high:g} m"
    if standing:
        need = f"the right foot must stand at least {limits.min_width:g} m right of the left foot"
    if lateral <= 0.0:
        where = f"{abs(dy):.4g} m to the {side.other.value.upper()} of" if dy else "in line with"
        return f"{foot} {where} {ref} (feet crossing: both feet on the same side); {need}"
    if lateral < limits.min_width - LENGTH_TOLERANCE:
        return f"{foot} only {lateral:.4g} m to the {side.value} of {ref} (too close); {need}"
    length, width = params.foot_length, params.foot_width
    overlap = limits.check_overlap and polygons_overlap(
        step.sole(length, width), previous.sole(length, width)
    )
    if standing:
        return "the standing feet overlap; move them further apart" if overlap else None
    allowed_dx = f"dx must be in [{-limits.max_backward:g}, {limits.max_forward:g}] m"
    if lateral > limits.max_width + LENGTH_TOLERANCE:
        return f"{foot} {lateral:.4g} m to the {side.value} of {ref} (step too wide); {need}"
    if dx > limits.max_forward + LENGTH_TOLERANCE:
        return f"{foot} {dx:.4g} m ahead of {ref} (step too long); {allowed_dx}"
    if dx < -limits.max_backward - LENGTH_TOLERANCE:
        return f"{foot} {-dx:.4g} m behind {ref} (backward step too long); {allowed_dx}"
    if abs(dyaw) > limits.max_rotation + LENGTH_TOLERANCE:
        return (
            f"the {side.value} foot would turn by {math.degrees(dyaw):.4g} deg from {ref} "
            f"(too much rotation); |dtheta| must be <= {math.degrees(limits.max_rotation):.4g} deg"
        )
    if overlap:
        return (
            f"the {side.value} sole would overlap {ref} sole (dx={dx:.4g} m, dy={dy:.4g} m, "
            f"dtheta={math.degrees(dyaw):.4g} deg); widen |dy| or turn less"
        )
    return None


def check_feasibility(
    plan: FootstepPlan,
    params: WalkingParameters = DEFAULT_PARAMETERS,
    limits: FeasibilityLimits = DEFAULT_LIMITS,
) -> None:
    """Check every landing of a plan against the step limits.

    Each landing ``supports[k]`` (``k >= 1``) is expressed as the ``stepseq`` triple
    ``(dx, dy, dyaw)`` that reaches it from ``supports[k - 1]`` (:meth:`Footstep.in_frame_of`:
    ``(dx, dy)`` in the landing foot's frame) and must satisfy
    :class:`~mpcwalk.params.FeasibilityLimits`. The standing feet must not cross (the right foot
    at least ``min_width`` to the right of the left foot) nor overlap. Nothing is
    checked if ``limits.enabled`` is False.

    Args:
        plan: The plan to check.
        params: Walking parameters (the foot sole size).
        limits: Step limits.

    Raises:
        FootstepError: For the first infeasible support, with its index in ``plan.supports``
            (0 for the standing feet) and the offending values next to the allowed range.
    """
    if not limits.enabled:
        check_plausible(plan, limits)  # max_steps only
        return
    problem = _step_problem(plan.right_start, plan.left_start, params, limits, standing=True)
    if problem is not None:
        raise FootstepError(0, problem)
    for index in range(1, len(plan.supports)):
        problem = _step_problem(plan.supports[index], plan.supports[index - 1], params, limits)
        if problem is not None:
            raise FootstepError(index, problem)
    check_plausible(plan, limits)


def absolute_plan(
    left_start: Footstep,
    right_start: Footstep,
    supports: Sequence[Footstep],
    params: WalkingParameters = DEFAULT_PARAMETERS,
    limits: FeasibilityLimits = DEFAULT_LIMITS,
) -> FootstepPlan:
    """A checked plan from absolute footsteps (world frame), as a footstep planner gives them.

    Raises:
        FootstepError: If the plan is ill-formed or a step is infeasible.
    """
    plan = FootstepPlan(left_start, right_start, tuple(supports))
    check_feasibility(plan, params, limits)
    return plan


def stepseq(
    steps: Sequence[Sequence[float]],
    params: WalkingParameters = DEFAULT_PARAMETERS,
    limits: FeasibilityLimits = DEFAULT_LIMITS,
    plan: FootstepPlan | None = None,
) -> FootstepPlan:
    """Support feet from relative steps, the seed's ``:stepseq``.

    Each triple ``(dx, dy, dtheta_deg)`` [m, m, degrees] places the next support foot from the
    previous one: its heading is the previous heading plus ``dtheta``, and ``(dx, dy)`` is
    expressed in the frame of the NEW support foot (:meth:`Footstep.relative`). This is the
    reading of the seed's arc derivation ("v_i ... expressed in the reference frame of support
    foot k") and of its descendant jrl-walkgen, which turns the support frame by ``theta_i``
    before it adds the translation. For example, from a left support at ``(0, 0.095)`` heading 0,
    the step ``(-0.04, -0.2324, 4.6646)`` puts the right foot at heading ``th = 4.6646 deg`` and
    ``(-0.04 cos th + 0.2324 sin th, 0.095 - 0.04 sin th - 0.2324 cos th)``.

    Without ``plan``, the first triple is relative to the initial CoM ground projection (origin,
    heading 0), by the same rule: it places the first support, whose side follows the sign of
    ``dy``; the other foot stands at the mirror image through the origin (position negated, same
    yaw), so the CoM starts above the midpoint of the feet. Sides then alternate. The step limits
    (:func:`check_feasibility`) apply to the triples as given.
    With ``plan``, every triple continues from ``plan.supports[-1]``. A ``dy`` of the wrong sign
    is not fixed: the crossing step is rejected.

    Args:
        steps: ``(dx, dy, dtheta_deg)`` triples.
        params: Walking parameters (foot size).
        limits: Step limits.
        plan: Plan to continue, or None to start from the standing robot.

    Raises:
        FootstepError: If a triple is malformed, the first ``dy`` is 0, or a step is infeasible.
    """
    supports: list[Footstep] = [] if plan is None else list(plan.supports)
    for step in steps:
        values = tuple(float(v) for v in step)
        if len(values) != 3 or not all(math.isfinite(v) for v in values):
            raise FootstepError(len(supports), f"a step is three finite numbers, got {tuple(step)}")
        dx, dy, dtheta = values[0], values[1], math.radians(values[2])
        if limits.enabled and abs(dtheta) > limits.plausible_rotation + LENGTH_TOLERANCE:
            raise FootstepError(len(supports), f"dtheta={values[2]:g} deg (too much rotation); |dtheta| "
                                f"must be <= {math.degrees(limits.plausible_rotation):.4g} deg in one "
                                "step (FeasibilityLimits.plausible_rotation)")
        if supports:
            supports.append(supports[-1].relative(dx, dy, dtheta, supports[-1].side.other))
        elif dy == 0.0:
            raise FootstepError(
                0, "the first step needs dy != 0: its sign picks the first support foot "
                "(dy > 0 left, dy < 0 right), e.g. 0 0.095 0"
            )
        else:
            side = Side.LEFT if dy > 0.0 else Side.RIGHT
            supports.append(Footstep(0.0, 0.0, 0.0, side).relative(dx, dy, dtheta, side))
    if not supports:
        raise FootstepError(None, "stepseq needs at least one step (dx dy dtheta_deg)")
    if plan is None:
        first = supports[0]
        mirror = Footstep(-first.x, -first.y, first.yaw, first.side.other)
        left, right = (first, mirror) if first.side is Side.LEFT else (mirror, first)
    else:
        left, right = plan.left_start, plan.right_start
    return absolute_plan(left, right, supports, params, limits)


def last_support(
    plan: FootstepPlan,
    params: WalkingParameters = DEFAULT_PARAMETERS,
    limits: FeasibilityLimits = DEFAULT_LIMITS,
) -> FootstepPlan:
    """Bring the swing foot side by side with the last support, the seed's ``:lastsupport``.

    The landing is at ``(0, ±feet_spacing, 0)`` in the frame of the last support (``+`` for a
    left foot). The plan is returned unchanged if the feet already stand that way.
    """
    last = plan.supports[-1]
    swing = last.side.other
    target = last.relative(0.0, swing.sign * params.feet_spacing, 0.0, swing)
    current = plan.final_feet()[0 if swing is Side.LEFT else 1]
    if np.allclose(current.in_frame_of(last), target.in_frame_of(last), atol=LENGTH_TOLERANCE):
        return plan
    supports = plan.supports + (target,)
    return absolute_plan(plan.left_start, plan.right_start, supports, params, limits)
