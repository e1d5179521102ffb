"""The LIPM viability bound (mpcwalk.com.viability) and the pushed benchmark walk it explains."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

from mpcwalk.bench.walks import PUSH_SPEED, ConstrainedWalk, pushed_walk, run_walk
from mpcwalk.com.mpc import QpWalkingMpc
from mpcwalk.com.viability import capture_interval, recoverable_velocity_errors
from mpcwalk.errors import NoSolutionFound, ParameterError

WALK = pushed_walk()
REFERENCE = WALK.reference
PARAMS = WALK.params
OMEGA = math.sqrt(PARAMS.gravity / PARAMS.com_height)
PERIOD = PARAMS.sampling_period


def extent(time: float, column: int) -> tuple[float, float]:
    """The support polygon's extent along ``column`` at ``time``: sample ``k`` holds over
    ``[k T, (k + 1) T)``, the last one for ever."""
    k = min(max(int(math.floor(time / PERIOD + 1e-9)), 0), REFERENCE.sample_count - 1)
    polygon = REFERENCE.polygon(k)
    return float(polygon[:, column].min()), float(polygon[:, column].max())


def quadrature_interval(sample: int, column: int) -> tuple[float, float]:
    """The same integral by scipy's quadrature over the sampled supports, plus the held tail."""
    t0 = REFERENCE.time[sample]
    t_end = REFERENCE.sample_count * PERIOD
    breaks = list(np.arange(0.0, t_end - t0, 0.05))
    bounds = []
    for which in (0, 1):
        value, _ = quad(lambda s, which=which: OMEGA * math.exp(-OMEGA * s) * extent(t0 + s, column)[which],
                        0.0, t_end - t0, points=breaks, limit=2000, epsabs=1e-12)
        value += math.exp(-OMEGA * (t_end - t0)) * extent(t_end, column)[which]
        bounds.append(value)
    return bounds[0], bounds[1]


def single_support_starts() -> list[int]:
    return sorted(WALK.pushes)


def test_held_support_gives_its_own_extent():
    """At the last sample the final double support is held for ever: the interval is its extent."""
    last = REFERENCE.sample_count - 1
    polygon = REFERENCE.polygon(last)
    for axis, column in (("x", 0), ("y", 1)):
        low, high = capture_interval(REFERENCE, last, axis, OMEGA)
        assert low == pytest.approx(polygon[:, column].min(), abs=1e-12)
        assert high == pytest.approx(polygon[:, column].max(), abs=1e-12)


@pytest.mark.parametrize("sample", [0, single_support_starts()[0], single_support_starts()[3] + 37, 2000])
def test_closed_form_matches_quadrature(sample):
    for axis, column in (("x", 0), ("y", 1)):
        assert capture_interval(REFERENCE, sample, axis, OMEGA) == pytest.approx(
            quadrature_interval(sample, column), abs=1e-7)


def test_bound_separates_bounded_from_diverging_motion():
    """With the ZMP on the upper extent at every instant, a capture point starting on the bound
    rides the bound (explicit LIPM rollout with scipy's integrator, compared with the bound at
    later samples), and one 1 mm beyond it runs away by e^(omega t)."""
    sample = single_support_starts()[2]
    t0 = REFERENCE.time[sample]
    _, high = capture_interval(REFERENCE, sample, "y", OMEGA)
    duration = 2.0  # e^(omega 2 s) ~ 1e3: long enough to diverge, short enough for rounding
    checks = np.arange(0, int(round(duration / PERIOD)) + 1, 20)

    def rollout(xi0):
        solution = solve_ivp(lambda s, xi: OMEGA * (xi - extent(t0 + s, 1)[1]), (0.0, duration), [xi0],
                             t_eval=checks * PERIOD, max_step=PERIOD / 4, rtol=1e-11, atol=1e-13)
        return solution.y[0]

    on_bound = [capture_interval(REFERENCE, sample + i, "y", OMEGA)[1] for i in checks]
    np.testing.assert_allclose(rollout(high), on_bound, atol=1e-6)
    beyond = rollout(high + 1e-3) - np.asarray(on_bound)
    np.testing.assert_allclose(beyond, 1e-3 * np.exp(OMEGA * checks * PERIOD), rtol=1e-3)


def unpushed_states() -> dict[int, np.ndarray]:
    states = {}
    quiet = ConstrainedWalk("quiet", PARAMS, WALK.qp_params, REFERENCE, {}, "")

    def record(state, _output):
        if state.sample in WALK.pushes:
            states[state.sample] = state.com_state.copy()

    run_walk(QpWalkingMpc(PARAMS, WALK.qp_params), quiet, record)
    return states


def test_issue_push_is_beyond_every_controller_and_the_benchmark_push_within():
    """At every single support's start the walk catches less than 0.3 m/s sideways either way
    (so no controller can, on these footsteps) and more than the benchmark's push."""
    states = unpushed_states()
    assert sorted(states) == single_support_starts()
    for sample, com in states.items():
        towards_negative, towards_positive = recoverable_velocity_errors(
            REFERENCE, sample, "y", OMEGA, com[0, 1], com[1, 1])
        assert PUSH_SPEED < min(towards_negative, towards_positive)
        assert max(towards_negative, towards_positive) < 0.3


def test_qp_cannot_catch_the_issue_push_and_binds_on_the_benchmark_walk():
    first = single_support_starts()[0]
    harder = ConstrainedWalk("harder", PARAMS, WALK.qp_params, REFERENCE,
                             {first: tuple(0.3 / PUSH_SPEED * np.asarray(WALK.pushes[first]))}, "")
    with pytest.raises(NoSolutionFound):
        run_walk(QpWalkingMpc(PARAMS, WALK.qp_params), harder)
    outputs = run_walk(QpWalkingMpc(PARAMS, WALK.qp_params), WALK)
    constrained = np.mean([output.status != "unconstrained" for output in outputs])
    assert constrained >= 0.30  # issue 10: constraints bind in at least 30 % of the cycles


def test_parameter_errors():
    with pytest.raises(ParameterError, match="axis"):
        capture_interval(REFERENCE, 0, "z", OMEGA)
    with pytest.raises(ParameterError, match="omega"):
        capture_interval(REFERENCE, 0, "x", 0.0)
    with pytest.raises(ParameterError, match="sample"):
        capture_interval(REFERENCE, REFERENCE.sample_count, "x", OMEGA)
    assert isinstance(ParameterError("x", 1, "y"), ValueError)
