"""Whole-body IK (placo): parameters, walk modes, arm swing, CLI and HTML export.

Every check of the IK's output uses pinocchio's forward kinematics on the returned
configurations, never the solver's own diagnostics.
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np
import pinocchio as pin  # noqa: E402
import placo  # noqa: E402,F401
import pytest

from mpcwalk.body.arm_swing import (  # noqa: E402
    WalkMode,
    com_height_offsets,
    interpolate_waypoints,
    single_support_phases,
)
from mpcwalk.body.robots import ROOT_JOINT, robot_description  # noqa: E402
from mpcwalk.body.wholebody import JointTrajectory, WholeBodyGenerator, WholeBodyParameters  # noqa: E402
from mpcwalk.com.preview import PreviewController, compute_gains  # noqa: E402
from mpcwalk.errors import MpcwalkError, ParameterError  # noqa: E402
from mpcwalk.params import WalkingParameters  # noqa: E402
from mpcwalk.steps.reference import zmp_reference  # noqa: E402

from .cases import straight_plan  # noqa: E402

PARAMS = WalkingParameters(final_phase_time=1.0)


@pytest.fixture(scope="module")
def hrp2like():
    return robot_description("hrp2like")


@pytest.fixture(scope="module")
def short_walk():
    """Four 0.2 m steps then the feet together (about 6 s)."""
    reference = zmp_reference(straight_plan(4, 0.2), PARAMS)
    return PreviewController(compute_gains()).run(reference)


def forward(model, q, frame):
    data = model.createData()
    frame_id = model.getFrameId(frame)
    positions = []
    for qk in q:
        pin.framesForwardKinematics(model, data, qk)
        positions.append(data.oMf[frame_id].translation.copy())
    return np.array(positions)


def centre_of_mass(model, q):
    data = model.createData()
    return np.array([pin.centerOfMass(model, data, qk) for qk in q])


def in_frame(model, q, frame_a, frame_b):
    """Position of frame_b in frame_a for every configuration."""
    data = model.createData()
    a, b = model.getFrameId(frame_a), model.getFrameId(frame_b)
    out = []
    for qk in q:
        pin.framesForwardKinematics(model, data, qk)
        out.append(data.oMf[a].actInv(data.oMf[b]).translation.copy())
    return np.array(out)


@pytest.mark.parametrize("changes", [
    {"com_weight": -1.0}, {"momentum_weight": float("nan")}, {"momentum_selection": (True,) * 5},
    {"iterations_per_sample": 0}, {"mode": 1}, {"mode": WalkMode.HIP_HEIGHT},
    {"mode": WalkMode.UPPER_BODY_EXTERNAL}, {"mode": WalkMode.UPPER_BODY_WAYPOINTS},
])
def test_bad_parameters_are_rejected(changes):
    with pytest.raises(ParameterError):
        WholeBodyParameters(**changes)


def test_single_support_phases_and_height_schedule(short_walk):
    phases = single_support_phases(short_walk.support)
    assert len(phases) == 5  # four steps and the closing step
    single = PARAMS.samples("single_support_time")
    assert all(count == single for _, count in phases)
    for start, count in phases:
        assert set(short_walk.support[start:start + count]) in ({"left"}, {"right"})
        assert short_walk.support[start - 1] == "double"
    offsets = com_height_offsets(short_walk, WholeBodyParameters(
        mode=WalkMode.HIP_HEIGHT, com_height_offsets=(-0.02, -0.04)))
    assert np.all(offsets[:phases[0][0]] == 0.0)
    (s0, n0), (s1, n1) = phases[:2]
    assert offsets[s0 + n0 - 1] == pytest.approx(-0.02)
    assert offsets[s1 + n1 - 1] == pytest.approx(-0.04)
    assert offsets[-1] == pytest.approx(-0.04)  # the last offset is held
    assert np.all(np.abs(np.diff(offsets)) < 0.04 / n1 * 2.0)  # smooth quintic, no jump
    assert not com_height_offsets(short_walk, WholeBodyParameters()).any()


def test_waypoint_interpolation():
    hook = interpolate_waypoints([(1.0, {"a": 0.0, "b": 1.0}), (2.0, {"a": 1.0}), (3.0, {"a": -1.0})])
    q = np.zeros(3)
    assert hook(0.0, q) == {"a": 0.0, "b": 1.0}
    assert hook(2.0, q)["a"] == pytest.approx(1.0)
    assert hook(1.5, q)["a"] == pytest.approx(0.5)  # quintic midpoint
    assert hook(9.0, q) == {"a": -1.0, "b": 1.0}
    eps = 1e-4  # zero velocity at a way-point
    assert abs(hook(2.0 + eps, q)["a"] - hook(2.0 - eps, q)["a"]) < 1e-6
    with pytest.raises(ParameterError):
        interpolate_waypoints([(1.0, {"a": 0.0}), (1.0, {"a": 1.0})])


def test_walk_modes_follow_their_targets(hrp2like, short_walk):
    times = short_walk.time
    hook_calls = []

    def hook(t, q):
        hook_calls.append((t, q.shape))
        return {"head_yaw": 0.3 * math.sin(2.0 * t)}

    runs = {
        "height": WholeBodyParameters(mode=WalkMode.HIP_HEIGHT, com_height_offsets=(-0.03,)),
        "waypoints": WholeBodyParameters(mode=WalkMode.UPPER_BODY_WAYPOINTS, upper_body_waypoints=(
            (1.0, {"chest_yaw": 0.0}), (3.0, {"chest_yaw": 0.2}), (5.0, {"chest_yaw": -0.1}))),
        "hook": WholeBodyParameters(mode=WalkMode.UPPER_BODY_EXTERNAL, upper_body_hook=hook),
    }
    results = {name: WholeBodyGenerator(hrp2like, p).solve(short_walk) for name, p in runs.items()}
    model = WholeBodyGenerator(hrp2like).model

    height = results["height"]
    offsets = com_height_offsets(short_walk, runs["height"])
    com = centre_of_mass(model, height.q)
    assert np.abs(com[:, 2] - (PARAMS.com_height + offsets)).max() < 2e-3
    assert offsets[-1] == pytest.approx(-0.03)

    chest = results["waypoints"].joint("chest_yaw")
    for t, angle in ((3.0, 0.2), (5.0, -0.1)):
        assert chest[np.searchsorted(times, t)] == pytest.approx(angle, abs=0.02)

    head = results["hook"].joint("head_yaw")
    called_at = sorted({t for t, _ in hook_calls})  # every sample (the first one twice)
    np.testing.assert_allclose(called_at, times)
    assert hook_calls[0][1] == (model.nq,)
    assert np.abs(head - 0.3 * np.sin(2.0 * times)).max() < 0.02

    bad = WholeBodyParameters(mode=WalkMode.UPPER_BODY_EXTERNAL,
                              upper_body_hook=lambda t, q: {"no_such_joint": 0.0})
    with pytest.raises(ParameterError, match="no_such_joint"):
        WholeBodyGenerator(hrp2like, bad).solve(short_walk)


def test_arm_swing_follows_the_feet_and_reduces_vertical_momentum(hrp2like, short_walk):
    from mpcwalk.body.multibody import centroidal_momentum, finite_difference_motion

    gain = -1.0
    plain = WholeBodyGenerator(hrp2like, WholeBodyParameters())
    swing = WholeBodyGenerator(hrp2like, WholeBodyParameters(arm_swing_gain=gain))
    model = plain.model
    peaks = {}
    for name, generator in (("plain", plain), ("swing", swing)):
        joints = generator.solve(short_walk)
        v, _ = finite_difference_motion(model, joints.q, joints.sampling_period)
        data = model.createData()
        lz = [centroidal_momentum(model, data, qk, vk)[5] for qk, vk in zip(joints.q, v)]
        peaks[name] = np.abs(lz).max()
        if name == "swing":
            swung = joints
    assert peaks["swing"] < 0.6 * peaks["plain"]
    # The heuristic itself: hand x = hand x(0) + k (foot x - foot x(0)), waist frame.
    for side in ("left", "right"):
        hand = in_frame(model, swung.q, ROOT_JOINT, hrp2like.frames[f"{side}_hand"])[:, 0]
        foot = in_frame(model, swung.q, ROOT_JOINT, hrp2like.frames[f"{side}_foot"])[:, 0]
        expected = hand[0] + gain * (foot - foot[0])
        assert np.abs(hand - expected).max() < 0.01
        assert np.ptp(hand) > 0.2  # it does swing


def test_joint_trajectory_accessors(hrp2like, short_walk):
    generator = WholeBodyGenerator(hrp2like, WholeBodyParameters(initial_iterations=50))
    joints = generator.solve(short_walk)
    assert isinstance(joints, JointTrajectory)
    assert joints.q.shape == (short_walk.sample_count, generator.model.nq)
    assert joints.joint_names == tuple(generator.model.names)[2:]
    index = joints.joint_names.index("left_knee")
    np.testing.assert_array_equal(joints.joint("left_knee"), joints.q[:, 7 + index])
    with pytest.raises(ParameterError):
        joints.joint("elbow_of_nobody")
    # The walk starts standing: feet flat on the plan's standing feet, half-sitting CoM height.
    feet = forward(generator.model, joints.q[:1], hrp2like.foot_frame("left"))
    np.testing.assert_allclose(feet[0], short_walk.left_foot[0, :3], atol=1e-6)
    assert generator.standing_com_height() == pytest.approx(0.814, abs=2e-3)


def _cli_args(tmp_path, **changes):
    from mpcwalk.cli import common as cli
    from mpcwalk.cli.wholebody import add_wholebody_arguments

    parser = argparse.ArgumentParser()
    cli.add_walk_arguments(parser)
    parser.add_argument("--out")
    parser.add_argument("--plot")
    add_wholebody_arguments(parser)
    argv = ["--steps", "0 0.095 0  0.2 -0.19 0  0.2 0.19 0  0 -0.19 0", "--whole-body",
            "--two-stage", "--arm-swing", "--out", str(tmp_path / "walk.npz"),
            "--summary-json", str(tmp_path / "summary.json"), "--plot", str(tmp_path / "zmp.png"),
            "--html", str(tmp_path / "walk.html")]
    for key, value in changes.items():
        argv += [key, value]
    args = parser.parse_args(argv)
    params = cli.walking_parameters(args)
    plan, params = cli.footstep_plan(args, params)
    return args, plan, params, lambda reference, p: cli.generate(reference, p, "preview", args)


def test_cli_writes_npz_summary_plot_and_html(tmp_path, capsys):
    from mpcwalk.cli.wholebody import run_wholebody

    assert run_wholebody(*_cli_args(tmp_path)) == 0
    data = np.load(tmp_path / "walk.npz")
    count = len(data["t"])
    for key in ("t", "q", "com", "zmp_ref", "zmp_cart_table", "zmp_multibody", "left_foot",
                "right_foot"):
        assert len(data[key]) == count, key
    assert data["q"].shape == (count, 37) and data["left_foot"].shape == (count, 6)
    assert len(data["joint_names"]) == 30 and data["zmp_multibody"].shape == (count, 2)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["foot_error_max"] < 1e-3 and summary["com_error_max"] < 2e-3
    assert len(summary["zmp_multibody_error_max"]["after"]) == 2
    lz = summary["angular_momentum_z_peak"]
    assert lz["with_arm_swing"] < lz["without_arm_swing"]
    assert (tmp_path / "zmp.png").stat().st_size > 10_000
    html = (tmp_path / "walk.html").read_text()
    assert "MeshCat.Viewer" in html and html.count("handle_command_bytearray") > 20
    assert "multibody ZMP error max" in capsys.readouterr().out


def test_cli_rejects_bad_flags(tmp_path):
    from mpcwalk.cli.wholebody import run_wholebody, wholebody_parameters

    args = _cli_args(tmp_path, **{"--momentum-selection": "Px,Qz"})[0]
    with pytest.raises(MpcwalkError, match="Qz"):
        wholebody_parameters(args)
    args, plan, params, generator = _cli_args(tmp_path, **{"--out": str(tmp_path / "x.csv")})
    with pytest.raises(MpcwalkError, match="npz"):
        run_wholebody(args, plan, params, generator)
