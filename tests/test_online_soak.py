"""Online walking for a long time: memory does not grow, a change costs the same late as early."""

import math
import tracemalloc

import numpy as np
import pytest

from mpcwalk.com.history import FullHistory, NoHistory, RingHistory
from mpcwalk.com.mpc import QpParameters, QpWalkingMpc
from mpcwalk.com.online import OnlineWalker, PreviewStreaming
from mpcwalk.com.preview import PreviewController, compute_gains
from mpcwalk.errors import MpcwalkError
from mpcwalk.params import WalkingParameters
from mpcwalk.steps.footsteps import stepseq
from mpcwalk.steps.reference import zmp_reference

PARAMS = WalkingParameters(single_support_time=0.7, double_support_time=0.1, final_phase_time=1.0)
START = [(0, 0.095, 0), (0.15, -0.19, 4), (0.15, 0.19, 4)]


def _generator(name, solver="proxsuite"):
    if name == "preview":
        gains = compute_gains(PARAMS.com_height, PARAMS.sampling_period, PARAMS.preview_time)
        return PreviewStreaming(PreviewController(gains))
    return QpWalkingMpc(PARAMS, QpParameters(cost="herdt", jerk_weight=1e-3, zmp_margin=0.02,
                                             solver=solver))


def _next_step(last):
    """0.15 m forward, turning 4 degrees: the robot walks in circles."""
    side = last.side.other
    return last.relative(0.15, side.sign * PARAMS.feet_spacing, math.radians(4.0), side)


def _keep_planned(walker, lookahead=3):
    """Append one step when fewer than ``lookahead`` supports are open; whether it did."""
    rolling = walker.rolling
    if rolling.support_count - walker.first_open_support() >= lookahead:
        return False
    walker.append([_next_step(rolling.support(rolling.support_count - 1))])
    return True


@pytest.mark.parametrize("name", ["preview", "qp"])
def test_twenty_thousand_cycles_with_steps_appended_keep_memory_flat(name):
    # The QP with the direct daqp back end, the fastest here (the soak is about memory).
    walker = OnlineWalker(_generator(name, "daqp-direct"), stepseq(START, PARAMS), PARAMS)
    traced = []
    try:  # traced from cycle 2,500: by cycle 5,000 the 10 s ring holds only traced objects
        for cycle in range(20_000):
            if cycle == 2_500:
                tracemalloc.start()
            _keep_planned(walker)
            walker.advance()
            if cycle + 1 in (5_000, 20_000):
                traced.append(tracemalloc.get_traced_memory()[0])
    finally:
        tracemalloc.stop()
    before, after = traced
    assert walker.cycle_count == 20_000 and not walker.finished
    assert walker.rolling.support_count > 100  # it did walk and append all along
    assert after - before < 1_000_000, f"traced memory grew by {(after - before) / 1e3:.0f} kB"
    # The ring holds the last 10 s, in order, and they are the last samples walked.
    trajectory = walker.trajectory()
    assert trajectory.sample_count == 2000
    np.testing.assert_allclose(np.diff(trajectory.time), PARAMS.sampling_period, atol=1e-9)
    assert math.isclose(trajectory.time[-1], (walker.sample - 1) * PARAMS.sampling_period)
    assert math.isclose(walker.reference.time[0], walker.reference.first_sample * PARAMS.sampling_period)


def _change_counts(walker):
    """Reference samples and QP table work of one append, on the walker's QP."""
    _keep_planned(walker, lookahead=10**6)  # append whatever is open
    rolling, qp = walker.rolling, walker.generator
    walker.advance()  # the first cycle after it reads the new reference
    layout = qp._layout
    return {"samples": rolling.rebuilt_samples, "phases": rolling.rebuilt_phases,
            "halfplanes": layout.rebuilt_phases, "bound_cycles": layout.bound_cycles,
            "window_samples": walker.reference.sample_count}


def test_the_work_of_an_append_does_not_depend_on_the_walks_length():
    walker = OnlineWalker(_generator("qp"), stepseq(START, PARAMS), PARAMS)
    counts = []
    for target in (10, 300):
        while walker.rolling.support_count < target:
            _keep_planned(walker)
            walker.advance()
        for _ in range(20):  # into the same phase of the step pattern
            if walker.reference.schedule.phases[0].kind.value == "single":
                break
            walker.advance()
        counts.append(_change_counts(walker))
    early, late = counts
    # Sampled again: the closing shift and hold replaced by one step (0.1 + 0.7 s) and a new
    # closing shift and hold (0.1 + 1.0 s) at 5 ms: 380 samples, 4 phases, at step 10 and 300.
    assert early["samples"] == late["samples"] == (20 + 140 + 20 + 200)
    assert early["phases"] == late["phases"] == 4
    assert early["halfplanes"] == late["halfplanes"] == 4
    assert early["bound_cycles"] == late["bound_cycles"] > 0
    assert early["window_samples"] == late["window_samples"]
    # Dropping a walked phase rebuilds nothing.
    while not walker.rolling.forget_before(walker.sample + 1000):
        walker.advance()
    assert walker.rolling.rebuilt_samples == 0


def test_rolling_window_walks_the_offline_reference():
    """Forgetting walked phases and appending one step at a time gives the offline reference."""
    walker = OnlineWalker(_generator("preview"), stepseq(START, PARAMS), PARAMS, history=FullHistory())
    for _ in range(1200):
        _keep_planned(walker)
        walker.advance()
    full = stepseq(START, PARAMS)
    while len(full.supports) < walker.rolling.support_count:
        full = type(full)(full.left_start, full.right_start,
                          full.supports + (_next_step(full.supports[-1]),))
    trajectory = walker.run_to_end()
    offline = zmp_reference(full, PARAMS)
    assert trajectory.sample_count == offline.sample_count
    for mine, theirs in ((trajectory.zmp_reference, offline.zmp), (trajectory.left_foot, offline.left_foot),
                         (trajectory.right_foot, offline.right_foot)):
        np.testing.assert_allclose(mine, theirs, atol=1e-12)
    assert list(trajectory.support) == list(offline.support)


def test_histories():
    seen = []
    walker = OnlineWalker(_generator("preview"), stepseq(START, PARAMS), PARAMS,
                          history=NoHistory(), on_cycle=seen.append)
    walker.advance(50)
    assert [r.first_sample for r in seen] == list(range(50))
    with pytest.raises(MpcwalkError, match="keeps no samples"):
        walker.trajectory()
    ring = RingHistory(0.1, PARAMS.sampling_period)
    walker = OnlineWalker(_generator("preview"), stepseq(START, PARAMS), PARAMS, history=ring)
    walker.advance(55)
    trajectory = walker.trajectory()
    assert trajectory.sample_count == 20
    np.testing.assert_allclose(trajectory.time, np.arange(35, 55) * PARAMS.sampling_period)
    with pytest.raises(MpcwalkError):
        RingHistory(0.0, PARAMS.sampling_period)
