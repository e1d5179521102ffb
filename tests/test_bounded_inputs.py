"""Bounded inputs: nonsense, overflow, NaN and bad files give a typed error, never a crash or a hang.

Every command-line case must exit with status 2, print exactly one line naming the parameter (or
flag, or file) and leave no file in the output folder; every library case must raise an
:class:`~mpcwalk.errors.MpcwalkError`.
"""

import json
import math
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpcwalk.bounds import PlausibleRanges
from mpcwalk.cli import main
from mpcwalk.com.gains_file import gains_from_ini, gains_from_json, gains_to_ini, gains_to_json, load_gains
from mpcwalk.com.mpc import QpWalkingMpc
from mpcwalk.com.preview import PreviewController, PreviewGains, compute_gains
from mpcwalk.com.qp.params import QpParameters
from mpcwalk.errors import (
    CommandError,
    FootstepError,
    GainsFileError,
    MissingDependency,
    MpcwalkError,
    ParameterError,
)
from mpcwalk.geometry import halfplanes
from mpcwalk.params import FeasibilityLimits, WalkingParameters
from mpcwalk.steps.commands import KNOWN_COMMANDS, run_script
from mpcwalk.steps.footsteps import check_feasibility, stepseq
from mpcwalk.steps.reference import zmp_reference
from mpcwalk.steps.script_file import MAX_SCRIPT_LINES, read_script_file

STEPS = "0 0.095 0 0.2 -0.19 0 0 0.19 0"

#: ``(arguments after "walk", a fragment the one-line message must contain)``.
WALK_CASES = [
    # Overflow tracebacks on main before this change.
    (["--single-support", "1e308"], "--single-support"),
    (["--double-support", "1e308"], "--double-support"),
    (["--preview-time", "1e308"], "--preview-time"),
    (["--generator", "qp", "--qp-horizon", "1e308"], "--qp-horizon"),
    (["--sampling-period", "1e-7"], "--sampling-period"),
    # The hang.
    (["--preview-time", "10000"], "plausible range 0 to 10 s"),
    # Nonsense that was accepted.
    (["--step-height", "5"], "--step-height"),
    (["--com-height", "1e-9"], "--com-height"),
    (["--gravity", "1e308"], "--gravity"),
    (["--steps", "0 0.095 360"], "dtheta=360"),
    (["--steps", "0 0.095 0 0.2 -0.19 -720"], "dtheta=-720"),
    (["--steps", "0 5 0"], "10 m"),
    (["--single-support", "0.005", "--double-support", "0.005"], "at least 20 sampling periods"),
    # The obvious ones.
    (["--com-height", "nan"], "finite"),
    (["--com-height", "inf"], "finite"),
    (["--com-height", "-0.8"], "must be > 0"),
    (["--gravity", "0"], "--gravity"),
    (["--sampling-period", "0"], "--sampling-period"),
    (["--com-height", "abc"], "invalid float value"),
    (["--steps", "0 0.095 0 0.2"], "groups of three"),
    (["--steps", "0 0.095 zero"], "numbers"),
    (["--generator", "qp", "--solver", "nosuch"], "daqp-direct"),
    (["--whole-body", "--robot", "nosuch"], "nosuch"),
    (["--generator", "nosuch"], "invalid choice"),
    # The automatic QP period of a too short double support.
    (["--generator", "qp", "--double-support", "0.005"], "--qp-period"),
    (["--generator", "qp", "--double-support", "0.035", "--qp-horizon", "1.6"], "1.61"),
]


def _one_line_error(capsys, argv, fragment):
    assert main(argv) == 2
    error = capsys.readouterr().err.splitlines()
    error = [line for line in error if not line.startswith("mpcwalk: QP period")]  # the period note
    assert len(error) == 1, error
    assert fragment in error[0], error[0]
    return error[0]


@pytest.mark.parametrize("arguments,fragment", WALK_CASES)
def test_walk_rejects_with_one_line_and_writes_nothing(arguments, fragment, tmp_path, capsys):
    out, plot = tmp_path / "walk.csv", tmp_path / "walk.png"
    extra = ["--out", str(out.with_suffix(".npz"))] if "--whole-body" in arguments else [
        "--out", str(out), "--plot", str(plot)]
    _one_line_error(capsys, ["walk", *arguments, *extra], fragment)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("arguments,fragment", [
    (["--out", "{tmp}/walk.txt"], "'.txt'"),
    (["--plot", "{tmp}/walk.bmp"], "'.bmp'"),
    (["--out", "{tmp}/missing/walk.csv"], "does not exist"),
    (["--out", "{tmp}/file.csv/walk.csv"], "does not exist"),
    (["--whole-body", "--out", "{tmp}/walk.csv"], ".npz"),
    (["--whole-body", "--html", "{tmp}/walk.htm"], ".html"),
])
def test_walk_rejects_bad_outputs_before_working(arguments, fragment, tmp_path, capsys):
    (tmp_path / "file.csv").write_text("not a folder")
    argv = ["walk", *(a.format(tmp=tmp_path) for a in arguments)]
    _one_line_error(capsys, argv, fragment)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file.csv"]


def test_commands_file_is_capped(tmp_path, capsys):
    _one_line_error(capsys, ["walk", "--commands", "/dev/zero"], "larger than")
    many = tmp_path / "many.txt"
    many.write_text("# nothing\n" * (MAX_SCRIPT_LINES + 1))
    _one_line_error(capsys, ["walk", "--commands", str(many)], "lines")
    binary = tmp_path / "binary.txt"
    binary.write_bytes(b":stepseq 0 0.095 0\n\xff\xfe")
    _one_line_error(capsys, ["walk", "--commands", str(binary)], "not a text file")
    huge_arc = tmp_path / "arc.txt"
    huge_arc.write_text(":arc 0 1 1e300 1\n")
    _one_line_error(capsys, ["walk", "--commands", str(huge_arc)], "1e+300 deg")
    with pytest.raises(CommandError):
        read_script_file(binary)


def test_gains_command_rejects_overflow(capsys):
    _one_line_error(capsys, ["gains", "--preview-time", "1e308"], "--preview-time")
    _one_line_error(capsys, ["gains", "--com-height", "nan"], "--com-height")


def test_daqp_direct_without_daqp_names_the_extra(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "daqp", None)  # makes "import daqp" fail
    params = WalkingParameters()
    with pytest.raises(MissingDependency, match="mpcwalk\\[solvers\\]"):
        QpWalkingMpc(params, QpParameters(period=0.02, solver="daqp-direct"))
    _one_line_error(capsys, ["walk", "--generator", "qp", "--solver", "daqp-direct"], "daqp")


# ---------------------------------------------------------------------------------------------
# Library


@pytest.mark.parametrize("name,value", [
    ("com_height", 1e-9), ("com_height", 2.5), ("gravity", 1e308), ("gravity", 0.5),
    ("step_height", 5.0), ("preview_time", 10000.0), ("sampling_period", 1e-7),
    ("single_support_time", 1e308), ("double_support_time", 1e308), ("com_height", math.nan),
    ("gravity", math.inf), ("step_height", -0.1),
])
def test_walking_parameters_outside_their_range_name_themselves(name, value):
    with pytest.raises(ParameterError) as info:
        WalkingParameters(**{name: value})
    assert info.value.name == name


def test_ranges_can_be_widened():
    assert WalkingParameters(com_height=2.5, ranges=PlausibleRanges(com_height=(0.2, 3.0))).com_height == 2.5
    fine = WalkingParameters(single_support_time=0.05, ranges=PlausibleRanges(min_single_support_samples=10))
    assert fine.samples("single_support_time") == 10
    with pytest.raises(ParameterError):
        WalkingParameters(single_support_time=0.05)
    with pytest.raises(ParameterError):
        PlausibleRanges(com_height=(2.0, 1.0))
    wide = FeasibilityLimits(plausible_distance=20.0)
    plan = stepseq([(0, 5, 0)], limits=wide)
    assert plan.left_start.y - plan.right_start.y == pytest.approx(10.0)
    with pytest.raises(FootstepError, match="10 m"):
        stepseq([(0, 5, 0)])


def test_turns_are_checked_before_the_angle_wraps():
    """A 360-degree step lands with the same heading, so only the given angle shows the nonsense."""
    wide = FeasibilityLimits(max_rotation=math.radians(89.0), check_overlap=False)
    for turn in (360.0, -720.0, 91.0):
        with pytest.raises(FootstepError, match="too much rotation") as info:
            stepseq([(0, 0.095, 0), (0.0, -0.19, turn)], limits=wide)
        assert info.value.step_index == 1
    plan = stepseq([(0, 0.095, 0), (0.0, -0.2, 80.0)], limits=wide)
    assert plan.supports[1].yaw == pytest.approx(math.radians(80.0))
    turned = FeasibilityLimits(plausible_rotation=math.radians(400.0), check_overlap=False)
    assert stepseq([(0, 0.095, 0), (0.0, -0.19, 360.0)], limits=turned).supports[1].yaw == pytest.approx(
        2 * math.pi)  # widened: the landing check then sees no turn at all


def test_plans_are_capped_in_length():
    with pytest.raises(FootstepError, match="max_steps"):
        stepseq([(0, 0.095, 0)] + [(0.0, (-0.19, 0.19)[k % 2], 0) for k in range(12)],
                limits=FeasibilityLimits(max_steps=10))


def test_huge_steps_give_degenerate_polygons_as_footstep_errors():
    with pytest.raises(FootstepError, match="degenerate"):
        halfplanes(np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]))
    wide = FeasibilityLimits(max_forward=1e18, plausible_distance=1e18)
    with pytest.raises(FootstepError):
        check_feasibility(stepseq([(0, 0.095, 0), (1e17, -0.19, 0)], limits=FeasibilityLimits(
            enabled=False, plausible_distance=1e18)), limits=wide)


def test_compute_gains_rejects_overflow_and_nonsense():
    for name, value in (("preview_time", 1e308), ("com_height", 1e-9), ("gravity", 1e308),
                        ("sampling_period", 1e-7)):
        with pytest.raises(ParameterError) as info:
            compute_gains(**{name: value})
        assert info.value.name == name


GAINS = compute_gains(preview_time=0.2)


@pytest.mark.parametrize("field,value", [("f", "nan"), ("ks", "inf"), ("kx", "nan")])
def test_non_finite_gains_are_rejected(field, value):
    bad = {"f": np.array([*GAINS.f[:-1], float(value)]), "ks": float(value),
           "kx": np.array([GAINS.kx[0], float(value), GAINS.kx[2]])}[field]
    with pytest.raises(ParameterError) as info:
        PreviewGains(GAINS.com_height, GAINS.sampling_period, GAINS.preview_time, GAINS.gravity,
                     **{"kx": GAINS.kx, "ks": GAINS.ks, "f": GAINS.f, field: bad})
    assert info.value.name == field
    data = json.loads(gains_to_json(GAINS))
    data[field] = bad.tolist() if isinstance(bad, np.ndarray) else bad
    with pytest.raises(GainsFileError, match=field):
        gains_from_json(json.dumps(data))  # json writes NaN and Infinity


@pytest.mark.parametrize("period", ["0", "0.0", "inf", "-0.005", "nan"])
def test_gains_files_with_a_bad_period_raise_gains_file_error(period):
    lines = gains_to_ini(GAINS).splitlines()
    lines[1] = period
    with pytest.raises(GainsFileError):
        gains_from_ini("\n".join(lines))
    data = json.loads(gains_to_json(GAINS))
    data["sampling_period"] = float(period)
    with pytest.raises(GainsFileError):
        gains_from_json(json.dumps(data))


def test_binary_and_huge_gains_files_raise_gains_file_error(tmp_path):
    binary = tmp_path / "gains.ini"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\xff\xff")
    with pytest.raises(GainsFileError, match="not a text file"):
        load_gains(binary)
    with pytest.raises(GainsFileError, match="larger than"):
        load_gains("/dev/zero")


PARAMS = WalkingParameters(single_support_time=0.3, double_support_time=0.1, final_phase_time=0.5,
                           preview_time=0.4, initial_phase_time=0.4)
REFERENCE = zmp_reference(stepseq([(0, 0.095, 0), (0.1, -0.19, 0), (0, 0.19, 0)], PARAMS), PARAMS)


def test_preview_controller_rejects_non_finite_states_and_windows():
    controller = PreviewController(compute_gains(PARAMS.com_height, PARAMS.sampling_period,
                                                 PARAMS.preview_time, PARAMS.gravity))
    state = controller.initial_state(np.zeros(2))
    window = REFERENCE.padded_zmp(controller.preview_samples)[: controller.preview_samples + 1].copy()
    window[3, 1] = np.nan
    with pytest.raises(ParameterError, match="zmp_window") as info:
        controller.step(state, window)
    assert "(3, 1)" in str(info.value)
    bad = type(state)(np.full((3, 2), np.nan), np.zeros(2))
    with pytest.raises(ParameterError, match="com_state"):
        controller.run(REFERENCE, bad)
    with pytest.raises(ParameterError, match="com_xy"):
        controller.initial_state([np.nan, 0.0])


def test_qp_rejects_a_nan_initial_state_at_once():
    qp = QpWalkingMpc(PARAMS, QpParameters(period=0.1, horizon_time=0.4))
    state = qp.initial_state(np.zeros(2))
    bad = type(state)(np.full((3, 2), np.nan), np.zeros(2))
    with pytest.raises(ParameterError, match="com_state"):
        qp.run(REFERENCE, bad)
    with pytest.raises(ParameterError, match="com_xy"):
        qp.initial_state([0.0, np.inf])


# ---------------------------------------------------------------------------------------------
# Random command scripts: only MpcwalkErrors come out of the text adapter.

NUMBERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.sampled_from(["0", "1", "-1", "0.095", "-0.19", "1e308", "-1e308", "1e-300", "nan", "inf",
                     "90", "360", "1e6", "0.2", "0.005"]),
    st.text(alphabet="0123456789.-+eE:x#", min_size=1, max_size=6),
)
COMMAND_LINES = st.tuples(st.sampled_from(KNOWN_COMMANDS + (":nosuch", "stepseq", "")),
                          st.lists(NUMBERS, max_size=10)).map(lambda c: " ".join([c[0], *c[1]]))


@settings(max_examples=300, deadline=1000)
@given(st.lists(COMMAND_LINES, max_size=8))
def test_random_command_scripts_raise_only_mpcwalk_errors(lines):
    try:
        session = run_script("\n".join(lines))
    except MpcwalkError:
        return
    for plan in (*session.finished_plans, session.plan):
        if plan is not None:
            assert all(math.isfinite(v) for s in plan.supports for v in (s.x, s.y, s.yaw))


def test_automatic_qp_period_picks_a_horizon_that_fits():
    """Issue 13: a 0.035 s double support; 1.6 s is 45.7 periods, so the horizon is 46 x 0.035 s."""
    from mpcwalk.com.pipeline import automatic_qp_parameters

    qp, note = automatic_qp_parameters(WalkingParameters(double_support_time=0.035))
    assert qp.period == pytest.approx(0.035) and qp.horizon_time == pytest.approx(46 * 0.035)
    assert qp.period_count == 46 and "horizon 1.61 s" in note and "QP period 0.035 s" in note
    with pytest.raises(ParameterError, match="QP period") as info:
        automatic_qp_parameters(WalkingParameters(double_support_time=0.035), horizon_time=1.6)
    assert "1.575 or 1.61" in str(info.value) and "sampling period" not in str(info.value)
    default, note = automatic_qp_parameters(WalkingParameters(double_support_time=0.1))
    assert (default.period, default.horizon_time, note) == (0.1, 1.6, None)
