"""mpcwalk.sim.stepping: step adjustment by the capture point, against hand computations and rollouts."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import minimize

from mpcwalk.com.pipeline import plan_from_steps
from mpcwalk.com.velocity.params import KinematicRegion
from mpcwalk.errors import ParameterError
from mpcwalk.geometry import signed_distance_inside
from mpcwalk.params import WalkingParameters
from mpcwalk.sim.stabilizer import clamp_to_polygon
from mpcwalk.sim.stepping import (
    StepAdjuster,
    clamp_landing,
    landing_move,
    retargeted_reference,
    shifted_plan,
    touchdown_dcm,
)
from mpcwalk.steps.footsteps import Footstep, Side
from mpcwalk.steps.reference import zmp_reference
from mpcwalk.steps.schedule import PhaseKind

OMEGA = 3.0


def _lipm_dcm(com, velocity, zmp, duration):
    """Capture point after ``duration`` of c'' = w^2 (c - p), integrated numerically (scipy)."""
    def rhs(_, y):
        return [y[2], y[3], *(OMEGA**2 * (y[:2] - zmp))]

    end = solve_ivp(rhs, (0.0, duration), [*com, *velocity], rtol=1e-11, atol=1e-12).y[:, -1]
    return end[:2] + end[2:] / OMEGA


def test_touchdown_dcm_hand_computed_and_against_a_rollout():
    # xi = 0.1 m ahead of a ZMP at the origin, 0.5 s: 0.1 e^1.5 = 0.448169 m.
    assert touchdown_dcm([0.1, 0.0], [0.0, 0.0], OMEGA, 0.5) == pytest.approx([0.448169, 0.0], abs=1e-6)
    com, velocity, zmp = np.array([0.02, -0.01]), np.array([0.3, 0.1]), np.array([0.05, 0.02])
    predicted = touchdown_dcm(com + velocity / OMEGA, zmp, OMEGA, 0.37)
    assert predicted == pytest.approx(_lipm_dcm(com, velocity, zmp, 0.37), abs=1e-8)


def test_landing_move_hand_computed():
    # delta 0.1 m forward, T = 0.5 s: e = e^1.5 = 4.481689, u* = 0.1 e / (e - 1) = 0.128722 beyond the
    # 0.05 m the ankle may take, the step takes (u* - 0.05) (e - 1) = 0.1 e - 0.05 (e - 1)
    # = 0.448169 - 0.174084 = 0.274084 m.
    move = landing_move([0.1, 0.0], (0.05, 0.03), 0.0, OMEGA, 0.5)
    assert move == pytest.approx([0.274084, 0.0], abs=1e-6)
    # Within the ankle's reach: no move.
    assert landing_move([0.02, 0.01], (0.05, 0.03), 0.0, OMEGA, 0.5) == pytest.approx([0.0, 0.0])


def test_landing_move_catches_the_capture_point_in_a_rollout():
    """The plan's foot lands 0.25 m ahead of its ZMP; a pushed CoM (its capture point off by delta) with
    the ZMP at the edge of the reach and the moved landing meets the plan's touchdown offset."""
    reach, yaw, remaining = np.array([0.08, 0.04]), 0.4, 0.45
    com, velocity = np.array([0.0, 0.0]), np.array([0.35, 0.05])
    zmp_plan = np.array([-0.05, 0.0])
    landing_plan = np.array([0.25, -0.2])
    plan_offset = _lipm_dcm(com, velocity, zmp_plan, remaining) - landing_plan
    pushed = velocity + np.array([0.30, 0.25])  # the push's velocity change
    delta = (pushed - velocity) / OMEGA
    move = landing_move(delta, reach, yaw, OMEGA, remaining)
    c, s = math.cos(yaw), math.sin(yaw)
    rotation = np.array([[c, -s], [s, c]])
    wanted = rotation.T @ delta * math.exp(OMEGA * remaining) / math.expm1(OMEGA * remaining)
    assert np.all(np.abs(wanted) > reach)  # beyond the ankle on both axes here
    ankle = rotation @ np.clip(wanted, -reach, reach)
    touchdown = _lipm_dcm(com, pushed, zmp_plan + ankle, remaining)
    assert touchdown - (landing_plan + move) == pytest.approx(plan_offset, abs=1e-7)


def test_nearest_point_of_the_step_region_against_scipy():
    region = KinematicRegion().vertices(Side.LEFT)
    rng = np.random.default_rng(3)
    for point in rng.uniform(-0.6, 0.6, size=(20, 2)):
        mine = clamp_to_polygon(point, region)
        assert signed_distance_inside(mine, region) >= -1e-9
        best = minimize(lambda q, p=point: np.sum((q - p) ** 2), region.mean(axis=0),
                        constraints=[{"type": "ineq", "fun": lambda q: signed_distance_inside(q, region)}],
                        method="SLSQP", options={"ftol": 1e-14})
        assert np.linalg.norm(mine - point) == pytest.approx(np.linalg.norm(best.x - point), abs=1e-6)


def test_clamp_landing_hand_computed():
    region = KinematicRegion()  # left foot from a right stance: x in [-0.2, 0.3], y in [0.18, 0.4]
    stance = Footstep(1.0, 0.0, 0.0, Side.RIGHT)
    far = clamp_landing(Footstep(1.5, 0.1, 0.0, Side.LEFT), stance, region)
    assert (far.x, far.y) == pytest.approx((1.3, 0.18))
    crossing = clamp_landing(Footstep(1.1, -0.05, 0.0, Side.LEFT), stance, region)
    assert (crossing.x, crossing.y) == pytest.approx((1.1, 0.18))  # no crossing
    inside = Footstep(1.2, 0.25, 0.1, Side.LEFT)  # (0.224, 0.229) in its own frame
    assert clamp_landing(inside, stance, region) == inside
    # A stance turned by 90 deg: the region turns with it (its x axis is the world's y).
    turned = Footstep(0.0, 0.0, math.pi / 2, Side.RIGHT)
    moved = clamp_landing(Footstep(0.0, 0.5, math.pi / 2, Side.LEFT), turned, region)
    assert (moved.x, moved.y) == pytest.approx((-0.18, 0.3))


@pytest.fixture(scope="module")
def walk():
    params = WalkingParameters()
    plan = plan_from_steps("0 0.095 0  0.2 -0.19 0  0.2 0.19 0  0 -0.19 0", params)
    return params, plan, zmp_reference(plan, params)


def test_retargeted_swing_is_continuous_and_lands_on_the_moved_foot(walk):
    params, plan, reference = walk
    single = [p for p in reference.schedule.phases if p.kind is PhaseKind.SINGLE][1]
    sample = single.start_sample + single.sample_count // 2
    moved = retargeted_reference(reference, shifted_plan(plan, 2, (0.08, 0.03)), sample)
    swing = moved.left_foot if single.support_side is Side.RIGHT else moved.right_foot
    old = reference.left_foot if single.support_side is Side.RIGHT else reference.right_foot
    assert np.array_equal(swing[:sample], old[:sample])
    assert np.array_equal(moved.zmp[:sample], reference.zmp[:sample])
    landing = plan.supports[2].position + [0.08, 0.03]
    assert swing[single.end_sample - 1, :2] == pytest.approx(landing)
    velocity_old = (old[sample] - old[sample - 1])[:2]
    velocity_new = (swing[sample] - swing[sample - 1])[:2]
    assert np.linalg.norm(velocity_new - velocity_old) < 1e-4  # 5 ms, quintic blend: tiny
    assert swing[sample:single.end_sample, 2] == pytest.approx(old[sample:single.end_sample, 2])
    on_landing = moved.schedule.phases[moved.phase_index[single.end_sample] + 1]
    assert on_landing.kind is PhaseKind.SINGLE
    assert on_landing.polygon.mean(axis=0) == pytest.approx(landing)  # the moved sole
    later = moved.schedule.plan.supports[3].position - plan.supports[3].position
    assert later == pytest.approx([0.08, 0.03])


def test_adjuster_leaves_a_walk_on_its_plan_alone_and_moves_a_pushed_one(walk):
    params, plan, reference = walk
    omega = math.sqrt(params.gravity / params.com_height)
    from mpcwalk.com.pipeline import generate

    planned = generate(reference, params, "preview")
    dcm = planned.com_position[:, :2] + planned.com_velocity[:, :2] / omega
    adjuster = StepAdjuster(reference, dcm, omega, KinematicRegion(), (0.085, 0.04), 0.1)
    for k in range(reference.sample_count):
        assert adjuster.update(k, k * params.sampling_period, dcm[k]) is None
    single = [p for p in reference.schedule.phases if p.kind is PhaseKind.SINGLE][1]
    k = single.start_sample + 40
    remaining = (single.end_sample - k) * params.sampling_period
    pushed = dcm[k] + [0.08, 0.0]
    new = adjuster.update(k, 1.0, pushed)
    assert new is not None and adjuster.reference is new
    expected = landing_move([0.08, 0.0], (0.085, 0.04), plan.supports[1].yaw, omega, remaining)
    (move,) = adjuster.adjustments
    assert move.step_index == 2 and move.sample == k
    assert move.displacement == pytest.approx(expected)
    assert new.schedule.plan.supports[2].position == pytest.approx(plan.supports[2].position + expected)


def test_parameter_errors(walk):
    from mpcwalk.sim import ControlParameters

    _, plan, _ = walk
    with pytest.raises(ParameterError, match="step_zmp_margin"):
        ControlParameters(step_zmp_margin=-0.01)
    with pytest.raises(ParameterError, match="step_lock_time"):
        ControlParameters(step_lock_time=math.nan)
    with pytest.raises(ParameterError, match="index"):
        shifted_plan(plan, 0, (0.1, 0.0))
    with pytest.raises(ParameterError, match="remaining"):
        touchdown_dcm([0.0, 0.0], [0.0, 0.0], OMEGA, -0.1)
    with pytest.raises(ParameterError, match="step_zmp_margin_fraction"):
        ControlParameters(step_zmp_margin_fraction=1.0)
    with pytest.raises(ParameterError, match="step_zmp_margin_max"):
        ControlParameters(step_zmp_margin_max=-0.01)
    for margin in (0.07, 0.2):  # hrp2like's sole is 0.14 m wide: no lateral reach left
        with pytest.raises(ParameterError, match="step_zmp_margin.*0.07 m"):
            ControlParameters(step_zmp_margin=margin).step_reach(WalkingParameters())
    assert ControlParameters(step_zmp_margin=0.069).step_reach(WalkingParameters()) == \
        pytest.approx((0.046, 0.001))


def _sole_half_sizes(robot):
    """``(length / 2, width / 2)`` of ``robots/ROBOT/robot.toml``'s ``[feet]``, read with tomllib."""
    import tomllib
    from pathlib import Path

    with open(Path(__file__).resolve().parents[1] / "robots" / robot / "robot.toml", "rb") as stream:
        feet = tomllib.load(stream)["feet"]
    return feet["length"] / 2, feet["width"] / 2


@pytest.mark.parametrize("robot", ["hrp2like", "talos", "g1"])
def test_step_reach_by_the_sole_rule(robot):
    """The default margins are min(3 cm, half the sole's half size) per axis, the sole from the
    robot's TOML read here independently: 3 cm on both axes of hrp2like's and Talos's soles (as
    before the rule), 3 cm along and 1.25 cm across G1's 5 cm wide one; an explicit margin overrides."""
    from mpcwalk.sim import ControlParameters, robot_walking_parameters

    params = robot_walking_parameters(None, robot)
    halves = _sole_half_sizes(robot)
    assert (params.foot_length / 2, params.foot_width / 2) == pytest.approx(halves)
    margins = ControlParameters().step_margins(params)
    expected = {"hrp2like": (0.03, 0.03), "talos": (0.03, 0.03), "g1": (0.03, halves[1] / 2)}[robot]
    assert margins == pytest.approx(expected)
    assert ControlParameters().step_reach(params) == pytest.approx(np.subtract(halves, expected))
    assert ControlParameters(step_zmp_margin=0.01).step_reach(params) == \
        pytest.approx(np.subtract(halves, 0.01))
    assert ControlParameters(step_zmp_margin_fraction=0.2).step_margins(params) == \
        pytest.approx(np.minimum(0.03, 0.2 * np.array(halves)))


def test_the_loop_gives_the_adjuster_the_reach_of_the_robots_sole(monkeypatch):
    """G1 standing briefly: the loop's step adjuster gets the sole rule's reach of G1's TOML sole, or
    the explicit margin's, and an explicit margin of the sole's half width is refused, naming it."""
    pytest.importorskip("mujoco")
    from mpcwalk.sim import ControlParameters, SimulationParameters, loop, robot_walking_parameters, simulate
    from mpcwalk.sim.setup import standing_plan

    reaches = []

    class Recording(StepAdjuster):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            reaches.append(self.reach)

    monkeypatch.setattr(loop, "StepAdjuster", Recording)
    plan = standing_plan(robot_walking_parameters(None, "g1"))
    sim = SimulationParameters(settle_time=0.05)
    half_length, half_width = _sole_half_sizes("g1")
    explicit = ControlParameters(step_zmp_margin=0.005)
    for control, expected in ((None, (half_length - 0.03, half_width / 2)),
                              (explicit, (half_length - 0.005, half_width - 0.005))):
        simulate(plan, robot="g1", generator="preview", sim=sim, control=control)
        np.testing.assert_allclose(reaches[-1], expected, atol=1e-12)
    with pytest.raises(ParameterError, match="step_zmp_margin"):
        simulate(plan, robot="g1", generator="preview", sim=sim,
                 control=ControlParameters(step_zmp_margin=half_width))


def test_clamp_landing_keeps_the_plans_own_step():
    region = KinematicRegion()
    stance = Footstep(0.0, 0.0, 0.0, Side.RIGHT)
    planned = Footstep(0.35, 0.19, 0.0, Side.LEFT)  # 5 cm beyond the region's front edge
    assert clamp_landing(planned, stance, region, planned) == planned
    further = clamp_landing(Footstep(0.45, 0.19, 0.0, Side.LEFT), stance, region, planned)
    assert (further.x, further.y) == pytest.approx((0.35, 0.19))  # the hull's vertex is the plan's step


def _sole_centres(result, frame):
    """``(K, 2)`` sole centre of the simulated robot (pinocchio forward kinematics of the record)."""
    from mpcwalk.sim.figure import simulated_frame_transforms

    return simulated_frame_transforms(result, frame)[:, :2, 3]


def test_a_push_the_fixed_footsteps_fall_on_is_survived_by_moving_the_landing():
    """Study walk, 130 N forward for 0.1 s in the middle of the second single support (right stance):
    the default QP loop falls with fixed footsteps (at 4.98 s; 110 N, which it falls on on the 20 ms
    contact, it survives on the default 10 ms one); with step adjustment (the default) it stands,
    moving its landings by more than 1 cm (the simulated sole, by forward kinematics, lands nearer the
    moved landing than the plan's), the CoP recomputed from the contact forces stays in the moved
    soles in contact, grown by the landing error of those soles, and the CoM ends within 1 cm of the
    moved plan's end."""
    pytest.importorskip("mujoco")
    from mpcwalk.body.robots import robot_description
    from mpcwalk.geometry import convex_hull
    from mpcwalk.sim import ControlParameters, Disturbances, Push, SimulationParameters, simulate
    from mpcwalk.sim.push_setting import study_steps
    from mpcwalk.sim.setup import robot_walking_parameters

    params = robot_walking_parameters(None, "hrp2like")
    plan = plan_from_steps(study_steps(params.feet_spacing), params)
    reference = zmp_reference(plan, params)
    single = [p for p in reference.schedule.phases if p.kind is PhaseKind.SINGLE][1]
    assert single.support_side is Side.RIGHT
    push_time = (single.start_sample + single.sample_count // 2) * params.sampling_period
    pushes = Disturbances(pushes=(Push(push_time, 130.0, 0.0, 0.1),))
    settings = dict(disturbances=pushes, sim=SimulationParameters(settle_time=0.5), fit_to_robot=False)
    assert ControlParameters().step_adjustment
    fixed = simulate(plan, params, control=ControlParameters(step_adjustment=False), **settings)
    assert not fixed.summary["upright"]
    assert not fixed.summary["step_adjustments"]
    moved = simulate(plan, params, **settings)
    summary = moved.summary
    assert summary["upright"], summary
    first = summary["step_adjustments"][0]
    assert first["step_index"] == 2 and first["time"] >= push_time
    assert first["displacement"][0] > 0.0  # forward, with the push
    description = robot_description("hrp2like")
    length, width = description.foot_length, description.foot_width
    right = _sole_centres(moved, description.right_foot_frame)
    left = _sole_centres(moved, description.left_foot_frame)
    # The landing moved most at its touchdown (the first ones' forward moves are taken back before
    # their touchdown on the 10 ms contact; later landings move), and the simulated sole lands there.
    singles = [p for p in reference.schedule.phases if p.kind is PhaseKind.SINGLE]
    landings = []
    for index, phase in enumerate(singles):
        if phase.end_sample * params.sampling_period < push_time:
            continue
        side = "right" if phase.support_side is Side.LEFT else "left"
        recorded = (moved.left_foot if side == "left" else moved.right_foot)[phase.end_sample, :2]
        shift = np.linalg.norm(recorded - plan.supports[index + 1].position)
        landings.append((shift, phase.end_sample, side, recorded, plan.supports[index + 1].position))
    shift, touchdown, side, landing, planned_landing = max(landings, key=lambda landing: landing[0])
    assert shift > 0.01
    simulated = left if side == "left" else right
    after = slice(touchdown + 20, min(touchdown + 100, moved.sample_count))  # on the landed foot
    # it follows the move: nearer the moved landing than the plan's, by half (130 N: 3.5 cm off the
    # moved landing, 8.5 cm off the plan's, after a 5.5 cm move)
    off_moved = np.linalg.norm(simulated[after] - landing, axis=1)
    off_plan = np.linalg.norm(simulated[after] - planned_landing, axis=1)
    assert (off_moved < 0.5 * off_plan).all()
    errors = {"left": np.linalg.norm(left - moved.left_foot[:, :2], axis=1),
              "right": np.linalg.norm(right - moved.right_foot[:, :2], axis=1)}
    checked = 0
    for k in range(10, moved.sample_count):
        loaded = [(side, force) for side, force in (("left", moved.force_left[k, 2]),
                                                    ("right", moved.force_right[k, 2])) if force > 5.0]
        if not loaded:
            continue
        corners, cop, total, grow = [], np.zeros(2), 0.0, 0.0
        for side, force in loaded:
            pose = (moved.left_foot if side == "left" else moved.right_foot)[k]
            c, s = np.cos(pose[5]), np.sin(pose[5])
            corners += [pose[:2] + [c * dx - s * dy, s * dx + c * dy]
                        for dx in (-length / 2, length / 2) for dy in (-width / 2, width / 2)]
            cop += force * (moved.cop_left if side == "left" else moved.cop_right)[k]
            total += force
            grow = max(grow, errors[side][k])
        margin = signed_distance_inside(cop / total, convex_hull(np.array(corners)))
        assert margin > -grow - 1e-3, (moved.time[k], margin, grow)
        checked += 1
    assert checked > 0.9 * moved.sample_count
    # The summary's final CoM error to the moved plan: the offline plan's final CoM shifted by the
    # move of the final feet's midpoint (recomputed here from the recorded feet and the plan).
    final_left, final_right = plan.final_feet()
    shift = 0.5 * (moved.left_foot[-1, :2] + moved.right_foot[-1, :2]
                   - final_left.position - final_right.position)
    expected = np.linalg.norm(moved.com_measured[-1, :2] - moved.com_planned[-1, :2] - shift)
    assert summary["com_error_final_moved"] == pytest.approx(expected, abs=1e-9)
    assert expected < 0.01 < summary["com_error_final"]  # on the moved plan, off the offline one
