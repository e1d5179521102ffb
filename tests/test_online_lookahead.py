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

from .test_online_property import LEAD_TIME, MARGIN, PARAMS, START, _inside

#: (lateral distance away from the last support [m], cycles walked before appending it)
CHANGES = ((0.375, 20), (0.4375, 7), (0.25, 15))


def _walker(look_ahead, margins=None):
    def check_zmp(record):
        reference = walker.reference
        zmp = record.com_states[:, 0] - PARAMS.zmp_to_com_ratio * record.com_states[:, 2]
        for point, sample in zip(zmp, range(record.first_sample, record.first_sample + len(zmp))):
            margins.append(_inside(point, reference.polygon(sample - reference.first_sample)))

    qp = QpWalkingMpc(PARAMS, QpParameters(cost="herdt", jerk_weight=1e-3, zmp_margin=MARGIN))
    walker = OnlineWalker(qp, stepseq(START, PARAMS), PARAMS, lead_time=LEAD_TIME,
                          look_ahead=look_ahead, on_cycle=None if margins is None else check_zmp)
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


def test_an_accepted_check_changes_nothing_and_the_twin_is_its_own():
    walker = _walker(look_ahead=True)
    walker.advance(CHANGES[0][1])
    reference, count = walker.reference, walker.rolling.support_count
    step = _next_step(walker, CHANGES[0][0])
    walker.check_change([step], count)
    assert walker.reference is reference and walker.rolling.support_count == count
    assert walker.twin is not walker.generator and walker.twin.qp_params == walker.generator.qp_params
    walker.append([step])
    assert walker.rolling.support(count) == step


def test_preview_control_has_no_twin():
    gains = compute_gains(PARAMS.com_height, PARAMS.sampling_period, PARAMS.preview_time)
    walker = OnlineWalker(PreviewStreaming(PreviewController(gains)), stepseq(START, PARAMS), PARAMS)
    assert walker.twin is None
    walker.advance(3)
    walker.append([_next_step(walker, 0.2)])
    assert np.isfinite(walker.run_to_end().com_position).all()
