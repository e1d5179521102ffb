"""The walks the benchmarks time, and how much to measure."""

from __future__ import annotations

from dataclasses import dataclass

from ..params import WalkingParameters
from ..steps.footsteps import steps_as_triples, stepseq
from ..steps.reference import zmp_reference

ROBOT = "hrp2like"
WARMUP_CYCLES = 3


@dataclass(frozen=True)
class BenchSettings:
    """How much to measure.

    Attributes:
        passes: Timed passes over the walk of every per-cycle case.
        qp_budget_s: Time after which the QP passes of one back end and start stop [s].
        walk_repeats: Timed whole-walk generations per generator.
        placo_plan_repeats: Timed placo plans.
        replan_stride_s: Time between placo replans of the rest of the walk [s].
        placo_fine: Also plan with placo at mpcwalk's 5 ms step (about 10 s).
    """

    passes: int = 5
    qp_budget_s: float = 5.0
    walk_repeats: int = 10
    placo_plan_repeats: int = 5
    replan_stride_s: float = 0.1
    placo_fine: bool = True


FULL = BenchSettings()
QUICK = BenchSettings(passes=1, qp_budget_s=1.0, walk_repeats=3, placo_plan_repeats=2,
                      replan_stride_s=0.5, placo_fine=False)


def bench_parameters(period: float | None = None) -> WalkingParameters:
    """The seed's walking parameters with a double support of at least the MPC period.

    The constrained MPC needs its jerk blocks no longer than the double support (0.1 s by
    default, Herdt 2010's timing), so the double support grows to ``period`` (the default QP
    period if None) and the single support shrinks by as much: the step time stays 0.8 s.
    """
    seed = WalkingParameters()
    if period is None:
        try:
            from ..com.mpc import QpParameters

            period = QpParameters().period
        except ImportError:  # pragma: no cover - the QP module is part of mpcwalk
            period = seed.double_support_time
    double = max(seed.double_support_time, period)
    return WalkingParameters(double_support_time=double,
                             single_support_time=round(seed.step_time - double, 9))


def default_walk(params: WalkingParameters | None = None):
    """``(plan, params, reference)``: the default footsteps with :func:`bench_parameters`."""
    from ..com.pipeline import DEFAULT_STEPS

    params = params or bench_parameters()
    plan = stepseq(steps_as_triples([float(v) for v in DEFAULT_STEPS.split()]), params=params)
    return plan, params, zmp_reference(plan, params)


#: Sideways CoM velocity error [m/s] given at the start of every single support of the pushed walk.
#: Issue 10 asked for 0.3 m/s. With the footsteps fixed no controller catches that: at each
#: single support's start of the unpushed walk, a sideways CoM velocity error of at most about
#: 0.25 m/s either way leaves a capture point that a ZMP inside the soles can still bring to rest
#: (:func:`mpcwalk.com.viability.recoverable_velocity_errors`, the LIPM viability bound, which
#: ignores the QP's finite horizon and acceleration bound; tests/test_viability.py checks it on
#: this walk). The QP, with those limits, catches 0.2 m/s at every single support; at 0.205 m/s
#: a cycle is infeasible (DAQP_INFEASIBLE), towards the swing foot or outwards alike. So the walk
#: uses 0.2 m/s, towards the swing foot.
PUSH_SPEED = 0.2


@dataclass(frozen=True)
class ConstrainedWalk:
    """A walk on which the QP's constraints bind, for the benchmarks and the cross-checks.

    Attributes:
        name: Case name (``qp cycle warm (daqp, NAME)`` in ``mpcwalk bench``).
        params: Walking parameters.
        qp_params: The QP settings (solver set by the caller).
        reference: The ZMP reference.
        pushes: ``{sample: (dvx, dvy)}`` CoM velocity errors [m/s] added to the state of the
            cycle starting at that sample.
        note: What the walk is.
    """

    name: str
    params: WalkingParameters
    qp_params: object
    reference: object
    pushes: dict
    note: str


def pushed_walk() -> ConstrainedWalk:
    """The seed's straight walk with a sideways CoM velocity error at every single support's start.

    :data:`PUSH_SPEED` (0.2 m/s; issue 10's 0.3 m/s cannot be caught with fixed footsteps). The
    error points away from the support foot, towards the swing foot, so the ZMP has to reach
    the support sole's inner edge to catch it. The walk is the seed's straight one (14 steps of
    0.2 m, :func:`~mpcwalk.com.pipeline.straight_steps`) at :func:`bench_parameters`' timing:
    the default walk's 4 single supports fill only 2.8 of its 6.9 s, and a push binds the
    constraints for about half a step.
    """
    from ..com.mpc import QpParameters
    from ..com.pipeline import straight_steps

    params = bench_parameters()
    plan = stepseq(steps_as_triples([float(v) for v in straight_steps().split()]), params=params)
    reference = zmp_reference(plan, params)
    pushes = {}
    for phase in reference.schedule.phases:
        if phase.support_side is not None:  # a single support
            side = 1.0 if phase.support_side.value == "right" else -1.0  # towards the swing foot
            pushes[phase.start_sample] = (0.0, side * PUSH_SPEED)
    return ConstrainedWalk("pushed", params, QpParameters(), reference, pushes,
                           f"seed's straight walk, {PUSH_SPEED:g} m/s sideways CoM velocity error "
                           "at the start of every single support")


def seed_timing_walk() -> ConstrainedWalk:
    """The seed's 0.02 s double support at a 0.02 s QP period, on wide turning steps.

    The footsteps of :func:`~mpcwalk.com.qp.examples.example_violating_plan` (0.4 m wide, 0.3 rad
    turns, 0.6 s single support), on which preview control's ZMP leaves the soles; the QP
    settings are the command line's for this timing (:func:`automatic_qp_parameters`).
    """
    from ..com.pipeline import automatic_qp_parameters
    from ..com.qp.examples import example_violating_plan

    plan, params = example_violating_plan()
    reference = zmp_reference(plan, params)
    qp_params, _ = automatic_qp_parameters(params)
    return ConstrainedWalk("seed timing", params, qp_params, reference, {},
                           f"seed's {params.double_support_time:g} s double support, QP period "
                           f"{qp_params.period:g} s")


def constrained_walks() -> list[ConstrainedWalk]:
    """The walks of the constrained benchmark cases of :class:`~mpcwalk.com.mpc.QpWalkingMpc`.

    The velocity-driven walk (issue 12) is another controller: ``mpcwalk bench`` times it in its
    own cases (:func:`mpcwalk.bench.velocity.velocity_cases`).
    """
    return [pushed_walk(), seed_timing_walk()]


def run_walk(mpc, walk: ConstrainedWalk, record=None):
    """Run ``mpc`` over the walk's reference, applying its pushes; ``record(state, output)`` each cycle.

    Returns:
        The list of cycle outputs.
    """
    from dataclasses import replace

    import numpy as np

    state, outputs = mpc.initial_state(walk.reference.zmp[0]), []
    mpc.reset()
    while state.sample < walk.reference.sample_count:
        push = walk.pushes.get(state.sample)
        if push is not None:
            com = state.com_state.copy()
            com[1] += np.asarray(push)
            state = replace(state, com_state=com)
        output = mpc.cycle(state, walk.reference)
        if record is not None:
            record(state, output)
        outputs.append(output)
        state = output.state
    return outputs
