"""Footstep plans: stepseq, arc, arc_centered, last_support and feasibility.

Expected poses are computed independently with plain trigonometry, not with Footstep methods.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from mpcwalk.errors import FootstepError
from mpcwalk.params import FeasibilityLimits, WalkingParameters
from mpcwalk.steps.arcs import arc, arc_centered
from mpcwalk.steps.footsteps import (
    Footstep,
    FootstepPlan,
    Side,
    absolute_plan,
    check_feasibility,
    last_support,
    standing_feet,
    stepseq,
)

PARAMS = WalkingParameters()
SPACING = PARAMS.feet_spacing
STEP_MAX = PARAMS.max_arc_step

SEED_BAD = [(0, 0.095, 0), (0.2, 0.19, 0.0), (0.2, -0.19, 10.0), (0.2, 0.19, 10.0)]
SEED_CORRECTED = [(0, 0.095, 0), (0.2, -0.19, 0), (0.2, 0.19, 10), (0.2, -0.19, 10), (0, 0.19, 0)]


def chain(triples):
    """Absolute (x, y, yaw) of relative triples, by hand: turn first, then (dx, dy) in the new frame."""
    x = y = yaw = 0.0
    poses = []
    for dx, dy, dtheta_deg in triples:
        yaw += math.radians(dtheta_deg)
        x += math.cos(yaw) * dx - math.sin(yaw) * dy
        y += math.sin(yaw) * dx + math.cos(yaw) * dy
        poses.append((x, y, yaw))
    return poses


def seed_split(angle_deg, radius):
    """Frame angles [rad] of the seed's equation 1.1, by hand."""
    theta = math.radians(abs(angle_deg))
    count = math.floor(theta * radius / STEP_MAX + 1e-9)
    theta_step = STEP_MAX / radius
    angles = [k * theta_step for k in range(1, count + 1)]
    if theta - count * theta_step > 1e-9:
        angles.append(theta)
    return count, [math.copysign(a, angle_deg) for a in angles]


def pose(step):
    return np.array([step.x, step.y, step.yaw])


def assert_error(call, index, *words):
    with pytest.raises(FootstepError) as info:
        call()
    assert info.value.step_index == index, str(info.value)
    for word in words:
        assert word in str(info.value), str(info.value)
    return info.value


# --- stepseq -----------------------------------------------------------------------------------


def test_corrected_seed_sequence_gives_hand_computed_poses():
    plan = stepseq(SEED_CORRECTED)
    expected = chain(SEED_CORRECTED)
    assert [s.side for s in plan.supports] == [Side.LEFT, Side.RIGHT] * 2 + [Side.LEFT]
    for step, (x, y, yaw) in zip(plan.supports, expected, strict=True):
        np.testing.assert_allclose(pose(step), [x, y, yaw], atol=1e-12)
    # Spot values: the third support (left, turned 10 deg) is (0.2, 0.19) in its own frame from the
    # right support at (0.2, -0.095); the fourth (right, 20 deg) is (0.2, -0.19) in its own frame.
    c, s = math.cos(math.radians(10)), math.sin(math.radians(10))
    third = [0.2 + 0.2 * c - 0.19 * s, -0.095 + 0.2 * s + 0.19 * c, math.radians(10)]
    np.testing.assert_allclose(pose(plan.supports[2]), third, atol=1e-12)
    c2, s2 = math.cos(math.radians(20)), math.sin(math.radians(20))
    np.testing.assert_allclose(
        pose(plan.supports[3]),
        [third[0] + 0.2 * c2 + 0.19 * s2, third[1] + 0.2 * s2 - 0.19 * c2, 2 * 0.17453292519943295],
        atol=1e-12,
    )
    # The robot stands with the CoM above the midpoint of its feet.
    np.testing.assert_allclose(plan.right_start.position, [0.0, -0.095])
    np.testing.assert_allclose(plan.initial_com_xy, [0.0, 0.0], atol=1e-15)
    # The last two feet end side by side, so last_support adds nothing.
    assert last_support(plan) is plan


def test_turning_step_is_expressed_in_the_frame_of_the_new_support():
    # The worked example: left support at (0, 0.095), heading 0; the step
    # (-0.04, -0.2324, 4.6646 deg) puts the right foot at heading th = 4.6646 deg and at
    # (-0.04 cos th + 0.2324 sin th, 0.095 - 0.04 sin th - 0.2324 cos th).
    plan = stepseq([(0, 0.095, 0), (-0.04, -0.2324, 4.6646)])
    th = math.radians(4.6646)
    expected = [-0.04 * math.cos(th) + 0.2324 * math.sin(th),
                0.095 - 0.04 * math.sin(th) - 0.2324 * math.cos(th), th]
    assert plan.supports[1].side is Side.RIGHT
    np.testing.assert_allclose(pose(plan.supports[1]), expected, atol=1e-12)
    # The same through Footstep.relative / in_frame_of, and not the previous-frame reading.
    left = Footstep(0.0, 0.095, 0.0, Side.LEFT)
    np.testing.assert_allclose(pose(left.relative(-0.04, -0.2324, th, Side.RIGHT)), expected, atol=1e-12)
    np.testing.assert_allclose(plan.supports[1].in_frame_of(left), [-0.04, -0.2324, th], atol=1e-12)
    assert abs(plan.supports[1].x - (-0.04)) > 0.015  # the old reading put it at x = -0.04


@st.composite
def absolute_supports(draw):
    """Random absolute support feet (any positions and headings), sides alternating."""
    count = draw(st.integers(1, 7))
    side = draw(st.sampled_from([Side.LEFT, Side.RIGHT]))
    coordinate = st.floats(-3, 3, allow_nan=False)
    supports = []
    for _ in range(count):
        supports.append(Footstep(draw(coordinate), draw(coordinate), draw(st.floats(-9, 9)), side))
        side = side.other
    return supports


@settings(max_examples=150, deadline=None)
@given(absolute_supports())
def test_absolute_to_relative_to_absolute_round_trip(supports):
    # Absolute feet -> stepseq triples (in_frame_of) -> stepseq -> the same absolute feet.
    origin = Footstep(0.0, 0.0, 0.0, supports[0].side)
    previous, triples = [origin, *supports[:-1]], []
    for step, reference in zip(supports, previous, strict=True):
        dx, dy, dyaw = step.in_frame_of(reference)
        # Independent check of the triple: (dx, dy) is the displacement in the landing foot's frame.
        c, s = math.cos(step.yaw), math.sin(step.yaw)
        ex, ey = step.x - reference.x, step.y - reference.y
        np.testing.assert_allclose([dx, dy], [c * ex + s * ey, -s * ex + c * ey], atol=1e-9)
        triples.append((dx, dy, math.degrees(dyaw)))
    assume(triples[0][1] * supports[0].side.sign > 0)  # the first dy's sign picks the first side
    plan = stepseq(triples, limits=FeasibilityLimits(enabled=False))
    for rebuilt, step in zip(plan.supports, supports, strict=True):
        assert rebuilt.side is step.side
        np.testing.assert_allclose([rebuilt.x, rebuilt.y], [step.x, step.y], atol=1e-9)
        assert abs(math.remainder(rebuilt.yaw - step.yaw, 2 * math.pi)) < 1e-9


def test_seed_printed_example_is_rejected_at_step_1():
    error = assert_error(lambda: stepseq(SEED_BAD), 1, "crossing", "same side", "LEFT", "0.19 m")
    assert "dy <= -0.05 m" in error.reason


def test_first_step_side_follows_dy_and_mirror_stands_opposite():
    plan = stepseq([(0.02, -0.1, 10)])
    first = plan.supports[0]
    assert first.side is Side.RIGHT and plan.step_count == 0
    c, s = math.cos(math.radians(10)), math.sin(math.radians(10))
    x, y = 0.02 * c + 0.1 * s, 0.02 * s - 0.1 * c  # (0.02, -0.1) in the frame turned by 10 deg
    np.testing.assert_allclose(pose(plan.right_start), [x, y, math.radians(10)], atol=1e-15)
    np.testing.assert_allclose(pose(plan.left_start), [-x, -y, math.radians(10)], atol=1e-15)


def test_first_step_with_zero_dy_is_rejected():
    assert_error(lambda: stepseq([(0.1, 0.0, 0)]), 0, "dy != 0")


def test_empty_and_malformed_sequences():
    assert_error(lambda: stepseq([]), None, "at least one step")
    assert_error(lambda: stepseq([(0, 0.095, 0), (0.1, -0.19)]), 1, "three finite numbers")
    assert_error(lambda: stepseq([(0, 0.095, 0), (0.1, math.nan, 0)]), 1, "three finite")


@pytest.mark.parametrize(
    ("bad_step", "words"),
    [
        ((0.1, 0.19, 0), ("LEFT", "crossing")),  # right foot on the left of the left support
        ((0.1, 0.0, 0), ("in line with", "crossing")),
        ((0.3, -0.03, 0), ("too close", "-0.05 m")),
        ((0.1, -0.5, 0), ("too wide", "-0.45 m")),
        ((0.45, -0.19, 0), ("too long", "0.45 m ahead", "[-0.25, 0.4] m")),
        ((-0.3, -0.19, 0), ("backward", "0.3 m behind")),
        ((0.1, -0.19, 40), ("too much rotation", "40 deg", "35 deg")),
        ((0.0, -0.16, 30), ("overlap",)),
    ],
)
def test_each_infeasible_right_step_is_rejected_with_its_index(bad_step, words):
    steps = [(0, 0.095, 0), (0.2, -0.19, 0), (0.2, 0.19, 0), bad_step]
    assert_error(lambda: stepseq(steps), 3, *words)


def test_left_step_crossing_to_the_right():
    assert_error(lambda: stepseq([(0, -0.095, 0), (0.2, -0.05, 0)]), 1, "RIGHT", "0.05 m <= dy")


def test_disabled_limits_accept_anything_well_formed():
    plan = stepseq(SEED_BAD, limits=FeasibilityLimits(enabled=False))
    assert plan.step_count == 3


def test_stepseq_continues_a_plan_and_indexes_errors_in_the_plan():
    whole = stepseq(SEED_CORRECTED)
    start = stepseq(SEED_CORRECTED[:2])
    assert stepseq(SEED_CORRECTED[2:], plan=start) == whole
    assert stepseq([], plan=start) == start
    # start ends on the right foot: a left step with dy < 0 crosses; it is support 2 of the plan.
    assert_error(lambda: stepseq([(0.2, -0.19, 0)], plan=start), 2, "crossing")


def test_absolute_plan_and_standing_feet_checks():
    left, right = standing_feet(0.5, 0.2, 0.3)
    landing = right.relative(0.2, 0.19, 0.0, Side.LEFT)
    plan = absolute_plan(left, right, [right, landing])
    assert plan.step_count == 1
    crossed_left = Footstep(0.0, -0.1, 0.0, Side.LEFT)
    crossed_right = Footstep(0.0, 0.1, 0.0, Side.RIGHT)
    assert_error(lambda: absolute_plan(crossed_left, crossed_right, [crossed_left]), 0, "crossing")
    close = Footstep(0.0, 0.03, 0.0, Side.LEFT)
    assert_error(
        lambda: absolute_plan(close, Footstep(0.05, 0.0, 0.0, Side.RIGHT), [close]), 0, "too close"
    )
    apart = Footstep(0.0, 0.07, 0.0, Side.LEFT)
    assert_error(
        lambda: absolute_plan(apart, Footstep(0.05, 0.0, 0.0, Side.RIGHT), [apart]), 0, "overlap"
    )
    # Ill-formed plans are rejected by FootstepPlan itself.
    assert_error(lambda: absolute_plan(left, right, [right, right]), 1, "alternate")


# --- last_support ------------------------------------------------------------------------------


def test_last_support_brings_the_swing_foot_beside_the_last_support():
    plan = stepseq([(0, 0.095, 0), (0.2, -0.19, 0), (0.2, 0.19, 20)])
    closed = last_support(plan)
    assert closed.step_count == plan.step_count + 1
    last, new = plan.supports[-1], closed.supports[-1]
    assert new.side is Side.RIGHT
    np.testing.assert_allclose(
        pose(new),
        [last.x + 0.19 * math.sin(last.yaw), last.y - 0.19 * math.cos(last.yaw), last.yaw],
    )
    assert last_support(closed) is closed


def test_last_support_on_a_standing_plan_with_wide_feet():
    plan = stepseq([(0.0, 0.2, 0)])  # feet 0.4 m apart
    closed = last_support(plan)
    np.testing.assert_allclose(pose(closed.supports[-1]), [0.0, 0.2 - SPACING, 0.0], atol=1e-15)


# --- arc ---------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("y", "angle_deg", "first"),
    [(0.8, 90, Side.LEFT), (0.8, 90, Side.RIGHT), (-0.6, 45, Side.LEFT), (1.0, -60, Side.RIGHT)],
)
def test_arc_footprints_match_the_closed_form(y, angle_deg, first):
    radius, turn = abs(y), math.copysign(1.0, y)
    plan = arc(0.0, y, angle_deg, first)
    count, angles = seed_split(angle_deg, radius)
    assert plan.step_count == len(angles)
    assert count == math.floor(math.radians(abs(angle_deg)) * radius / STEP_MAX)
    # The robot stands on the other foot; ``first`` (the seed's Foot) is the first foot placed.
    assert plan.supports[0] == (plan.right_start if first is Side.LEFT else plan.left_start)
    side = first
    for step, phi in zip(plan.supports[1:], angles, strict=True):
        r = radius - turn * side.sign * SPACING / 2  # inner circle on the centre's side
        expected = [r * math.sin(phi), turn * (radius - r * math.cos(phi)), turn * phi]
        assert step.side is side
        np.testing.assert_allclose(pose(step), expected, atol=1e-12)
        assert abs(math.hypot(step.x, step.y - y) - r) < 1e-9
        side = side.other
    # The total turn is the requested angle, in the sense given by the centre's side.
    assert plan.supports[-1].yaw == pytest.approx(turn * math.radians(angle_deg), abs=1e-12)


def test_arc_with_off_axis_centre_stays_on_circles_with_tangent_headings():
    x, y = 0.1, 0.7
    radius = math.hypot(x, y)
    plan = arc(x, y, 60, Side.RIGHT)
    for step in plan.supports[1:]:
        radial = np.array([step.x - x, step.y - y])
        distance = np.linalg.norm(radial)
        expected = radius - step.side.sign * SPACING / 2
        assert abs(distance - expected) < 1e-9
        heading = np.array([math.cos(step.yaw), math.sin(step.yaw)])
        assert abs(radial @ heading) < 1e-9  # tangent
        assert radial[0] * heading[1] - radial[1] * heading[0] > 0  # counter-clockwise


def test_arc_continues_a_plan_from_the_midpoint_of_the_last_feet():
    start = last_support(stepseq([(0, 0.095, 0), (0.2, -0.19, 30)]))  # feet together, turned 30
    assert start.supports[-1].side is Side.LEFT
    plan = arc(0.0, -0.9, 40, Side.RIGHT, plan=start)
    assert plan.supports[: len(start.supports)] == start.supports
    left, right = start.final_feet()
    mid, yaw = 0.5 * (left.position + right.position), start.supports[-1].yaw
    centre = mid + 0.9 * np.array([math.sin(yaw), -math.cos(yaw)])
    for step in plan.supports[len(start.supports) :]:
        distance = math.hypot(step.x - centre[0], step.y - centre[1])
        assert abs(distance - (0.9 - (-1) * step.side.sign * SPACING / 2)) < 1e-9
    assert plan.supports[-1].yaw == pytest.approx(yaw - math.radians(40), abs=1e-12)


def test_arc_then_last_support_ends_side_by_side():
    plan = last_support(arc(0.0, 0.8, 90, Side.RIGHT))
    left, right = plan.final_feet()
    assert left.yaw == pytest.approx(right.yaw)
    np.testing.assert_allclose(right.in_frame_of(left), [0.0, -SPACING, 0.0], atol=1e-12)


def test_arc_rejections():
    start = stepseq([(0, 0.095, 0)])  # standing on the left foot: the right one is placed first
    assert_error(lambda: arc(0, 0.8, 90, Side.LEFT, plan=start), 0, "must be RIGHT (-1)")
    longer = stepseq([(0, 0.095, 0), (0.2, -0.19, 0)])
    assert_error(lambda: arc(0, 0.8, 90, Side.RIGHT, plan=longer), 1, "right foot", "LEFT (+1)")
    assert_error(lambda: arc(0.5, 0.0, 90, Side.LEFT), None, "heading line")
    assert_error(lambda: arc(0.0, 0.05, 90, Side.LEFT), None, "half the feet spacing")
    assert_error(lambda: arc(0.0, 0.2, 90, Side.LEFT), 1)  # 43 degrees a step: infeasible
    assert_error(lambda: arc(0.0, 0.8, 90, 1), None, "must be a Side")  # type: ignore[arg-type]


def test_arc_of_zero_angle_is_the_standing_plan():
    plan = arc(0.0, 0.8, 0.0, Side.LEFT)
    assert plan.step_count == 0 and plan.supports[0] == plan.right_start


def test_arc_foot_minus_one_places_the_right_foot_first_hand_computed():
    # :arc 0 0.8 90 -1 with StepMax = 0.15 m: R = 0.8, theta_s = 0.1875 rad, 8 steps of theta_s
    # then a last one to pi/2. Foot = -1: the robot stands on its LEFT foot (0, 0.095) and the
    # RIGHT foot lands first, on the outer circle (radius 0.8 + 0.095 about (0, 0.8)), at
    # (0.895 sin 0.1875, 0.8 - 0.895 cos 0.1875), heading 0.1875 rad.
    plan = arc(0.0, 0.8, 90, Side.RIGHT)
    assert plan.supports[0] == plan.left_start
    np.testing.assert_allclose(pose(plan.left_start), [0.0, 0.095, 0.0])
    first = plan.supports[1]
    assert first.side is Side.RIGHT
    np.testing.assert_allclose(
        pose(first), [0.895 * math.sin(0.1875), 0.8 - 0.895 * math.cos(0.1875), 0.1875], atol=1e-12
    )
    second = plan.supports[2]  # then the left foot, on the inner circle (0.705), at 2 theta_s
    assert second.side is Side.LEFT
    np.testing.assert_allclose(
        pose(second), [0.705 * math.sin(0.375), 0.8 - 0.705 * math.cos(0.375), 0.375], atol=1e-12
    )
    assert plan.step_count == 9 and plan.supports[-1].yaw == pytest.approx(math.pi / 2)


# --- arc_centered ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("angle_deg", "first"), [(30, Side.RIGHT), (-50, Side.LEFT), (15, Side.RIGHT)]
)
def test_arc_centered_faces_the_centre(angle_deg, first):
    radius = 0.6
    plan = arc_centered(radius, 0.0, angle_deg, first)
    _, angles = seed_split(angle_deg, radius)
    assert plan.step_count == 2 * len(angles)
    lead = first  # the first foot placed leads
    assert plan.supports[0].side is lead.other
    for index, step in enumerate(plan.supports[1:]):
        phi = angles[index // 2]
        assert step.side is (lead if index % 2 == 0 else lead.other)
        assert abs(math.hypot(step.x - radius, step.y) - math.hypot(radius, SPACING / 2)) < 1e-9
        # Centre in the foot frame: straight ahead at R, and Delta/2 to the foot's inner side.
        dx, dy = radius - step.x, -step.y
        c, s = math.cos(step.yaw), math.sin(step.yaw)
        np.testing.assert_allclose(
            [c * dx + s * dy, -s * dx + c * dy], [radius, -step.side.sign * SPACING / 2], atol=1e-12
        )
        assert step.yaw == pytest.approx(phi, abs=1e-12)
    assert plan.supports[-1].yaw == pytest.approx(math.radians(angle_deg), abs=1e-12)
    left, right = plan.final_feet()
    np.testing.assert_allclose(right.in_frame_of(left), [0.0, -SPACING, 0.0], atol=1e-12)
    assert last_support(plan) is plan


def test_arc_centered_moves_towards_the_leading_foot():
    plan = arc_centered(0.6, 0.0, 30, Side.RIGHT)
    first_landing = plan.supports[1]
    assert first_landing.side is Side.RIGHT and first_landing.y < plan.right_start.y


def test_arc_centered_requires_the_leading_foot_first():
    error = assert_error(
        lambda: arc_centered(0.6, 0.0, 30, Side.LEFT), None, "trailing", "right foot leads"
    )
    assert "must be RIGHT (-1)" in error.reason
    assert_error(lambda: arc_centered(0.6, 0.0, -30, Side.RIGHT), None, "trailing", "LEFT (+1)")
    start = stepseq([(0, 0.095, 0), (0.2, -0.19, 0)])  # last support right: it leads for +angle
    assert_error(lambda: arc_centered(0.6, 0.0, 30, Side.RIGHT, plan=start), 1, "last_support")
    assert_error(lambda: arc_centered(0.0, 0.0, 30, Side.LEFT), None, "R > 0")


def test_arc_centered_continues_a_plan():
    start = stepseq([(0, 0.095, 0), (0.2, -0.19, 0), (0.2, 0.19, 0)])  # last support left
    plan = arc_centered(0.7, 0.0, 20, Side.RIGHT, plan=start)
    left, right = start.final_feet()
    centre = 0.5 * (left.position + right.position) + np.array([0.7, 0.0])
    for step in plan.supports[len(start.supports) + 1 :]:  # the first landing also fixes the gap
        distance = math.hypot(step.x - centre[0], step.y - centre[1])
        assert abs(distance - math.hypot(0.7, SPACING / 2)) < 1e-9


# --- feasibility on random sequences ---------------------------------------------------------


def _corners(dx, dy, yaw):
    half = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * [
        PARAMS.foot_length / 2,
        PARAMS.foot_width / 2,
    ]
    rotation = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
    return half @ rotation.T + [dx, dy]


def _inside(point, corners):
    edges = np.roll(corners, -1, axis=0) - corners
    return all(
        e[0] * (point[1] - c[1]) - e[1] * (point[0] - c[0]) >= 0
        for e, c in zip(edges, corners, strict=True)
    )


def _segments_cross(p, q, r, s):
    def orient(a, b, c):
        return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])

    return orient(p, q, r) * orient(p, q, s) < 0 and orient(r, s, p) * orient(r, s, q) < 0


def rectangles_overlap(dx, dy, yaw):
    """Independent test: the sole reached by the stepseq triple (dx, dy, yaw) from the sole at the
    origin, that is at (dx, dy) in its own frame turned by yaw, against the sole at the origin."""
    c, s = math.cos(yaw), math.sin(yaw)
    a, b = _corners(0, 0, 0), _corners(c * dx - s * dy, s * dx + c * dy, yaw)
    if any(_inside(p, b) for p in a) or any(_inside(p, a) for p in b):
        return True
    return any(
        _segments_cross(a[i], a[(i + 1) % 4], b[j], b[(j + 1) % 4])
        for i in range(4)
        for j in range(4)
    )


@st.composite
def feasible_ranges(draw):
    count = draw(st.integers(1, 8))
    sign = draw(st.sampled_from([1.0, -1.0]))
    steps = []
    for _ in range(count):
        steps.append(
            (
                draw(st.floats(-0.15, 0.3)),
                sign * draw(st.floats(0.16, 0.3)),
                draw(st.floats(-20, 20)),
            )
        )
        sign = -sign
    return steps


@settings(max_examples=150, deadline=None)
@given(feasible_ranges())
def test_random_sequences_in_range_build_and_never_cross(steps):
    overlapping = [
        k
        for k, (dx, dy, th) in enumerate(steps)
        if k and rectangles_overlap(dx, dy, math.radians(th))
    ]
    if overlapping:  # only the sole overlap can fail in these ranges, and it is found first
        with pytest.raises(FootstepError) as info:
            stepseq(steps)
        assert info.value.step_index == overlapping[0] and "overlap" in info.value.reason
        return
    plan = stepseq(steps)
    assert plan.step_count == len(steps) - 1
    for k in range(1, len(plan.supports)):
        step, previous = plan.supports[k], plan.supports[k - 1]
        _, dy, _ = step.in_frame_of(previous)
        assert step.side.sign * dy >= 0.16 - 1e-9  # each landing on its own side


@settings(max_examples=150, deadline=None)
@given(
    st.lists(
        st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-180, 180)), min_size=1, max_size=6
    )
)
def test_random_sequences_build_or_raise_footstep_error(steps):
    try:
        plan = stepseq(steps)
    except FootstepError as error:
        assert error.step_index is not None and 0 <= error.step_index < len(steps)
        return
    check_feasibility(plan)


@settings(max_examples=100, deadline=None)
@given(
    feasible_ranges(),
    st.sampled_from(["cross", "long", "turn"]),
    st.data(),
)
def test_one_infeasible_step_is_found_at_its_index(steps, kind, data):
    steps = [(dx, dy, 0.0) for dx, dy, _ in steps] + [(0.1, -math.copysign(0.2, steps[-1][1]), 0.0)]
    index = data.draw(st.integers(1, len(steps) - 1))
    dx, dy, _ = steps[index]
    bad = {"cross": (dx, -dy, 0.0), "long": (0.5, dy, 0.0), "turn": (dx, dy, 45.0)}[kind]
    steps[index] = bad
    with pytest.raises(FootstepError) as info:
        stepseq(steps)
    assert info.value.step_index == index


def test_arc_centered_with_off_axis_centre():
    x, y = 0.6, 0.15
    plan = arc_centered(x, y, 25, Side.RIGHT)
    for step in plan.supports[1:]:
        distance = math.hypot(step.x - x, step.y - y)
        assert abs(distance - math.hypot(math.hypot(x, y), SPACING / 2)) < 1e-9
    assert isinstance(plan, FootstepPlan)
