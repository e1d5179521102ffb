"""Example walks: a turning walk, and one where preview control's ZMP leaves its polygons.

Built directly as support feet (no feasibility check), for examples, tests and benchmarks;
:func:`mpcwalk.steps.footsteps.check_feasibility` accepts them with the default limits.
"""

from __future__ import annotations

from ...params import WalkingParameters
from ...steps.footsteps import Footstep, FootstepPlan, Side
from ...steps.reference import ZmpReference, zmp_reference


def example_plan(step_count: int = 3, step_length: float = 0.2, turn: float = 0.0,
                 step_width: float | None = None,
                 params: WalkingParameters | None = None) -> FootstepPlan:
    """A walk for examples, tests and benchmarks, built directly as support feet.

    From the standing feet (``feet_spacing`` apart, CoM at the origin), ``step_count`` landings
    of ``(step_length, +-step_width, turn)`` [m, m, rad], each a ``stepseq`` triple (heading
    turned by ``turn``, then ``(dx, dy)`` in the new support's frame,
    :meth:`~mpcwalk.steps.footsteps.Footstep.relative`), the first support being the right foot;
    then the feet side by side.

    Args:
        step_count: Number of landings before the closing step.
        step_length: Forward distance between successive supports [m].
        turn: Change of yaw at every landing [rad].
        step_width: Lateral distance between successive supports [m] (``feet_spacing`` if None).
        params: Walking parameters (for ``feet_spacing``).
    """
    params = params or WalkingParameters()
    width = params.feet_spacing if step_width is None else step_width
    half = params.feet_spacing / 2
    left, right = Footstep(0.0, half, 0.0, Side.LEFT), Footstep(0.0, -half, 0.0, Side.RIGHT)
    supports = [right]
    for _ in range(step_count):
        previous = supports[-1]
        side = previous.side.other
        supports.append(previous.relative(step_length, side.sign * width, turn, side))
    last = supports[-1]
    side = last.side.other
    supports.append(last.relative(0.0, side.sign * params.feet_spacing, 0.0, side))
    return FootstepPlan(left, right, tuple(supports))


def example_violating_plan(step_length: float = 0.2, step_width: float = 0.44, turn: float = 0.25,
                           step_count: int = 4) -> tuple[FootstepPlan, WalkingParameters]:
    """A walk on which preview control's ZMP leaves its support polygons and the QP's does not.

    Wide, turning steps at a brisk pace with a short preview (:func:`example_plan` with
    ``(0.2 m, 0.44 m, 0.25 rad)`` steps, within the default
    :class:`~mpcwalk.params.FeasibilityLimits`): 0.6 s single support, 0.02 s double support,
    0.8 s preview. Preview control's ZMP leaves the support foot by 14.9 mm just before the
    second landing's double support (t = 2.035 s); the QP with ``QpParameters(period=0.02, horizon_time=0.8)``
    (the double support is one MPC period) keeps it inside.

    Returns:
        The plan and the walking parameters.
    """
    params = WalkingParameters(preview_time=0.8, single_support_time=0.6)
    return example_plan(step_count, step_length, turn, step_width, params), params


def example_violating_reference() -> ZmpReference:
    """The ZMP reference of :func:`example_violating_plan` with its default arguments."""
    plan, params = example_violating_plan()
    return zmp_reference(plan, params)
