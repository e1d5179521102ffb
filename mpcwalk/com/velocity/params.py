"""Parameters of the velocity-driven walk: the command, the kinematic region and the QP settings.

The kinematic region is the set of displacements from the previous support foot to the next
footstep, expressed in the frame of the NEW footstep (the convention of
:meth:`~mpcwalk.steps.footsteps.Footstep.in_frame_of` and of the feasibility checks). It is a
convex polygon given for a LEFT foot landing next to a right support; a right foot landing next
to a left support uses its mirror image (``y -> -y``).
A robot's ``robot.toml`` may give it in a ``[kinematic_region]`` table::

    [kinematic_region]
    left_step = [[-0.20, 0.18], [0.30, 0.18], [0.30, 0.30], [0.15, 0.40], [-0.10, 0.40], [-0.20, 0.30]]
    max_turn = 0.3      # largest change of yaw in one step [rad]

Its lowest lateral offset keeps the feet from crossing; :meth:`KinematicRegion.check_soles` also
makes sure that no two soles can overlap at the largest turn.
"""

from __future__ import annotations

import enum
import math
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ...errors import ParameterError
from ...geometry import convex_hull, halfplanes
from ...params import WalkingParameters, check_finite
from ...steps.footsteps import Side

#: Default region of a left foot landing in the frame of the right support [m]: 0.2 m back to
#: 0.3 m ahead, 0.18 m to 0.40 m to the left, corners cut.
DEFAULT_LEFT_STEP = ((-0.20, 0.18), (0.30, 0.18), (0.30, 0.30), (0.15, 0.40), (-0.10, 0.40),
                     (-0.20, 0.30))


@dataclass(frozen=True)
class KinematicRegion:
    """Where a footstep may land relative to the previous support foot (in the new foot's frame).

    Attributes:
        left_step: Vertices ``(x, y)`` [m] of the convex region of a left foot in the frame of the
            right support foot (any order: the convex hull is taken). The right foot's region
            is its mirror image.
        max_turn: Largest change of yaw from one support foot to the next [rad].
    """

    left_step: tuple[tuple[float, float], ...] = DEFAULT_LEFT_STEP
    max_turn: float = 0.3

    def __post_init__(self) -> None:
        check_finite(self)
        vertices = np.asarray(self.left_step, dtype=float)
        if vertices.ndim != 2 or vertices.shape[1] != 2 or len(vertices) < 3:
            raise ParameterError("kinematic_region.left_step", self.left_step,
                                 "at least three (x, y) vertices [m]")
        try:
            hull = convex_hull(vertices)
        except Exception as error:  # noqa: BLE001 - Qhull raises its own error type
            raise ParameterError("kinematic_region.left_step", self.left_step,
                                 f"a polygon with an area ({error})".splitlines()[0]) from None
        if hull[:, 1].min() <= 0.0:
            raise ParameterError("kinematic_region.left_step", self.left_step,
                                 "every vertex at y > 0: a left foot lands to the left of the right "
                                 "support (no crossing)")
        if not 0.0 < self.max_turn < math.pi / 2:
            raise ParameterError("kinematic_region.max_turn", self.max_turn, "0 < max_turn < pi/2 rad")
        object.__setattr__(self, "left_step", tuple(tuple(map(float, v)) for v in hull))

    @classmethod
    def from_mapping(cls, table: Mapping[str, Any], where: str = "[kinematic_region]") -> KinematicRegion:
        """From a ``[kinematic_region]`` table (keys ``left_step``, ``max_turn``), defaults otherwise.

        Raises:
            ParameterError: For an unknown key or a bad value.
        """
        unknown = set(table) - {"left_step", "max_turn"}
        if unknown:
            raise ParameterError(f"{where} {sorted(unknown)[0]}", table[sorted(unknown)[0]],
                                 "keys left_step, max_turn")
        values = {}
        if "left_step" in table:
            values["left_step"] = tuple(tuple(v) for v in table["left_step"])
        if "max_turn" in table:
            values["max_turn"] = float(table["max_turn"])
        return cls(**values)

    @classmethod
    def from_toml(cls, path: str | Path) -> KinematicRegion:
        """The ``[kinematic_region]`` table of a ``robot.toml``; the default region without one."""
        with open(path, "rb") as stream:
            data = tomllib.load(stream)
        return cls.from_mapping(data.get("kinematic_region", {}), f"{path} [kinematic_region]")

    def vertices(self, side: Side) -> np.ndarray:
        """``(M, 2)`` counter-clockwise vertices of the region of a foot of ``side`` [m]."""
        vertices = np.asarray(self.left_step)
        if side is Side.LEFT:
            return vertices
        return vertices[::-1] * [1.0, -1.0]  # mirrored, order reversed to stay counter-clockwise

    def halfplanes(self, side: Side) -> tuple[np.ndarray, np.ndarray]:
        """``(normals, offsets)`` of the region of a foot of ``side``, ``normals @ d <= offsets``.

        Computed once per side (read-only arrays).
        """
        cached = self.__dict__.get("_halfplanes", {})
        if side not in cached:
            normals, offsets = halfplanes(self.vertices(side))
            normals.setflags(write=False)
            offsets.setflags(write=False)
            cached[side] = normals, offsets
            object.__setattr__(self, "_halfplanes", cached)
        return cached[side]

    def forward_range(self) -> tuple[float, float]:
        """Smallest and largest ``dx`` [m] of a step."""
        x = np.asarray(self.left_step)[:, 0]
        return float(x.min()), float(x.max())

    def lateral_interval(self, dx: float) -> tuple[float, float]:
        """``(low, high)`` lateral offsets [m] of a left step at forward offset ``dx`` (empty: low > high)."""
        normals, offsets = self.halfplanes(Side.LEFT)
        low, high = -np.inf, np.inf
        for (nx, ny), d in zip(normals, offsets):
            if abs(ny) < 1e-12:
                if nx * dx > d + 1e-12:
                    return np.inf, -np.inf
                continue
            bound = (d - nx * dx) / ny
            if ny > 0:
                high = min(high, bound)
            else:
                low = max(low, bound)
        return float(low), float(high)

    def check_soles(self, params: WalkingParameters) -> None:
        """Raise unless two soles can never overlap inside the region at any turn up to ``max_turn``.

        Along the previous foot's y axis the next sole, turned by at most ``max_turn``, extends
        ``L/2 sin(max_turn) + W/2 cos(max_turn)`` from its centre; the previous sole ``W/2``.
        A lateral offset above their sum separates them whatever ``dx``.

        Raises:
            ParameterError: Naming the lowest lateral offset and the one needed.
        """
        turn = self.max_turn
        need = (params.foot_width / 2 + params.foot_length / 2 * math.sin(turn)
                + params.foot_width / 2 * math.cos(turn))
        lowest = min(y for _, y in self.left_step)
        if lowest < need - 1e-12:
            raise ParameterError(
                "kinematic_region.left_step", self.left_step,
                f"a lowest lateral offset of at least {need:.4g} m (the soles of "
                f"{params.foot_length:g} x {params.foot_width:g} m turned by up to {turn:.3g} rad "
                f"would overlap below it; the region reaches {lowest:.4g} m)")


class CommandPolicy(enum.StrEnum):
    """What to do with a velocity command beyond the kinematic region."""

    ERROR = "error"
    CLAMP = "clamp"


@dataclass(frozen=True)
class VelocityCommand:
    """A walking velocity in the robot's frame (its heading), the seed descendant's ``:setVelReference``.

    Attributes:
        vx: Forward velocity [m/s].
        vy: Lateral velocity, to the left [m/s].
        wz: Yaw rate, counter-clockwise [rad/s].
    """

    vx: float = 0.0
    vy: float = 0.0
    wz: float = 0.0

    def __post_init__(self) -> None:
        check_finite(self)
        object.__setattr__(self, "_zero", max(abs(self.vx), abs(self.vy), abs(self.wz)) < 1e-9)

    @property
    def is_zero(self) -> bool:
        """Whether the command asks the robot to stand (every component below 1e-9; made once)."""
        return self._zero

    @classmethod
    def of(cls, value: VelocityCommand | Sequence[float]) -> VelocityCommand:
        """A command from itself or a ``(vx, vy, wz)`` sequence."""
        if isinstance(value, VelocityCommand):
            return value
        values = tuple(float(v) for v in value)
        if len(values) != 3:
            raise ParameterError("velocity", value, "three numbers vx [m/s], vy [m/s], wz [rad/s]")
        return cls(*values)


@dataclass(frozen=True)
class VelocityQpParameters:
    """Settings of the velocity-driven QP (Herdt et al. 2010).

    The weights start from those of the seed's descendant (jrl-walkgen's
    ``ZMPVelocityReferencedQP``: instant velocity 1, CoP centring 1e-6, jerk 1e-5), the cost of
    Herdt 2010 (its ``alpha``, ``beta``, ``gamma``). With them the mean lateral velocity reaches
    a third of a 0.1 m/s command: the instantaneous velocity sways from foot to foot and the
    cost trades that sway against progress. The defaults therefore track the mean velocity over
    one gait cycle (two steps, over which the sway cancels) with weight 1, keep CoP centring at
    1e-6 and lower the jerk weight to 1e-6 (1e-5 still leaves the lateral velocity 5 % short).

    Attributes:
        velocity_weight: ``alpha``, on the squared CoM velocity error at the MPC samples
            [1/(m/s)^2].
        forward_velocity_weight: On the squared error, along the heading, of the CoM's mean
            velocity over the step (double plus single support) ending at each MPC sample
            [1/(m/s)^2] (jrl-walkgen's ``MEAN_VELOCITY`` objective): one step long, so that left
            and right steps come out equal.
        lateral_velocity_weight: The same across the heading, over two steps (one gait cycle,
            over which the side-to-side sway cancels; over one step the sway would be taken
            for a velocity error and the robot would not step sideways).
        zmp_centering_weight: ``beta``, on the squared distance from the ZMP to the centre of
            its (variable) support [1/m^2].
        jerk_weight: ``gamma``, on the squared jerk [1/(m/s^3)^2].
        stop_centering_weight: ``beta`` while standing or stopping, when the command is zero and
            the velocity terms become one on the instantaneous velocity (reference 0) [1/m^2].
        stop_position_weight: While standing or stopping, on the squared distance [1/m^2] from
            the CoM to the middle of the final feet at the MPC samples from the last landing on
            (the final double support and the final phase; throughout when standing before
            any step). With the ZMP centring alone (weight 100, no rest term) the CoM settles
            on the LIPM's stable mode, ``exp(-omega t)`` with ``omega = sqrt(g / z_c)`` (3.5/s
            for 0.814 m): 1.3 mm/s 1.5 s after the last landing of a 0.2 m/s walk. The rest
            term makes the ZMP brake the CoM actively inside the final double-support hull
            (below 1e-6 m/s by then), and with a centring weight of 1 the ZMP is free to do so.
        period: MPC period [s] (the jerk is constant over it).
        horizon_time: Prediction horizon [s], a whole number of periods.
        points_per_period: Key samples per period at which the ZMP is constrained (see
            :mod:`mpcwalk.com.qp.sampling`).
        max_com_acceleration: Bound on each axis' CoM acceleration at the MPC samples [m/s^2];
            it sets the polygon shrink between key samples.
        zmp_margin: Shrink of every support polygon [m].
        solver: ``'daqp'`` (default, ``daqp.solve``), ``'proxsuite'`` (``proxqp.dense.solve``)
            or ``'casadi'`` (an independent multiple-shooting formulation).
        on_infeasible_command: ``'error'`` (raise :class:`~mpcwalk.errors.VelocityCommandError`)
            or ``'clamp'`` (clamp and warn with :class:`~mpcwalk.errors.VelocityClampedWarning`).
        start_delay: Time from the first non-zero command to the first ZMP shift [s], so that
            the horizon sees the first step coming (never earlier than the initial phase).
        start_ramp_time: Time over which the velocity reference rises linearly from zero, at
            the first ZMP shift, to the command [s], and moves to a new command while walking
            (0: at once). With a step from standing the CoM, asked for
            the command at once from rest, overshoots and the first steps are long (swings of
            0.43 m against 0.32 m in steady walking at 0.2 m/s; 0.50 m with 0.1 rad/s, which
            takes hrp2like's knee to 1.4 times its speed limit); over two steps (1.6 s) the
            first swings are 0.26 and 0.32 m.
        residual_tolerance: Largest constraint violation [m] and relative dual residual
            accepted from a solver.
    """

    velocity_weight: float = 0.0
    forward_velocity_weight: float = 1.0
    lateral_velocity_weight: float = 1.0
    zmp_centering_weight: float = 1e-6
    jerk_weight: float = 1e-6
    stop_centering_weight: float = 1.0
    stop_position_weight: float = 1000.0
    period: float = 0.1
    horizon_time: float = 1.6
    points_per_period: int = 2
    max_com_acceleration: float = 4.0
    zmp_margin: float = 0.0
    solver: str = "daqp"
    on_infeasible_command: str = "error"
    start_delay: float = 0.8
    start_ramp_time: float = 1.6
    residual_tolerance: float = 1e-6

    def __post_init__(self) -> None:
        check_finite(self)
        for name in ("velocity_weight", "forward_velocity_weight", "lateral_velocity_weight"):
            if getattr(self, name) < 0.0:
                raise ParameterError(name, getattr(self, name), "must be >= 0")
        if self.velocity_weight == 0.0 and 0.0 in (self.forward_velocity_weight,
                                                   self.lateral_velocity_weight):
            raise ParameterError("velocity_weight", self.velocity_weight,
                                 "> 0, or forward and lateral velocity weights > 0: the command "
                                 "must enter the cost in both directions")
        for name in ("zmp_centering_weight", "jerk_weight", "stop_centering_weight", "period",
                     "horizon_time", "max_com_acceleration", "residual_tolerance"):
            if getattr(self, name) <= 0.0:
                raise ParameterError(name, getattr(self, name), "must be > 0")
        for name in ("zmp_margin", "start_delay", "stop_position_weight", "start_ramp_time"):
            if getattr(self, name) < 0.0:
                raise ParameterError(name, getattr(self, name), "must be >= 0")
        if self.points_per_period < 1:
            raise ParameterError("points_per_period", self.points_per_period, "must be >= 1")
        if self.solver not in SOLVERS:
            raise ParameterError("solver", self.solver, f"one of {', '.join(SOLVERS)}")
        try:
            policy = CommandPolicy(self.on_infeasible_command)
        except ValueError:
            raise ParameterError("on_infeasible_command", self.on_infeasible_command,
                                 "'error' or 'clamp'") from None
        object.__setattr__(self, "on_infeasible_command", policy.value)


#: Back ends of the velocity QP.
SOLVERS = ("daqp", "proxsuite", "casadi")


def velocity_walking_parameters(**overrides: Any) -> WalkingParameters:
    """Walking parameters of the velocity walk: 0.7 s single and 0.1 s double support (Herdt 2010)."""
    values = {"single_support_time": 0.7, "double_support_time": 0.1}
    values.update({k: v for k, v in overrides.items() if v is not None})
    return WalkingParameters(**values)
