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
