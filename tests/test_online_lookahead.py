"""A change every step limit accepts but that leaves the QP without a solution is refused.

The sequence below was found by hypothesis (``test_online_property``): sideways steps of 0.375
and 0.4375 m, then one of 0.25 m appended at t = 4.2 s. Without the look-ahead the walker takes
the last one and its QP has no solution on any back end (DAQP warm and cold, proxsuite) at
t = 4.4 s; with it the change is refused when it is made, and the walk goes on, to its end,
with its ZMP inside the feet (checked here with the test's own polygon distances).
"""

import numpy as np
import pytest

from mpcwalk.com.mpc import QpParameters, QpWalkingMpc
from mpcwalk.com.online import OnlineWalker, PreviewStreaming
from mpcwalk.com.preview import PreviewController, compute_gains
from mpcwalk.errors import FootstepError, NoSolutionFound
from mpcwalk.steps.footsteps import stepseq

from .test_online_property import LEAD_TIME, MARGIN, PARAMS, START, zmp_margin_recorder

#: (lateral distance away from the last support [m], cycles walked before appending it)
CHANGES = ((0.375, 20), (0.4375, 7), (0.25, 15))


def _walker(look_ahead, margins=None):
    qp = QpWalkingMpc(PARAMS, QpParameters(cost="herdt", jerk_weight=1e-3, zmp_margin=MARGIN))
    walker = OnlineWalker(qp, stepseq(START, PARAMS), PARAMS, lead_time=LEAD_TIME,
                          look_ahead=look_ahead,
                          on_cycle=None if margins is None else zmp_margin_recorder(margins, lambda: walker))
    return walker


def _next_step(walker, lateral):
    previous = walker.rolling.support(walker.rolling.support_count - 1)
    side = previous.side.other
    return previous.relative(0.0, side.sign * lateral, 0.0, side)


def test_without_look_ahead_the_walk_has_no_solution():
    walker = _walker(look_ahead=False)
    for lateral, cycles in CHANGES:
        walker.advance(cycles)
        walker.append([_next_step(walker, lateral)])
    with pytest.raises(NoSolutionFound) as caught:
        walker.run_to_end()
    assert "daqp" in str(caught.value) and "proxsuite" in str(caught.value)
    assert walker.sample * PARAMS.sampling_period == pytest.approx(4.4)  # where the refusal says


def test_the_look_ahead_refuses_it_and_the_walk_goes_on_inside_the_feet():
    margins = []
    walker = _walker(look_ahead=True, margins=margins)
    for lateral, cycles in CHANGES[:-1]:
        walker.advance(cycles)
        walker.append([_next_step(walker, lateral)])
    lateral, cycles = CHANGES[-1]
    walker.advance(cycles)
    step = _next_step(walker, lateral)
    count, reference = walker.rolling.support_count, walker.reference
    for attempt in (walker.check_change, walker.append):
        args = ([step], count) if attempt is walker.check_change else ([step],)
        with pytest.raises(FootstepError) as caught:
            attempt(*args)
        assert caught.value.step_index == count
        assert "no solution at t = 4.400 s" in str(caught.value)
        assert isinstance(caught.value.__cause__, NoSolutionFound)
        assert walker.reference is reference and walker.rolling.support_count == count
    walker.run_to_end()
    assert margins and min(margins) >= MARGIN - 1e-5


def test_the_look_ahead_leaves_the_walk_as_it_is():
    """An accepted check changes nothing, and the walk with look-ahead and a check before every
    change is the walk without either, sample for sample (the twin's warm starts are its own)."""
    walks = []
    for look_ahead, check in ((False, False), (True, True)):
        walker = _walker(look_ahead=look_ahead)
        for lateral, cycles in CHANGES[:-1]:
            walker.advance(cycles)
            step, count = _next_step(walker, lateral), walker.rolling.support_count
            if check:
                reference = walker.reference
                walker.check_change([step], count)
                assert walker.reference is reference and walker.rolling.support_count == count
            walker.append([step])
            assert walker.rolling.support(count) == step
        walks.append(walker.run_to_end())
    plain, checked = walks
    assert np.array_equal(plain.com_position, checked.com_position)


def test_preview_control_has_no_twin():
    gains = compute_gains(PARAMS.com_height, PARAMS.sampling_period, PARAMS.preview_time)
    walker = OnlineWalker(PreviewStreaming(PreviewController(gains)), stepseq(START, PARAMS), PARAMS)
    assert walker.twin is None
    walker.advance(3)
    walker.append([_next_step(walker, 0.2)])
    assert np.isfinite(walker.run_to_end().com_position).all()
