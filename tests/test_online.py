"""Online walking: footsteps appended or replaced while the robot walks."""

import numpy as np
import pytest

from mpcwalk.com.history import FullHistory
from mpcwalk.com.mpc import QpParameters, QpWalkingMpc, example_plan, zmp_margin
from mpcwalk.com.online import OnlineWalker, PreviewStreaming, run_generator
from mpcwalk.com.preview import PreviewController, compute_gains
from mpcwalk.errors import CommandError, FootstepError
from mpcwalk.params import WalkingParameters
from mpcwalk.steps.footsteps import FootstepPlan, Side
from mpcwalk.steps.reference import zmp_reference
from mpcwalk.trajectory import WalkTrajectory

ALIGNED = WalkingParameters(single_support_time=0.7, double_support_time=0.1, final_phase_time=1.0)
FULL = example_plan(4, 0.2, 0.15, params=ALIGNED)  # supports: standing right, 4 landings, closing


def _prefix(count):
    return FootstepPlan(FULL.left_start, FULL.right_start, FULL.supports[:count])


def _generators():
    gains = compute_gains(ALIGNED.com_height, ALIGNED.sampling_period, ALIGNED.preview_time)
    return {
        "preview": lambda: PreviewStreaming(PreviewController(gains)),
        "qp": lambda: QpWalkingMpc(ALIGNED, QpParameters(cost="herdt", jerk_weight=1e-3,
                                                         zmp_margin=0.02)),
    }


@pytest.mark.parametrize("name", ["preview", "qp"])
def test_steps_appended_before_they_are_seen_give_the_offline_walk(name):
    make = _generators()[name]
    offline = run_generator(make(), zmp_reference(FULL, ALIGNED))
    walker = OnlineWalker(make(), _prefix(3), ALIGNED, history=FullHistory())
    walker.advance_to(1.5)  # the end of the short plan is not in the 1.6 s window yet
    walker.append(FULL.supports[3:])
    online = walker.run_to_end()
    assert isinstance(online, WalkTrajectory) and online.generator == offline.generator
    assert online.sample_count == offline.sample_count
    np.testing.assert_allclose(online.com_position, offline.com_position, atol=1e-9)
    assert len(online.diagnostics["cycle_times"]) == len(offline.diagnostics["cycle_times"])


@pytest.mark.parametrize("name", ["preview", "qp"])
def test_replacing_a_future_step_replans_from_the_current_state(name):
    make = _generators()[name]
    original = run_generator(make(), zmp_reference(FULL, ALIGNED))
    walker = OnlineWalker(make(), FULL, ALIGNED, history=FullHistory())
    walker.advance_to(2.0)  # in the first single support
    changed_at = walker.sample
    first_open = walker.first_open_support()
    assert first_open == 2  # supports[1] is landing now, supports[2] has not started
    new_step = FULL.supports[1].relative(0.1, -0.25, -0.2, Side.RIGHT)
    closing = new_step.relative(0.0, ALIGNED.feet_spacing, 0.0, Side.LEFT)
    walker.replace([new_step, closing])
    assert walker.rolling.support(2) == new_step
    trajectory = walker.run_to_end()
    # The past is untouched, the future follows the new footsteps.
    np.testing.assert_allclose(trajectory.com_position[:changed_at],
                               original.com_position[:changed_at], atol=1e-12)
    assert np.allclose(trajectory.right_foot[-1, [0, 1, 5]], [new_step.x, new_step.y, new_step.yaw])
    # The walked reference is the offline reference of the new plan.
    offline = zmp_reference(FootstepPlan(FULL.left_start, FULL.right_start,
                                         FULL.supports[:2] + (new_step, closing)), ALIGNED)
    np.testing.assert_allclose(trajectory.zmp_reference, offline.zmp, atol=1e-12)
    np.testing.assert_allclose(trajectory.right_foot, offline.right_foot, atol=1e-12)
    if name == "qp":
        assert zmp_margin(trajectory, offline).min() >= 0.02 - 1e-6


def test_started_steps_cannot_change():
    walker = OnlineWalker(_generators()["preview"](), FULL, ALIGNED)
    walker.advance_to(2.0)
    moved = FULL.supports[1].relative(0.05, 0.0, 0.0, Side.LEFT)
    with pytest.raises(FootstepError, match="already under way"):
        walker.replace([moved, *FULL.supports[2:]], first_index=1)
    assert walker.plan.supports == FULL.supports[walker.support_offset:]  # unchanged


def test_text_commands_go_to_the_stack():
    walker = OnlineWalker(_generators()["qp"](), _prefix(3), ALIGNED)
    walker.advance(5)
    before = len(walker.plan.supports)
    walker.apply_command(":stepseq 0.2 0.19 10 0.2 -0.19 0")
    supports = walker.plan.supports
    assert len(supports) == before + 2
    # A turning step: heading + 10 deg, then (0.2, 0.19) in the NEW foot's frame (by hand).
    last, yaw = supports[before - 1], supports[before - 1].yaw + np.radians(10)
    expected = [last.x + 0.2 * np.cos(yaw) - 0.19 * np.sin(yaw),
                last.y + 0.2 * np.sin(yaw) + 0.19 * np.cos(yaw), yaw]
    np.testing.assert_allclose([supports[before].x, supports[before].y, supports[before].yaw],
                               expected, atol=1e-12)
    walker.apply_command(":lastsupport")
    walker.apply_command(":finish")
    with pytest.raises(CommandError):
        walker.apply_command(":comheight 0.7")
    trajectory = walker.run_to_end()
    assert set(trajectory.diagnostics["statuses"]) <= {"unconstrained", "DAQP_SOLVED"}
