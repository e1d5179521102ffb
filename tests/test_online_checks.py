"""Every change to a walking plan is checked; trajectories, gains and references must match."""

import math

import numpy as np
import pytest

from mpcwalk.com.consistency import check_trajectory_matches
from mpcwalk.com.mpc import QpParameters, QpWalkingMpc, zmp_margin
from mpcwalk.com.online import OnlineWalker, PreviewStreaming, run_generator
from mpcwalk.com.preview import PreviewController, compute_gains
from mpcwalk.errors import FootstepError, ReferenceMismatch
from mpcwalk.params import FeasibilityLimits, WalkingParameters
from mpcwalk.steps.footsteps import Side, stepseq
from mpcwalk.steps.reference import zmp_reference
from mpcwalk.steps.rolling import check_continuation

PARAMS = WalkingParameters(single_support_time=0.7, double_support_time=0.1, final_phase_time=1.0)
LIMITS = FeasibilityLimits()
ISSUE_PLAN = stepseq([(0, .095, 0), (.2, -.19, 0), (.2, .19, 0), (0, -.19, 0)], PARAMS)


def _generator(name):
    if name == "preview":
        gains = compute_gains(PARAMS.com_height, PARAMS.sampling_period, PARAMS.preview_time)
        return PreviewStreaming(PreviewController(gains))
    return QpWalkingMpc(PARAMS, QpParameters(cost="herdt", jerk_weight=1e-3, zmp_margin=0.02))


def _bad_steps(last):
    """A 10 m step (the issue's), a crossing step and a 170 degree turn after ``last``."""
    other = last.side.other
    return {
        "10 m": last.relative(10.0, -0.19 * last.side.sign, 0.0, other),
        "issue": last.relative(10.0, -0.19, 0.0, other),
        "crossing": last.relative(0.1, 0.19 * last.side.sign, 0.0, other),
        "turn": last.relative(0.0, 0.19 * other.sign, math.radians(170.0), other),
    }


@pytest.mark.parametrize("name", ["preview", "qp"])
def test_the_issue_reproduction_is_refused_and_the_old_plan_walked(name):
    walker = OnlineWalker(_generator(name), ISSUE_PLAN, PARAMS)
    walker.advance_to(2.0)
    count = walker.rolling.support_count
    last = walker.rolling.support(count - 1)
    for label, step in _bad_steps(last).items():
        with pytest.raises(FootstepError) as caught:
            walker.append([step])
        assert caught.value.step_index == count, label
        with pytest.raises(FootstepError):
            walker.check_change([step], count)
    # Replacing the first open support by a step crossing the support under way.
    first = walker.first_open_support()
    under_way = walker.rolling.support(first - 1)
    crossing = under_way.relative(0.2, 0.19 * under_way.side.sign, 0.0, under_way.side.other)
    with pytest.raises(FootstepError, match="crossing") as caught:
        walker.replace([crossing])
    assert caught.value.step_index == first
    with pytest.raises(FootstepError, match="too long") as caught:
        walker.apply_command(":stepseq 0.2 0.19 0  10 -0.19 0")
    assert caught.value.step_index == count + 1  # the second new step, as a walk index
    # The old plan is walked to its end, as if nothing had been tried.
    assert walker.plan.supports == ISSUE_PLAN.supports[walker.support_offset:]
    trajectory = walker.run_to_end()
    offline = run_generator(_generator(name), zmp_reference(ISSUE_PLAN, PARAMS))
    tail = trajectory.sample_count
    np.testing.assert_allclose(trajectory.com_position, offline.com_position[-tail:], atol=1e-9)
    assert np.abs(trajectory.com_acceleration).max() < 3.0


def test_feasible_changes_are_accepted_and_named_steps_continue_from_the_support_under_way():
    walker = OnlineWalker(_generator("preview"), ISSUE_PLAN, PARAMS)
    walker.advance_to(2.0)
    first = walker.first_open_support()
    under_way = walker.rolling.support(first - 1)
    new = under_way.relative(0.15, 0.19 * under_way.side.other.sign, 0.1, under_way.side.other)
    walker.check_change([new])  # nothing changes
    assert walker.rolling.support(first) == ISSUE_PLAN.supports[first]
    walker.replace([new])
    assert walker.rolling.support(first) == new
    assert walker.rolling.support_count == first + 1


def test_check_continuation_names_the_walk_index_and_checks_sides():
    plan = ISSUE_PLAN
    last = plan.supports[-1]
    good = last.relative(0.2, 0.19 * last.side.other.sign, 0.0, last.side.other)
    check_continuation(last, [good], 7, PARAMS, LIMITS)
    with pytest.raises(FootstepError, match="alternate") as caught:
        check_continuation(last, [good, good], 7, PARAMS, LIMITS)
    assert caught.value.step_index == 8
    same_side = last.relative(0.2, 0.19, 0.0, last.side)
    with pytest.raises(FootstepError) as caught:
        check_continuation(last, [same_side], 3, PARAMS, LIMITS)
    assert caught.value.step_index == 3
    assert Side.LEFT.other is Side.RIGHT


def test_zmp_margin_refuses_a_reference_of_another_length():
    reference = zmp_reference(ISSUE_PLAN, PARAMS)
    trajectory = PreviewController(compute_gains()).run(reference)
    longer = zmp_reference(stepseq([(0, .095, 0), (.2, -.19, 0), (.2, .19, 0), (.2, -.19, 0),
                                    (0, .19, 0)], PARAMS), PARAMS)
    shorter = zmp_reference(stepseq([(0, .095, 0), (0, -.19, 0)], PARAMS), PARAMS)
    for other in (longer, shorter):
        with pytest.raises(ReferenceMismatch, match="sample_count"):
            zmp_margin(trajectory, other)
    assert zmp_margin(trajectory, reference).shape == (reference.sample_count,)


def test_a_reference_sampled_at_another_period_than_the_gains_is_refused():
    coarse = WalkingParameters(sampling_period=0.01, single_support_time=0.7,
                               double_support_time=0.1, final_phase_time=1.0)
    reference = zmp_reference(stepseq([(0, .095, 0), (.2, -.19, 0), (0, .19, 0)], coarse), coarse)
    controller = PreviewController(compute_gains(sampling_period=0.005))
    with pytest.raises(ReferenceMismatch, match="sampling_period") as caught:
        controller.run(reference)
    assert caught.value.expected == 0.005 and caught.value.got == 0.01
    with pytest.raises(ReferenceMismatch, match="sampling_period"):
        run_generator(PreviewStreaming(controller), reference)
    heavy = WalkingParameters(gravity=9.0)
    with pytest.raises(ReferenceMismatch, match="gravity"):
        controller.run(zmp_reference(stepseq([(0, .095, 0), (0, -.19, 0)], heavy), heavy))


def test_a_trajectory_of_another_model_or_start_is_refused():
    reference = zmp_reference(ISSUE_PLAN, PARAMS)
    trajectory = PreviewController(compute_gains()).run(reference)
    other = zmp_reference(ISSUE_PLAN, WalkingParameters(com_height=0.7, single_support_time=0.7,
                                                        double_support_time=0.1,
                                                        final_phase_time=1.0))
    with pytest.raises(ReferenceMismatch, match="com_height"):
        check_trajectory_matches(trajectory, other)


def test_a_change_within_the_lead_time_is_refused_as_too_late():
    closing = 320 + 3 * (20 + 140)  # initial phase (the 1.6 s preview time), three steps
    lead = 0.5  # [s], 100 samples
    for sample, accepted in ((closing - 100, True), (closing - 99, False)):
        walker = OnlineWalker(_generator("preview"), ISSUE_PLAN, PARAMS, lead_time=lead)
        assert walker.reference.schedule.phases[-2].start_sample == closing
        walker.advance(sample)
        last = walker.rolling.support(walker.rolling.support_count - 1)
        step = last.relative(0.2, 0.19 * last.side.other.sign, 0.0, last.side.other)
        if accepted:
            walker.append([step])
            assert walker.rolling.support_count == len(ISSUE_PLAN.supports) + 1
        else:
            before = walker.reference
            with pytest.raises(FootstepError, match="too late"):
                walker.append([step])
            assert walker.reference is before
