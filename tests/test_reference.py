"""ZMP reference, support phases and foot trajectories."""

from dataclasses import replace

import numpy as np
import pytest

from mpcwalk.errors import ParameterError
from mpcwalk.geometry import signed_distance_inside
from mpcwalk.params import WalkingParameters
from mpcwalk.steps.reference import zmp_reference
from mpcwalk.steps.schedule import PhaseKind, build_schedule

from .cases import seed_corrected_plan, turning_plan


def test_phase_sequence_and_durations():
    plan = seed_corrected_plan()
    params = WalkingParameters()
    schedule = build_schedule(plan, params)
    kinds = [phase.kind for phase in schedule.phases]
    steps = plan.step_count
    assert kinds == [PhaseKind.INITIAL] + [PhaseKind.DOUBLE, PhaseKind.SINGLE] * steps + [
        PhaseKind.DOUBLE, PhaseKind.FINAL]
    expected = params.preview_time + steps * 0.8 + 0.02 + params.final_phase_time
    assert schedule.duration == pytest.approx(expected, abs=1e-12)
    for before, after in zip(schedule.phases, schedule.phases[1:]):
        assert after.start_sample == before.end_sample


def test_zmp_reference_inside_polygons_and_at_foot_centres():
    plan = turning_plan()
    reference = zmp_reference(plan)
    for k in range(reference.sample_count):
        assert signed_distance_inside(reference.zmp[k], reference.polygon(k)) >= -1e-12
    for phase in reference.schedule.phases:
        if phase.kind is PhaseKind.SINGLE:
            held = reference.zmp[phase.start_sample : phase.end_sample]
            foot = reference.left_foot if phase.support_side.value == "left" else reference.right_foot
            np.testing.assert_allclose(held, foot[phase.start_sample : phase.end_sample, :2], atol=1e-12)
    # Initial phase under the CoM (midpoint of the feet), final phase midway between the last feet.
    np.testing.assert_allclose(reference.zmp[0], plan.initial_com_xy, atol=1e-12)
    left, right = plan.final_feet()
    np.testing.assert_allclose(reference.zmp[-1], 0.5 * (left.position + right.position), atol=1e-12)


def test_double_support_polygon_is_hull_of_both_soles():
    reference = zmp_reference(turning_plan())
    params = reference.params
    for phase in reference.schedule.phases:
        corners = np.vstack([phase.left_foot.sole(params.foot_length, params.foot_width),
                             phase.right_foot.sole(params.foot_length, params.foot_width)])
        margins = signed_distance_inside(corners, phase.polygon)
        if phase.support_side is None:
            assert margins.min() >= -1e-12  # every corner inside the hull
            assert np.isclose(margins, 0.0, atol=1e-12).sum() >= 4  # hull vertices are corners
        else:
            own = corners[:4] if phase.support_side.value == "left" else corners[4:]
            np.testing.assert_allclose(signed_distance_inside(own, phase.polygon), 0.0, atol=1e-12)


def _swing_samples(reference, side):
    poses = reference.left_foot if side == "left" else reference.right_foot
    support = reference.support
    other = "right" if side == "left" else "left"
    return poses, support == other


def test_feet_flat_and_still_while_supporting():
    reference = zmp_reference(seed_corrected_plan())
    for side in ("left", "right"):
        poses, swinging = _swing_samples(reference, side)
        still = ~swinging
        assert np.all(poses[still, 2] == 0.0)
        assert np.all(poses[still, 3:5] == 0.0)
        # Between samples where the foot supports, it does not move.
        steps = np.abs(np.diff(poses, axis=0)).max(axis=1)
        both_still = still[1:] & still[:-1]
        assert steps[both_still].max() == 0.0


def test_swing_reaches_step_height_with_smooth_ends():
    params = WalkingParameters(step_height=0.07, landing_angle=0.1)
    reference = zmp_reference(seed_corrected_plan(), params)
    period = params.sampling_period
    phase = next(p for p in reference.schedule.phases if p.kind is PhaseKind.SINGLE)
    swing = reference.right_foot if phase.support_side.value == "left" else reference.left_foot
    segment = swing[phase.start_sample - 1 : phase.end_sample + 1]
    assert segment[:, 2].max() == pytest.approx(0.07, abs=1e-4)
    assert np.abs(segment[:, 4]).max() == pytest.approx(0.1, abs=1e-3)
    velocity = np.diff(segment, axis=0) / period
    # Near-zero velocity at lift-off and touch-down (quintic / bump: O(period^2) per sample).
    assert np.abs(velocity[0]).max() < 0.01 and np.abs(velocity[-1]).max() < 0.01
    np.testing.assert_allclose(segment[-1, [0, 1, 5]], [phase.swing_target.x, phase.swing_target.y,
                                                          phase.swing_target.yaw], atol=1e-12)


@pytest.mark.parametrize(
    "overrides,name",
    [
        ({"single_support_time": 0.7812}, "single_support_time"),
        ({"double_support_time": 0.0}, "double_support_time"),
        ({"com_height": float("inf")}, "com_height"),
        ({"sampling_period": -0.005}, "sampling_period"),
        ({"initial_phase_time": 1.0}, "initial_phase_time"),
        ({"preview_time": float("nan")}, "preview_time"),
        ({"feet_spacing": 0.1}, "feet_spacing"),
    ],
)
def test_bad_walking_parameters_name_themselves(overrides, name):
    with pytest.raises(ParameterError, match=name) as info:
        WalkingParameters(**overrides)
    assert info.value.name == name
    assert isinstance(info.value, ValueError)


def test_non_multiple_duration_names_nearest_allowed_values():
    with pytest.raises(ParameterError, match=r"0\.78 or 0\.785"):
        replace(WalkingParameters(), single_support_time=0.7812)
