"""Footsteps: the support-foot stack of the seed (section 1.3.2).

A walk is a :class:`FootstepPlan`: the two feet where the robot stands, then the successive
support feet. ``supports[0]`` is one of the standing feet (the first foot the ZMP moves to); each
following support is where the swing foot lands, alternating sides.

The relative commands of the seed are typed functions over plans:

- :func:`stepseq` -- relative steps ``(dx, dy, dtheta_deg)``;
- :func:`arc` -- walking tangent to an arc;
- :func:`arc_centered` -- facing the centre of an arc and stepping sideways along it;
- :func:`last_support` -- bringing the feet side by side.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .errors import FootstepError
from .geometry import rotation_2d, sole_rectangle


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
        """The footstep at ``(dx, dy, dyaw)`` [m, m, rad] expressed in this foot's frame."""
        x, y = self.position + rotation_2d(self.yaw) @ np.array([dx, dy])
        return Footstep(float(x), float(y), self.yaw + dyaw, side)

    def in_frame_of(self, reference: Footstep) -> tuple[float, float, float]:
        """This footstep as ``(dx, dy, dyaw)`` [m, m, rad] in the frame of ``reference``."""
        dx, dy = rotation_2d(reference.yaw).T @ (self.position - reference.position)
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
    """Group a flat ``dx dy dtheta_deg ...`` sequence into triples (raises if not a multiple of 3)."""
    values = list(values)
    if len(values) % 3 != 0 or not values:
        raise FootstepError(
            None, f"stepseq needs groups of three numbers (dx dy dtheta_deg), got {len(values)}"
        )
    return [tuple(float(v) for v in values[i : i + 3]) for i in range(0, len(values), 3)]
