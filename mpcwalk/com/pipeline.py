"""The walk pipeline as a library: footsteps -> ZMP reference -> a CoM generator -> a trajectory.

The command line (:mod:`mpcwalk.cli`) and the benchmarks (:mod:`mpcwalk.bench`) both build their
walks here, so that ``mpcwalk walk`` and ``mpcwalk bench`` time the same thing.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import MpcwalkError, ParameterError
from ..geometry import signed_distance_inside
from ..params import FeasibilityLimits, PreviewWeights, WalkingParameters, samples_in
from ..steps.footsteps import FootstepPlan, steps_as_triples, stepseq
from ..steps.reference import ZmpReference
from ..trajectory import WalkTrajectory
from .consistency import check_trajectory_matches
from .mpc import QpWalkingMpc
from .preview import PreviewController, compute_gains
from .qp.params import QpParameters

#: The seed's stepseq example (Figure 1.2) with its second step's side corrected and the closing
#: step added: first support left, then right 0.2 m ahead, two 10-degree turning steps, feet
#: brought side by side. ``dx dy dtheta_deg`` triples [m m deg].
DEFAULT_STEPS = "0 0.095 0  0.2 -0.19 0  0.2 0.19 10  0.2 -0.19 10  0 0.19 0"


def default_steps(feet_spacing: float = 0.19) -> str:
    """:data:`DEFAULT_STEPS` for feet ``feet_spacing`` [m] apart (the lateral values scaled).

    ``default_steps(0.19) == DEFAULT_STEPS``; a robot walks its default plan with its own feet
    spacing (:func:`mpcwalk.body.fitted_walk.robot_walking_parameters`).
    """
    if feet_spacing == 0.19:
        return DEFAULT_STEPS
    s, half = f"{feet_spacing:.6g}", f"{feet_spacing / 2:.6g}"
    return f"0 {half} 0  0.2 -{s} 0  0.2 {s} 10  0.2 -{s} 10  0 {s} 0"


def straight_steps(pairs: int = 7, length: float = 0.2, feet_spacing: float = 0.19) -> str:
    """The seed's straight walk, as ``dx dy dtheta_deg`` triples.

    A first half step, ``pairs`` pairs of ``length`` [m] steps, the feet brought together; feet
    ``feet_spacing`` [m] apart.
    """
    s = f"{feet_spacing:.6g}"
    steps = [f"0 {feet_spacing / 2:.6g} 0"] + [f"{length:g} -{s} 0  {length:g} {s} 0"] * pairs
    return "  ".join([*steps, f"0 -{s} 0"])

#: The CoM generators :func:`make_generator` knows.
GENERATORS = ("preview", "qp")


def parse_steps(text: str) -> list[tuple[float, float, float]]:
    """``"dx dy dtheta_deg ..."`` [m m deg] as stepseq triples.

    Raises:
        MpcwalkError: If a value is not a number or their count is not a multiple of three.
    """
    try:
        values = [float(token) for token in text.split()]
    except ValueError as error:
        raise MpcwalkError(f"--steps must be numbers (dx dy dtheta_deg ...): {error}") from None
    return steps_as_triples(values)


def plan_from_steps(text: str = DEFAULT_STEPS, params: WalkingParameters | None = None,
                    limits: FeasibilityLimits | None = None) -> FootstepPlan:
    """The stepseq plan of ``"dx dy dtheta_deg ..."`` (the default walk when no text is given)."""
    return stepseq(parse_steps(text), params=params or WalkingParameters(),
                   limits=limits or FeasibilityLimits())


#: Most QP periods in a horizon chosen automatically (80 for the seed's 0.02 s double support).
MAX_AUTOMATIC_PERIODS = 100


def automatic_qp_parameters(params: WalkingParameters, **overrides: Any) -> tuple[QpParameters, str | None]:
    """QP parameters for a walk, and a note when the period or horizon was chosen for the user.

    Without an explicit ``period``, the MPC period is the default 0.1 s (Herdt 2010) when the
    double support lasts at least that long; with a shorter double support (the seed's 0.02 s)
    and the ZMP constrained, a jerk held for 0.1 s cannot cross between the feet, so the period
    becomes the double support time. Without an explicit ``horizon_time``, the horizon is then
    the whole number of those periods nearest the default 1.6 s (1.61 s for a 0.035 s period).

    Args:
        params: Walking parameters.
        **overrides: :class:`QpParameters` fields set by the user (None values are ignored).

    Returns:
        ``(qp_parameters, note)``; ``note`` is None when nothing was chosen automatically.

    Raises:
        ParameterError: If the user's horizon is not a whole number of the automatic period; the
            message names both and the values to set.
    """
    overrides = {k: v for k, v in overrides.items() if v is not None}
    default = QpParameters()
    constrained = overrides.get("constrained", default.constrained)
    if "period" in overrides or not constrained or params.double_support_time >= default.period:
        return QpParameters(**overrides), None
    period = params.double_support_time
    horizon = overrides.get("horizon_time")
    if horizon is None:
        horizon = max(1, round(default.horizon_time / period)) * period
    else:
        try:
            samples_in("horizon_time", horizon, period, minimum=1, period_name="QP period")
        except ParameterError as error:
            raise ParameterError(
                "horizon_time", horizon,
                f"{error.allowed}; this QP period is the double support time, chosen because it is "
                f"shorter than {default.period:g} s (set --qp-period to choose another)") from None
    qp = QpParameters(**{**overrides, "period": period, "horizon_time": horizon})
    if qp.period_count > MAX_AUTOMATIC_PERIODS:
        raise ParameterError(
            "double_support_time", params.double_support_time,
            f"too short for the automatic QP period: a {horizon:.6g} s horizon would need "
            f"{qp.period_count} QP periods of {period:g} s (at most {MAX_AUTOMATIC_PERIODS}); lengthen "
            f"it to {default.horizon_time / MAX_AUTOMATIC_PERIODS:g} s or more, or set --qp-period "
            "and --qp-horizon")
    note = (f"QP period {qp.period:g} s, the double support time (the default {default.period:g} s "
            "needs a double support of at least that long; set --qp-period to choose)")
    if "horizon_time" not in overrides and not math.isclose(horizon, default.horizon_time):
        note += f", horizon {horizon:.6g} s ({qp.period_count} QP periods; set --qp-horizon to choose)"
    return qp, note


def make_generator(name: str, params: WalkingParameters, qp: QpParameters | None = None,
                   weights: PreviewWeights | None = None) -> PreviewController | QpWalkingMpc:
    """The CoM generator ``name`` (``'preview'`` or ``'qp'``) for these walking parameters.

    Raises:
        MpcwalkError: If ``name`` is not one of :data:`GENERATORS`.
    """
    if name == "preview":
        return PreviewController(compute_gains(params.com_height, params.sampling_period,
                                               params.preview_time, params.gravity, weights))
    if name == "qp":
        return QpWalkingMpc(params, qp if qp is not None else automatic_qp_parameters(params)[0])
    raise MpcwalkError(f"unknown generator {name!r}; choose one of {', '.join(GENERATORS)}")


def generate(reference: ZmpReference, params: WalkingParameters, generator: str = "preview",
             qp: QpParameters | None = None, weights: PreviewWeights | None = None) -> WalkTrajectory:
    """Run one CoM generator over a whole reference."""
    return make_generator(generator, params, qp, weights).run(reference)


def walk_summary(trajectory: WalkTrajectory, reference: ZmpReference) -> dict[str, Any]:
    """What ``mpcwalk walk`` reports: tracking error and the ZMP's margin in its support polygon.

    Raises:
        ReferenceMismatch: Unless the trajectory was sampled on ``reference``.
    """
    check_trajectory_matches(trajectory, reference)
    margins = np.array([signed_distance_inside(trajectory.zmp[k], reference.polygon(k))
                        for k in range(reference.sample_count)])
    return {
        "generator": trajectory.generator,
        "samples": int(trajectory.sample_count),
        "duration_s": float(trajectory.time[-1] + trajectory.params.sampling_period),
        "zmp_tracking_max_m": float(trajectory.zmp_tracking_error.max()),
        "zmp_margin_min_m": float(margins.min()),
        "final_com_m": [float(v) for v in trajectory.com_position[-1, :2]],
    }
