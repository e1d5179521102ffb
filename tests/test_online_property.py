"""Random changes on a walking robot: infeasible ones refused, feasible ones walked inside the feet."""

import math

import numpy as np
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from mpcwalk.com.mpc import QpParameters, QpWalkingMpc
from mpcwalk.com.online import OnlineWalker
from mpcwalk.errors import FootstepError, NoSolutionFound
from mpcwalk.params import FeasibilityLimits, WalkingParameters
from mpcwalk.steps.footsteps import stepseq

PARAMS = WalkingParameters(single_support_time=0.7, double_support_time=0.1, final_phase_time=1.0)
LIMITS = FeasibilityLimits()
MARGIN = 0.02  # [m], the QP's ZMP margin
#: A change may not alter the reference less than this ahead [s]: with no lead, a sideways step
#: appended 0.2 s before its ZMP shift left the QP without a solution two cycles later.
LEAD_TIME = 0.5
START = [(0, 0.095, 0), (0.15, -0.19, 0), (0.15, 0.19, 0)]


def _corners(step):
    """Sole corners, computed here from the pose (not by the library)."""
    c, s = math.cos(step.yaw), math.sin(step.yaw)
    half = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * [PARAMS.foot_length / 2, PARAMS.foot_width / 2]
    return np.array([step.x, step.y]) + half @ np.array([[c, s], [-s, c]])


def _overlap(a, b, gap=1e-12):
    """Separating-axis test of two rectangles given by their corners (touching within ``gap``: apart)."""
    for poly in (a, b):
        for i in range(4):
            edge = poly[(i + 1) % 4] - poly[i]
            axis = np.array([-edge[1], edge[0]])
            pa, pb = a @ axis, b @ axis
            if pa.max() <= pb.min() + gap or pb.max() <= pa.min() + gap:
                return False
    return True


def _feasible(dx, lateral, dyaw, step, previous):
    """The limits of :class:`FeasibilityLimits`, in the previous support's frame."""
    return (-LIMITS.max_backward <= dx <= LIMITS.max_forward
            and LIMITS.min_width <= lateral <= LIMITS.max_width
            and abs(dyaw) <= LIMITS.max_rotation
            and not _overlap(_corners(step), _corners(previous)))


def _inside(point, polygon):
    """Signed distance of ``point`` to a counter-clockwise convex polygon's edges (min)."""
    distances = []
    for i in range(len(polygon)):
        a, b = polygon[i], polygon[(i + 1) % len(polygon)]
        edge = b - a
        normal = np.array([edge[1], -edge[0]]) / np.linalg.norm(edge)  # outward
        distances.append(-(point - a) @ normal)
    return min(distances)


def zmp_margin_recorder(margins, walker_of):
    """An ``on_cycle`` callback appending each sample's ZMP margin in the polygon it was walked in.

    The ZMP ``c - z_c/g c''`` of every sample, against the polygon of the phase of the reference
    the walker (``walker_of()``) held then, by :func:`_inside` (the test's own distances).
    """
    def check_zmp(record):
        reference = walker_of().reference
        zmp = record.com_states[:, 0] - PARAMS.zmp_to_com_ratio * record.com_states[:, 2]
        for point, sample in zip(zmp, range(record.first_sample, record.first_sample + len(zmp))):
            margins.append(_inside(point, reference.polygon(sample - reference.first_sample)))
    return check_zmp


BOUNDS = [-LIMITS.max_backward, LIMITS.max_forward, LIMITS.min_width, LIMITS.max_width,
          LIMITS.max_rotation, -LIMITS.max_rotation]
change = st.tuples(
    st.sampled_from(["append", "replace"]),
    st.floats(-0.35, 0.5),  # dx [m]
    st.floats(-0.1, 0.55),  # lateral distance, positive away from the previous support [m]
    st.floats(-0.8, 0.8),  # dyaw [rad]
    st.integers(0, 12),  # cycles walked before the change
)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(change, min_size=3, max_size=8))
def test_random_changes_while_walking(changes):
    margins = []
    qp = QpWalkingMpc(PARAMS, QpParameters(cost="herdt", jerk_weight=1e-3, zmp_margin=MARGIN))
    walker = OnlineWalker(qp, stepseq(START, PARAMS), PARAMS, lead_time=LEAD_TIME,
                          on_cycle=zmp_margin_recorder(margins, lambda: walker))
    for kind, dx, lateral, dyaw, cycles in changes:
        for value, bound in zip((dx, dx, lateral, lateral, dyaw, dyaw), BOUNDS):
            assume(abs(value - bound) > 1e-6)
        walker.advance(cycles)
        rolling = walker.rolling
        count = rolling.support_count
        first = count if kind == "append" else walker.first_open_support()
        if first > count or walker.finished:
            break
        previous = rolling.support(first - 1)
        side = previous.side.other
        step = previous.relative(dx, side.sign * lateral, dyaw, side)
        # Soles that touch (within rounding) are a boundary of the overlap check, as the bounds
        # are above: either reading is right there, so such draws are skipped.
        assume(_overlap(_corners(step), _corners(previous), -1e-6)
               == _overlap(_corners(step), _corners(previous), 1e-6))
        supports_before = [rolling.support(i) for i in range(rolling.support_offset, count)]
        reference_before = walker.reference
        if _feasible(dx, lateral, dyaw, step, previous):
            try:
                walker.replace([step], first)
            except FootstepError as error:  # only if it would change what is walked, is late,
                # or leaves the QP without a solution when walked ahead (every back end failed)
                cause = error.__cause__
                assert ("already under way" in str(error) or "too late" in str(error)
                        or (isinstance(cause, NoSolutionFound) and "proxsuite" in str(cause)))
                assert walker.reference is reference_before
                continue
            assert rolling.support(first) == step and rolling.support_count == first + 1
        else:
            try:
                walker.replace([step], first)
            except FootstepError as error:
                assert error.step_index == first
            else:
                raise AssertionError(f"infeasible step accepted: {dx, lateral, dyaw}")
            assert [rolling.support(i) for i in range(rolling.support_offset, count)] == supports_before
            assert walker.reference is reference_before  # the old plan is walked on
    walker.run_to_end()
    assert margins and min(margins) >= MARGIN - 1e-5
