"""Support phases in time and their support polygons (seed section 2.7.2).

A :class:`FootstepPlan` becomes a sequence of :class:`SupportPhase`:

1. ``INITIAL`` -- the ZMP stays under the CoM, between the standing feet, for at least the
   preview time, so the controller sees the first step coming;
2. for every support foot but the last: a ``DOUBLE`` support phase that shifts the ZMP to the new
   support foot, then a ``SINGLE`` support phase that holds it there while the other foot swings
   to its next landing;
3. a ``DOUBLE`` support shift to the midpoint of the last two feet and a ``FINAL`` hold, long
   enough for the CoM to settle.

Polygons are the support foot's sole rectangle (rotated by its yaw) in single support and the
convex hull of both soles otherwise.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

from ..geometry import convex_hull
from ..params import WalkingParameters
from .footsteps import Footstep, FootstepPlan, Side


class PhaseKind(enum.Enum):
    """Kind of a support phase."""

    INITIAL = "initial"
    DOUBLE = "double"
    SINGLE = "single"
    FINAL = "final"


@dataclass(frozen=True)
class SupportPhase:
    """One phase of the walk.

    Attributes:
        kind: Which kind of phase.
        start_sample: Index of its first sample.
        sample_count: Number of samples it lasts.
        left_foot: Left foot pose at the start of the phase (the lift-off pose if it swings).
        right_foot: Right foot pose at the start of the phase.
        support_side: The supporting foot in single support, None in double support.
        swing_target: Where the swing foot lands (single support only).
        zmp_start: ``(2,)`` ZMP reference at the start of the phase [m], world frame.
        zmp_end: ``(2,)`` ZMP reference at the end of the phase [m], world frame.
        polygon: ``(M, 2)`` support polygon, counter-clockwise, world frame [m].
    """

    kind: PhaseKind
    start_sample: int
    sample_count: int
    left_foot: Footstep
    right_foot: Footstep
    support_side: Side | None
    swing_target: Footstep | None
    zmp_start: np.ndarray
    zmp_end: np.ndarray
    polygon: np.ndarray

    @property
    def end_sample(self) -> int:
        """Index one past the last sample of the phase."""
        return self.start_sample + self.sample_count

    @property
    def support_label(self) -> str:
        """``'left'`` or ``'right'`` in single support, ``'double'`` otherwise."""
        return self.support_side.value if self.support_side is not None else "double"


@dataclass(frozen=True)
class SupportSchedule:
    """The phases of a walk with the parameters that timed them.

    Attributes:
        plan: The footstep plan.
        params: The walking parameters.
        phases: Phases in time order, covering samples ``0 .. sample_count - 1``.
    """

    plan: FootstepPlan
    params: WalkingParameters
    phases: tuple[SupportPhase, ...]

    @property
    def sample_count(self) -> int:
        """Total number of samples."""
        return self.phases[-1].end_sample

    @property
    def duration(self) -> float:
        """Total duration [s]."""
        return self.sample_count * self.params.sampling_period

    def phase_indices(self) -> np.ndarray:
        """``(K,)`` index of the phase of every sample."""
        return np.repeat(np.arange(len(self.phases)), [p.sample_count for p in self.phases])


def double_support_polygon(left: Footstep, right: Footstep, params: WalkingParameters) -> np.ndarray:
    """Convex hull of both soles [m], world frame."""
    corners = np.vstack(
        [left.sole(params.foot_length, params.foot_width), right.sole(params.foot_length, params.foot_width)]
    )
    return convex_hull(corners)


def support_phase(kind: PhaseKind, start_sample: int, sample_count: int, left: Footstep,
                  right: Footstep, zmp_start: np.ndarray, zmp_end: np.ndarray,
                  params: WalkingParameters, support: Side | None = None,
                  target: Footstep | None = None) -> SupportPhase:
    """One phase, with its polygon: the support sole in single support, the hull of both otherwise."""
    if support is None:
        polygon = double_support_polygon(left, right, params)
    else:
        polygon = (left if support is Side.LEFT else right).sole(params.foot_length, params.foot_width)
    return SupportPhase(kind, start_sample, sample_count, left, right, support, target,
                        np.array(zmp_start, dtype=float), np.array(zmp_end, dtype=float), polygon)


def continue_schedule(left: Footstep, right: Footstep, supports: tuple[Footstep, ...] | list[Footstep],
                      start_sample: int, zmp_start: np.ndarray,
                      params: WalkingParameters) -> list[SupportPhase]:
    """The phases from the ZMP shift to ``supports[0]`` to the final hold.

    For every support but the last: a ``DOUBLE`` shift of the ZMP onto it, then a ``SINGLE``
    support on it while the other foot swings to the next support; then a ``DOUBLE`` shift to
    the midpoint of the last two feet and the ``FINAL`` hold. :func:`build_schedule` is the
    ``INITIAL`` phase followed by this; an online walker calls it alone to rebuild the tail of
    a walk from the support a change starts at.

    Args:
        left: Left foot pose at ``start_sample``.
        right: Right foot pose at ``start_sample``.
        supports: The supports from the one the ZMP shifts to first.
        start_sample: Index of the first sample of the first phase.
        zmp_start: ``(2,)`` ZMP reference where the first shift begins [m].
        params: Walking parameters.
    """
    ds = params.samples("double_support_time")
    ss = params.samples("single_support_time")
    feet = {Side.LEFT: left, Side.RIGHT: right}
    phases: list[SupportPhase] = []
    cursor = start_sample
    previous_zmp = np.asarray(zmp_start, dtype=float)

    def add(kind: PhaseKind, count: int, zmp_end: np.ndarray, support: Side | None = None,
            target: Footstep | None = None) -> None:
        nonlocal cursor, previous_zmp
        phases.append(support_phase(kind, cursor, count, feet[Side.LEFT], feet[Side.RIGHT],
                                    previous_zmp, zmp_end, params, support, target))
        cursor += count
        previous_zmp = phases[-1].zmp_end

    for index in range(len(supports) - 1):
        support, landing = supports[index], supports[index + 1]
        add(PhaseKind.DOUBLE, ds, support.position)
        add(PhaseKind.SINGLE, ss, support.position, support.side, landing)
        feet[landing.side] = landing
    middle = 0.5 * (feet[Side.LEFT].position + feet[Side.RIGHT].position)
    add(PhaseKind.DOUBLE, ds, middle)
    add(PhaseKind.FINAL, params.samples("final_phase_time"), middle)
    return phases


def build_schedule(plan: FootstepPlan, params: WalkingParameters | None = None) -> SupportSchedule:
    """Time the plan into support phases.

    Args:
        plan: Standing feet and support sequence.
        params: Walking parameters (durations must be whole numbers of sampling periods).

    Returns:
        The schedule.
    """
    params = params or WalkingParameters()
    initial_count = params.samples("initial_phase_time")
    com = plan.initial_com_xy
    initial = support_phase(PhaseKind.INITIAL, 0, initial_count, plan.left_start, plan.right_start,
                            com, com, params)
    phases = continue_schedule(plan.left_start, plan.right_start, plan.supports, initial_count, com,
                               params)
    return SupportSchedule(plan, params, (initial, *phases))
