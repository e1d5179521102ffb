"""Immutable parameter sets with the seed's defaults, in SI units.

The defaults are those of the JRL pattern generator for HRP-2 (Stasse & Sellouati, *Documentation
on the JRL's pattern generator*, sections 1.3.2 and 2.3): single support 0.78 s, double support
0.02 s, step height 0.12 m, landing angle 0, CoM height 0.814 m, sampling period 5 ms, preview time
1.6 s, preview weights Qe = 1, Qx = 0, R = 1e-6.

**Rule for durations.** Every duration (phase times, preview time) must be a whole number of
sampling periods, to within :data:`DURATION_TOLERANCE`. A duration that is not is rejected with a
:class:`~mpcwalk.errors.ParameterError` that names the two nearest allowed values; nothing is
rounded silently.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np

from .bounds import MAX_SAMPLES, PlausibleRanges
from .errors import ParameterError

#: Standard gravity [m/s^2], the single default used everywhere.
GRAVITY = 9.81

#: Largest distance [s] between a duration and a whole number of sampling periods.
DURATION_TOLERANCE = 1e-9

def check_finite(obj: object) -> None:
    """Raise :class:`ParameterError` naming the first NaN or infinite numeric field of a dataclass."""
    for f in fields(obj):  # type: ignore[arg-type]
        value = getattr(obj, f.name)
        if value is None or isinstance(value, (bool, str)) or hasattr(value, "__dataclass_fields__"):
            continue
        array = np.asarray(value, dtype=float)
        if not np.all(np.isfinite(array)):
            raise ParameterError(f.name, value, "must be finite (no NaN or infinity)")


def _check_positive(name: str, value: float, *, allow_zero: bool = False) -> None:
    if allow_zero and value < 0.0 or not allow_zero and value <= 0.0:
        raise ParameterError(name, value, "must be >= 0" if allow_zero else "must be > 0")


def samples_in(name: str, duration: float, sampling_period: float, *, minimum: int = 0,
               period_name: str = "sampling period") -> int:
    """Number of sampling periods in a duration, which must be a whole multiple of the period.

    Args:
        name: Parameter name, for the error message.
        duration: Duration in [s].
        sampling_period: Sampling period in [s].
        minimum: Smallest allowed number of samples.
        period_name: What the period is called in messages (``"QP period"``).

    Returns:
        The integer ``k`` with ``duration = k * sampling_period``.

    Raises:
        ParameterError: If the duration is not a multiple of the period or is below the minimum.
    """
    if not (math.isfinite(sampling_period) and sampling_period > 0.0):
        period = "sampling_period" if period_name == "sampling period" else period_name.replace(" ", "_")
        raise ParameterError(period, sampling_period, "must be finite and > 0")
    ratio = duration / sampling_period
    if not math.isfinite(ratio) or abs(ratio) > MAX_SAMPLES:
        raise ParameterError(
            name, duration, f"must last at most {MAX_SAMPLES:g} {period_name}s of {sampling_period:g} s"
        )
    count = int(round(ratio))
    if abs(count * sampling_period - duration) > DURATION_TOLERANCE:
        low = math.floor(ratio) * sampling_period
        high = math.ceil(ratio) * sampling_period
        raise ParameterError(
            name,
            duration,
            f"must be a whole number of {period_name}s ({sampling_period:g} s), "
            f"for example {low:.6g} or {high:.6g}",
        )
    if count < minimum:
        raise ParameterError(
            name, duration, f"must last at least {minimum} {period_name}(s) of {sampling_period:g} s"
        )
    return count


@dataclass(frozen=True)
class WalkingParameters:
    """Timing, geometry and model parameters of a walk.

    Attributes:
        single_support_time: Duration of one single-support phase in [s].
        double_support_time: Duration of one double-support phase in [s] (ZMP shift).
        step_height: Apex height of the swing foot above the ground in [m].
        landing_angle: Foot pitch at take-off and landing in [rad] (the seed's ``omega``).
        com_height: Constant height of the CoM above the ground in [m] (cart-table ``z_c``).
        sampling_period: Sampling period ``T`` of the ZMP reference and of the controller in [s].
        preview_time: Preview horizon ``T * N_L`` in [s].
        gravity: Gravity acceleration in [m/s^2].
        max_arc_step: Largest step length along an arc in [m] (the seed's ``StepMax``).
        feet_spacing: Distance between the two foot centres when standing, in [m].
        foot_length: Length of the foot sole rectangle (along the foot x axis) in [m].
        foot_width: Width of the foot sole rectangle (along the foot y axis) in [m].
        initial_phase_time: Duration in [s] of the initial phase with the ZMP under the CoM; None
            means the preview time. It must not be shorter than the preview time.
        final_phase_time: Duration in [s] of the final phase with the ZMP midway between the last
            two feet, long enough for the CoM to settle.
        ranges: The plausible range of every parameter above (:class:`PlausibleRanges`: for
            example CoM height 0.2-2 m, gravity 1-30 m/s^2, step height 0-0.5 m, preview time at
            most 10 s, at least 20 samples per single support); widen it to allow more.
    """

    single_support_time: float = 0.78
    double_support_time: float = 0.02
    step_height: float = 0.12
    landing_angle: float = 0.0
    com_height: float = 0.814
    sampling_period: float = 0.005
    preview_time: float = 1.6
    gravity: float = GRAVITY
    max_arc_step: float = 0.15
    feet_spacing: float = 0.19
    foot_length: float = 0.23
    foot_width: float = 0.14
    initial_phase_time: float | None = None
    final_phase_time: float = 2.0
    ranges: PlausibleRanges = field(default_factory=PlausibleRanges, repr=False)

    def __post_init__(self) -> None:
        check_finite(self)
        if not isinstance(self.ranges, PlausibleRanges):
            raise ParameterError("ranges", self.ranges, "a PlausibleRanges")
        for name in (
            "single_support_time",
            "double_support_time",
            "com_height",
            "sampling_period",
            "preview_time",
            "gravity",
            "max_arc_step",
            "feet_spacing",
            "foot_length",
            "foot_width",
            "final_phase_time",
        ):
            _check_positive(name, getattr(self, name))
        _check_positive("step_height", self.step_height, allow_zero=True)
        for f in fields(self.ranges):
            value = getattr(self, f.name, None)
            if f.name != "min_single_support_samples" and value is not None:
                self.ranges.check(f.name, value)
        if abs(self.landing_angle) >= math.pi / 4:
            raise ParameterError("landing_angle", self.landing_angle, "|landing_angle| < pi/4 rad")
        if self.feet_spacing <= self.foot_width:
            raise ParameterError(
                "feet_spacing", self.feet_spacing, f"must exceed foot_width={self.foot_width} m"
            )
        too_short = self.preview_time - DURATION_TOLERANCE
        if self.initial_phase_time is not None and self.initial_phase_time < too_short:
            raise ParameterError(
                "initial_phase_time",
                self.initial_phase_time,
                f"must be at least the preview time ({self.preview_time} s)",
            )
        # The duration rule: every duration is a whole number of sampling periods.
        for name in (
            "single_support_time",
            "double_support_time",
            "preview_time",
            "initial_phase_time",
            "final_phase_time",
        ):
            value = getattr(self, name)
            if value is not None:
                samples_in(name, value, self.sampling_period, minimum=1)
        least = self.ranges.min_single_support_samples
        if self.single_support_time < least * self.sampling_period - DURATION_TOLERANCE:
            raise ParameterError(
                "single_support_time", self.single_support_time,
                f"at least {least} sampling periods ({least * self.sampling_period:g} s at "
                f"{self.sampling_period:g} s); PlausibleRanges(min_single_support_samples=...) widens it",
            )

    @property
    def step_time(self) -> float:
        """Duration of one step (double plus single support) in [s]."""
        return self.single_support_time + self.double_support_time

    @property
    def preview_samples(self) -> int:
        """Number ``N_L`` of previewed samples."""
        return samples_in("preview_time", self.preview_time, self.sampling_period)

    @property
    def initial_time(self) -> float:
        """Duration of the initial phase in [s] (the preview time unless set)."""
        return self.preview_time if self.initial_phase_time is None else self.initial_phase_time

    @property
    def zmp_to_com_ratio(self) -> float:
        """The cart-table factor ``z_c / g`` in [s^2]."""
        return self.com_height / self.gravity

    def samples(self, name: str) -> int:
        """Number of sampling periods in the duration parameter ``name``."""
        value = self.initial_time if name == "initial_phase_time" else getattr(self, name)
        return samples_in(name, value, self.sampling_period)


@dataclass(frozen=True)
class PreviewWeights:
    """Weights of Kajita's preview-control cost (seed equation 2.16).

    .. math::

        J = \\sum_i Q_e e(i)^2 + \\Delta x(i)^T Q_x \\Delta x(i) + R \\Delta u(i)^2

    Attributes:
        zmp_error_weight: ``Q_e`` on the ZMP tracking error [1/m^2].
        state_increment_weight: Diagonal of ``Q_x`` on the state increments (position,
            velocity, acceleration).
        input_increment_weight: ``R`` on the jerk increments.
    """

    zmp_error_weight: float = 1.0
    state_increment_weight: tuple[float, float, float] = (0.0, 0.0, 0.0)
    input_increment_weight: float = 1e-6

    def __post_init__(self) -> None:
        check_finite(self)
        _check_positive("zmp_error_weight", self.zmp_error_weight)
        _check_positive("input_increment_weight", self.input_increment_weight)
        if len(self.state_increment_weight) != 3 or min(self.state_increment_weight) < 0.0:
            raise ParameterError(
                "state_increment_weight", self.state_increment_weight, "three values >= 0"
            )

    @property
    def state_increment_matrix(self) -> np.ndarray:
        """``Q_x`` as a 3x3 diagonal matrix."""
        return np.diag(np.asarray(self.state_increment_weight, dtype=float))


@dataclass(frozen=True)
class FeasibilityLimits:
    """Limits on one step, the ``stepseq`` triple that reaches the next support foot.

    A step is the pose of the next support foot relative to the previous support foot: the
    change of heading ``dyaw`` and the displacement ``(dx, dy)`` expressed in the frame of the
    NEW support foot (:meth:`~mpcwalk.steps.footsteps.Footstep.in_frame_of`). With
    ``sign = +1`` for a left step and ``-1`` for a right step, a step ``(dx, dy, dyaw)`` is
    feasible when ``-max_backward <= dx <= max_forward``, ``min_width <= sign * dy <= max_width``,
    ``|dyaw| <= max_rotation`` and, if ``check_overlap``, the two sole rectangles do not overlap.

    Three plausibility bounds catch nonsense that the limits above miss (a 360-degree turn,
    which lands with the same heading; standing feet kilometres apart; a plan of millions of
    steps); widen them for unusual uses. ``enabled=False`` turns off every check but
    ``max_steps``.

    Attributes:
        enabled: If False, no feasibility check is made.
        max_forward: Largest forward step in [m].
        max_backward: Largest backward step in [m].
        min_width: Smallest lateral distance between foot centres in [m] (``sign * dy``);
            below it the feet cross.
        max_width: Largest lateral distance between foot centres in [m].
        max_rotation: Largest change of yaw in one step in [rad].
        check_overlap: Reject steps whose sole rectangles overlap the previous support's.
        plausible_rotation: Largest ``|dtheta|`` of one step as given [rad] (90 degrees), before
            any wrapping of the angle.
        plausible_distance: Largest distance between consecutive supports, and between the
            standing feet, in [m].
        max_steps: Largest number of supports in one plan; checked even when ``enabled`` is False.
    """

    enabled: bool = True
    max_forward: float = 0.40
    max_backward: float = 0.25
    min_width: float = 0.05
    max_width: float = 0.45
    max_rotation: float = math.radians(35.0)
    check_overlap: bool = True
    plausible_rotation: float = math.radians(90.0)
    plausible_distance: float = 2.0
    max_steps: int = 10_000

    def __post_init__(self) -> None:
        check_finite(self)
        for name in ("max_forward", "max_backward", "max_width", "max_rotation", "plausible_rotation",
                     "plausible_distance", "max_steps"):
            _check_positive(name, getattr(self, name))
        if not 0.0 <= self.min_width < self.max_width:
            raise ParameterError("min_width", self.min_width, f"0 <= min_width < max_width={self.max_width}")
