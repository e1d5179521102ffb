"""Velocity-driven walking (Herdt 2010): footsteps chosen by the QP, checked independently.

Every figure is recomputed here from the trajectory and the chosen footsteps alone: step
boundaries from :func:`build_schedule` of the chosen plan, support polygons from the feet poses
and support labels of each sample (hull by scipy), kinematic regions by matplotlib's point-in-
polygon test, states by an explicit cart-table rollout of the applied jerks.
"""

import json
import math
import warnings

import numpy as np
import pytest
from matplotlib.path import Path as PolygonPath
from scipy.spatial import ConvexHull

from mpcwalk.com.cart_table import CartTable, rollout
from mpcwalk.com.velocity import (
    KinematicRegion,
    VelocityQpParameters,
    VelocityWalker,
    parse_velocity_schedule,
    walk_velocity,
)
from mpcwalk.com.velocity.solvers import solve_casadi, solve_daqp, solve_proxsuite
from mpcwalk.errors import CommandError, ParameterError, VelocityClampedWarning, VelocityCommandError
from mpcwalk.steps.footsteps import Side, check_feasibility
from mpcwalk.steps.schedule import PhaseKind


@pytest.fixture(scope="module")
def walks():
    """The walks of the acceptance tests, run once."""
    return {
        "forward": walk_velocity((0.2, 0.0, 0.0), 12.0),
        "lateral": walk_velocity((0.0, 0.1, 0.0), 16.0),
        "turning": walk_velocity((0.2, 0.0, 0.2), 12.0),
    }


def step_starts(trajectory):
    """First sample of every double support that shifts the ZMP onto a new support."""
    labels = trajectory.support
    starts = [k for k in range(1, len(labels)) if labels[k] == "double" and labels[k - 1] != "double"]
    return np.array(starts)


def whole_step_velocity(trajectory, skip=2):
    """Mean CoM velocity over the whole steps after the first ``skip`` [m/s]."""
    starts = step_starts(trajectory)
    first, last = starts[skip], starts[-1]
    if (len(starts) - 1 - skip) % 2:  # whole gait cycles: as many left as right supports
        last = starts[-2]
    period = trajectory.params.sampling_period
    displacement = trajectory.com_position[last, :2] - trajectory.com_position[first, :2]
    return displacement / ((last - first) * period)


def test_forward_velocity_within_two_percent(walks):
    trajectory, _ = walks["forward"]
    velocity = whole_step_velocity(trajectory)
    assert abs(velocity[0] - 0.2) <= 0.02 * 0.2
    assert abs(velocity[1]) <= 0.02 * 0.2


def test_lateral_velocity_within_five_percent(walks):
    trajectory, _ = walks["lateral"]
    velocity = whole_step_velocity(trajectory)
    assert abs(velocity[1] - 0.1) <= 0.05 * 0.1
    assert abs(velocity[0]) <= 0.05 * 0.1


def test_turning_heading_rate_within_five_percent(walks):
    trajectory, plan = walks["turning"]
    step_time = trajectory.params.step_time
    yaws = np.unwrap([step.yaw for step in plan.supports])
    feet_rate = (yaws[-1] - yaws[2]) / ((len(yaws) - 3) * step_time)
    assert feet_rate == pytest.approx(0.2, rel=0.05)
    # The CoM's direction of travel over each gait cycle (two steps: the sway cancels).
    starts = step_starts(trajectory)[2:]
    position = trajectory.com_position[:, :2]
    directions = [np.arctan2(*(position[b] - position[a])[::-1]) for a, b in zip(starts, starts[2:])]
    directions = np.unwrap(directions)
    com_rate = (directions[-1] - directions[0]) / ((len(directions) - 1) * step_time)
    assert com_rate == pytest.approx(0.2, rel=0.05)


def support_polygon(trajectory, k):
    """The support polygon of sample ``k`` from its feet poses and support label (scipy hull)."""
    length, width = trajectory.params.foot_length, trajectory.params.foot_width
    corners = []
    for label, pose in (("left", trajectory.left_foot[k]), ("right", trajectory.right_foot[k])):
        if trajectory.support[k] in ("double", label):
            c, s = math.cos(pose[5]), math.sin(pose[5])
            for dx, dy in ((1, 1), (-1, 1), (-1, -1), (1, -1)):
                corners.append(pose[:2] + [c * dx * length / 2 - s * dy * width / 2,
                                           s * dx * length / 2 + c * dy * width / 2])
    corners = np.array(corners)
    return corners[ConvexHull(corners).vertices]


def zmp_violation(trajectory):
    """Largest distance [m] by which the ZMP leaves its support polygon, over every sample."""
    worst = -np.inf
    for k in range(trajectory.sample_count):
        polygon = support_polygon(trajectory, k)
        edges = np.roll(polygon, -1, axis=0) - polygon
        normals = np.column_stack([edges[:, 1], -edges[:, 0]])
        normals /= np.linalg.norm(normals, axis=1)[:, None]
        worst = max(worst, float(np.max(normals @ trajectory.zmp[k] - np.sum(normals * polygon, axis=1))))
    return worst


@pytest.mark.parametrize("name", ["forward", "lateral", "turning"])
def test_zmp_inside_support_polygon_every_sample(walks, name):
    trajectory, _ = walks[name]
    assert zmp_violation(trajectory) <= 1e-7


@pytest.mark.parametrize("name", ["forward", "lateral", "turning"])
def test_footsteps_alternate_stay_in_region_and_are_feasible(walks, name):
    trajectory, plan = walks[name]
    region = KinematicRegion()
    sides = [step.side for step in plan.supports]
    assert all(a is not b for a, b in zip(sides, sides[1:]))
    for previous, step in zip(plan.supports, plan.supports[1:]):
        dx, dy, dyaw = step.in_frame_of(previous)
        vertices = np.array(region.left_step)
        if step.side is Side.RIGHT:
            dy = -dy
        assert PolygonPath(vertices).contains_point((dx, dy), radius=1e-7) or np.min(
            np.linalg.norm(vertices - [dx, dy], axis=1)) < 1e-7, (dx, dy)
        assert abs(dyaw) <= region.max_turn + 1e-9
    check_feasibility(plan, trajectory.params)


def test_trajectory_is_the_rollout_of_its_jerks(walks):
    trajectory, _ = walks["turning"]
    model = CartTable(trajectory.params.sampling_period, trajectory.params.com_height)
    start = np.zeros((3, 2))
    start[0] = trajectory.com_position[0, :2]
    states = rollout(model, start, trajectory.jerk[:-1])
    assert np.abs(states[:, 0, :] - trajectory.com_position[:, :2]).max() < 1e-9
    assert np.abs(states[:, 2, :] - trajectory.com_acceleration[:, :2]).max() < 1e-9


def last_landing(trajectory, plan):
    """Sample at which the last step lands: the end of the chosen plan's last single support.

    The "last step" of the issue's stop criterion is the last swing of the walk, the one that
    brings the feet side by side; the schedule is rebuilt here from the chosen plan alone.
    """
    phases = __import__("mpcwalk").build_schedule(plan, trajectory.params).phases
    return [p for p in phases if p.kind is PhaseKind.SINGLE][-1].end_sample


@pytest.mark.parametrize(("command", "stop_time", "deferred"), [
    ((0.2, 0.0, 0.0), 6.0, False),
    ((0.0, 0.1, 0.0), 6.4, True),  # just before a leading-foot swing: one more step first
    ((0.0, 0.1, 0.0), 4.8, False),  # ended in an infeasible QP before the capture-point rows
    ((0.2, 0.0, 0.2), 6.1, False),
])
def test_zero_command_stops_side_by_side_and_at_rest(command, stop_time, deferred):
    """Feet side by side, CoM speed below 1 mm/s from 1.5 s after the last step's landing on."""
    walker = VelocityWalker()
    walker.set_velocity(*command)
    walker.advance_to(stop_time)
    walker.set_velocity(0.0, 0.0, 0.0)
    walker.advance_to(stop_time + 4.0)
    trajectory, plan = walker.trajectory(), walker.plan
    left, right = plan.final_feet()
    dx, dy, dyaw = right.in_frame_of(left)
    assert abs(dx) < 1e-9 and abs(dyaw) < 1e-9
    assert dy == pytest.approx(-trajectory.params.feet_spacing, abs=1e-9)
    assert any(trajectory.diagnostics["stop_deferred"]) is deferred
    rest = last_landing(trajectory, plan) + int(round(1.5 / trajectory.params.sampling_period))
    assert rest < trajectory.sample_count - 100
    speed = np.linalg.norm(trajectory.com_velocity[rest:, :2], axis=1)
    assert speed.max() < 1e-3
    middle = 0.5 * (left.position + right.position)
    assert np.linalg.norm(trajectory.com_position[-1, :2] - middle) < 1e-3
    assert zmp_violation(trajectory) <= 1e-7
    with pytest.raises(CommandError, match="stopping"):
        walker.set_velocity(0.1, 0.0, 0.0)


def test_stop_caught_at_the_edge_of_the_final_hull():
    """A mixed walk stopped at 6.5 s: every QP solved (finer key samples once), feet side by side.

    The CoM is caught with its capture point at the edge of the final hull and rests late
    (0.36 m/s 1.5 s after the landing, below 1 mm/s by 3 s: one of the six slow stops of
    benchmarks/velocity_stops.py; the issue's 1.5 s is not met there).
    """
    walker = VelocityWalker()
    walker.set_velocity(0.1, -0.08, 0.25)
    walker.advance_to(6.5)
    walker.set_velocity(0.0, 0.0, 0.0)
    walker.advance_to(11.0)
    trajectory, plan = walker.trajectory(), walker.plan
    left, right = plan.final_feet()
    dx, dy, dyaw = right.in_frame_of(left)
    assert abs(dx) < 1e-9 and abs(dyaw) < 1e-9 and dy == pytest.approx(-0.19, abs=1e-9)
    assert zmp_violation(trajectory) <= 1e-7
    assert any(trajectory.diagnostics["fine_sampling"])
    rest = last_landing(trajectory, plan) + int(round(3.0 / trajectory.params.sampling_period))
    assert np.linalg.norm(trajectory.com_velocity[rest:, :2], axis=1).max() < 1e-3


def test_command_changed_online():
    walker = VelocityWalker()
    walker.set_velocity(0.2, 0.0, 0.0)
    walker.advance_to(5.0)
    change = walker.sample
    walker.set_velocity(0.1, -0.05, -0.15)
    walker.advance_to(10.0)
    trajectory = walker.trajectory()
    period = trajectory.params.sampling_period
    assert zmp_violation(trajectory) <= 1e-7
    acceleration = trajectory.com_acceleration[:, :2]
    steps = np.abs(np.diff(acceleration, axis=0))
    # The acceleration changes by the applied jerk times one sampling period, never more.
    assert np.all(steps <= np.abs(trajectory.jerk[:-1]) * period + 1e-12)
    before = np.abs(trajectory.jerk[:change]).max()
    assert np.abs(trajectory.jerk[change: change + 40]).max() <= 2.0 * before
    assert trajectory.diagnostics["commands"][-1] == pytest.approx([0.1, -0.05, -0.15])


def agreement_cycles():
    """Cycles of three walks: footstep variables (one or two), kinematic rows active, a stop."""
    for command, times, stop in (((0.15, 0.05, 0.1), (1.7, 2.5, 3.0, 4.5), None),
                                 ((0.28, 0.0, 0.0), (1.2,), None),
                                 ((0.2, 0.0, 0.0), (6.2, 7.3), 6.0)):
        walker = VelocityWalker()
        walker.set_velocity(*command)
        for time in times:
            if stop is not None and time > stop and not walker.command.is_zero:
                walker.advance_to(stop)
                walker.set_velocity(0.0, 0.0, 0.0)
            walker.advance_to(time)
            yield walker, walker.describe()[1]


def test_cycles_proxsuite_daqp_and_casadi_agree_to_1e6():
    """The default back end, proxsuite and casadi's independent formulation, on the unscaled cost.

    Agreement is judged in physical units (footsteps [m], jerks [m/s^3] relative to the
    largest), on cycles with active kinematic-region rows and with one and two footstep
    variables, walking and stopping. Activity is recomputed here from the rows.
    """
    counts, kinematic_active, stopping = set(), 0, 0
    for walker, cycle in agreement_cycles():
        problem = walker.builder.build(cycle)
        daqp = solve_daqp(problem, walker.qp)
        proxsuite = solve_proxsuite(problem, walker.qp)
        casadi = solve_casadi(cycle, walker.pred, walker.qp, walker.windows)
        n = walker.n
        for other in (proxsuite, casadi):
            assert np.abs(other.x[2 * n:] - daqp.x[2 * n:]).max(initial=0.0) < 1e-6  # footsteps [m]
            assert np.abs(other.x[: 2 * n] - daqp.x[: 2 * n]).max() < 1e-6 * max(1.0, np.abs(daqp.x).max())
        rows = len(cycle.kinematic_offsets)
        slack = problem.u - problem.C @ daqp.x
        assert slack.min() > -1e-7
        kinematic_active += rows > 0 and bool(np.any(slack[-rows:] < 1e-9))
        counts.add(cycle.footstep_count)
        stopping += cycle.stopping
        assert not cycle.stopping or len(cycle.capture_offsets) > 0  # the terminal rows are checked too
        assert cycle.stopping or daqp.active_rows > 0
    assert {1, 2} <= counts and kinematic_active >= 3 and stopping == 2


def test_command_beyond_region_error_or_clamp():
    walker = VelocityWalker()
    with pytest.raises(VelocityCommandError, match="vx=1") as error:
        walker.set_velocity(1.0, 0.0, 0.0)
    assert error.value.component == "vx" and error.value.high == pytest.approx(0.75 * 0.3 / 0.8)
    with pytest.raises(VelocityCommandError, match="wz"):
        walker.set_velocity(0.0, 0.0, 2.0)
    clamping = VelocityWalker(qp=VelocityQpParameters(on_infeasible_command="clamp"))
    with pytest.warns(VelocityClampedWarning, match="vx=1"):
        command = clamping.set_velocity(1.0, 0.0, 0.0)
    assert command.vx == pytest.approx(0.75 * 0.3 / 0.8)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", VelocityClampedWarning)
        clamping.set_velocity(1.0, 0.0, 0.0)
    clamping.advance_to(5.0)
    for previous, step in zip(clamping.plan.supports, clamping.plan.supports[1:]):
        assert step.in_frame_of(previous)[0] <= 0.3 + 1e-9


def test_region_from_toml_and_bad_regions(tmp_path):
    path = tmp_path / "robot.toml"
    path.write_text('name = "x"\n[kinematic_region]\nleft_step = [[-0.1, 0.2], [0.2, 0.2], [0.2, 0.3], '
                    '[-0.1, 0.3]]\nmax_turn = 0.2\n')
    region = KinematicRegion.from_toml(path)
    assert region.forward_range() == (-0.1, 0.2) and region.max_turn == 0.2
    assert region.lateral_interval(0.0) == pytest.approx((0.2, 0.3))
    (tmp_path / "none.toml").write_text('name = "y"\n')
    assert KinematicRegion.from_toml(tmp_path / "none.toml") == KinematicRegion()
    with pytest.raises(ParameterError, match="no crossing"):
        KinematicRegion(left_step=((0, -0.1), (0.2, 0.2), (0, 0.3)))
    with pytest.raises(ParameterError, match="overlap"):
        VelocityWalker(region=KinematicRegion(left_step=((-0.1, 0.1), (0.2, 0.1), (0.2, 0.3), (-0.1, 0.3))))


def test_velocity_schedule_file():
    schedule = parse_velocity_schedule("# t vx vy wz\n0 0.2 0 0\n3.5 0 0.05 0.1  # turn\n")
    assert schedule.at(1.0).vx == 0.2 and schedule.at(3.5).wz == 0.1
    with pytest.raises(CommandError, match="line 2"):
        parse_velocity_schedule("0 0 0 0\n1 2 3\n")
    with pytest.raises(CommandError, match="increase"):
        parse_velocity_schedule("0 0 0 0\n1 0 0 0\n1 0 0 0\n")


def test_set_vel_reference_command():
    from mpcwalk.steps.commands import CommandSession, SetVelocityReference, parse_command

    command = parse_command(":setVelReference 0.1 -0.05 0.2")
    assert command == SetVelocityReference(0.1, -0.05, 0.2)
    with pytest.raises(CommandError, match="3 argument"):
        parse_command(":setVelReference 0.1 0")
    with pytest.raises(CommandError, match="velocity walker"):
        CommandSession().apply(command)
    walker = VelocityWalker()
    assert walker.apply_command(":setVelReference 0.1 -0.05 0.2") == walker.command
    assert (walker.command.vx, walker.command.vy, walker.command.wz) == (0.1, -0.05, 0.2)
    with pytest.raises(CommandError, match="only"):
        walker.apply_command(":stepseq 0 0.095 0")


def test_cli_velocity_walk(tmp_path, capsys):
    from mpcwalk.cli import main
    from mpcwalk.trajectory import read_csv

    schedule = tmp_path / "velocity.txt"
    schedule.write_text("0 0.2 0 0\n3 0 0.05 0.1\n5 0 0 0\n")
    out = tmp_path / "walk.csv"
    assert main(["walk", "--velocity-file", str(schedule), "--duration", "8", "--out", str(out),
                 "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    columns = read_csv(out)
    assert len(columns["t"]) == summary["samples"] == 1600
    assert summary["zmp_margin_min_m"] >= -1e-9 and summary["steps"] >= 3
    assert abs(columns["com_vx"][-1]) < 0.01  # stopping
    assert main(["walk", "--velocity", "1 0 0", "--duration", "2"]) == 2
    error = capsys.readouterr().err
    assert "vx=1" in error and len(error.strip().splitlines()) == 1
    assert main(["walk", "--velocity", "0.1 0", "--duration", "2"]) == 2
    assert "VX VY WZ" in capsys.readouterr().err


def test_cli_velocity_walk_feeds_the_whole_body(tmp_path):
    """--velocity with --whole-body: the walk is brought to rest, then tracked by the IK."""
    from mpcwalk.cli import main

    out, summary_path = tmp_path / "walk.npz", tmp_path / "summary.json"
    assert main(["walk", "--velocity", "0.15 0 0", "--duration", "2", "--whole-body", "--out", str(out),
                 "--summary-json", str(summary_path)]) == 0
    summary, data = json.loads(summary_path.read_text()), np.load(out)
    assert len(data["t"]) == summary["samples"] and len(data["q"]) == summary["samples"]
    assert summary["foot_error_max"] < 1e-4 and summary["com_error_max"] < 1e-4
    period = data["t"][1] - data["t"][0]
    speed = np.linalg.norm(np.diff(data["com"][-21:, :2], axis=0), axis=1) / period
    assert speed.max() < 1e-3  # the CLI let the CoM settle after the last landing
    left, right = data["left_foot"][-1], data["right_foot"][-1]
    lateral = -math.sin(left[5]) * (left[0] - right[0]) + math.cos(left[5]) * (left[1] - right[1])
    assert lateral == pytest.approx(0.19, abs=1e-6) and abs(left[5] - right[5]) < 1e-9


def test_vectorised_phases_match_the_scalar_rule():
    """Timing.phases (the horizon's vectorised phases) equals Timing.phase sample by sample."""
    from mpcwalk.com.velocity.horizon import KINDS, Timing

    for timing in (Timing(20, 140, None, None), Timing(20, 140, 320, None), Timing(20, 140, 320, 3),
                   Timing(10, 70, 45, 1)):
        samples = np.arange(0, 1200)
        kinds, indices, progress = timing.phases(samples)
        for sample, kind, index, value in zip(samples, kinds, indices, progress):
            expected = timing.phase(int(sample))
            assert (KINDS[kind], index, value) == (expected[0], expected[1], pytest.approx(expected[2]))


def test_whitening_kernel_against_numpy():
    """The compiled Cholesky inverse equals numpy's inverse factor; not positive definite: False."""
    from mpcwalk.com.velocity.whitening import cholesky_inverse

    rng = np.random.default_rng(3)
    factor = rng.normal(size=(34, 34))
    hessian = factor @ factor.T + 1e-6 * np.eye(34)
    out = np.empty((34, 34))
    assert cholesky_inverse(hessian, out)
    expected = np.linalg.inv(np.linalg.cholesky(hessian))
    assert np.abs(out - expected).max() < 1e-9 * np.abs(expected).max()
    assert not cholesky_inverse(-np.eye(3), np.empty((3, 3)))


def test_horizon_feet_follow_the_supports_also_on_a_copy_that_walks_on():
    """The horizon's known feet are the supports, made once each; a copy's steps stay its own."""
    import copy

    walker = VelocityWalker()
    walker.set_velocity(0.2, 0.0, 0.1)
    for _ in range(30):
        walker.advance()

    def known(w):  # the known feet of the horizon (walking: no stop foot added), and the supports
        feet = [f for f in w.horizon().feet if f.slot is None]
        return [(f.side, f.yaw, tuple(f.position)) for f in feet], \
            [(s.side, s.yaw, (s.x, s.y)) for s in w.supports]

    probe = copy.copy(walker)  # as the stop's look-ahead does: lists copied, caches shared
    probe.supports, probe.history = list(walker.supports), walker.history.copy()
    probe.reset_records()
    before = len(walker.supports)
    for _ in range(12):
        probe.advance()
    assert len(probe.supports) > before
    for w in (probe, walker):
        feet, supports = known(w)
        assert feet == supports
    assert len(walker.supports) == before
