"""Text commands: parsing, errors, and the round trip to the typed footstep API."""

from __future__ import annotations

import dataclasses
import math

import pytest

from mpcwalk.errors import CommandError, FootstepError, ParameterError
from mpcwalk.params import FeasibilityLimits, WalkingParameters
from mpcwalk.steps.arcs import arc, arc_centered
from mpcwalk.steps.commands import (
    KNOWN_COMMANDS,
    Arc,
    ArcCentered,
    CommandSession,
    Finish,
    LastSupport,
    SetParameter,
    StepSeq,
    parse_command,
    parse_script,
    run_script,
)
from mpcwalk.steps.footsteps import Side, last_support, stepseq

CORRECTED = "0 0.095 0  0.2 -0.19 0  0.2 0.19 10  0.2 -0.19 10  0 0.19 0"
CORRECTED_TRIPLES = [
    (0, 0.095, 0),
    (0.2, -0.19, 0),
    (0.2, 0.19, 10),
    (0.2, -0.19, 10),
    (0, 0.19, 0),
]


def test_parse_each_command():
    assert parse_command(":stepseq 0 0.095 0 0.2 -0.19 10") == StepSeq(
        ((0.0, 0.095, 0.0), (0.2, -0.19, 10.0))
    )
    assert parse_command(":arc 0 0.8 90 -1") == Arc(0.0, 0.8, 90.0, Side.RIGHT)
    assert parse_command(":arccentered 0.6 0 30 1") == ArcCentered(0.6, 0.0, 30.0, Side.LEFT)
    assert parse_command(":lastsupport") == LastSupport()
    assert parse_command("  :finish  ") == Finish()


@pytest.mark.parametrize(
    ("line", "name", "value"),
    [
        (":omega 10", "landing_angle", math.radians(10)),
        (":stepheight 0.05", "step_height", 0.05),
        (":singlesupporttime 0.7", "single_support_time", 0.7),
        (":doublesupporttime 0.1", "double_support_time", 0.1),
        (":comheight 0.7", "com_height", 0.7),
        (":samplingperiod 0.01", "sampling_period", 0.01),
        (":previewcontroltime 1.5", "preview_time", 1.5),
    ],
)
def test_parameter_commands_set_the_si_field(line, name, value):
    command = parse_command(line)
    assert command == SetParameter(name, pytest.approx(value))
    session = CommandSession().apply(command)
    assert getattr(session.params, name) == pytest.approx(value)
    expected = dataclasses.replace(WalkingParameters(), **{name: command.value})
    assert session.params == expected


def test_round_trip_stepseq_and_lastsupport_matches_the_typed_api():
    session = run_script(f":stepseq {CORRECTED}\n:lastsupport\n:finish")
    assert session.plan is None
    assert session.finished_plans == (last_support(stepseq(CORRECTED_TRIPLES)),)
    assert session.finished_params == (WalkingParameters(),)


def test_round_trip_arc_and_arccentered():
    params = WalkingParameters()
    session = run_script(":arc 0 0.8 90 1\n:lastsupport")
    assert session.plan == last_support(arc(0, 0.8, 90, Side.LEFT))
    session = run_script(":stepseq 0 0.095 0\n:arccentered 0.6 0 30 -1")  # the right foot leads
    start = stepseq([(0, 0.095, 0)])
    assert session.plan == arc_centered(0.6, 0, 30, Side.RIGHT, params, plan=start)
    # Continuing: stepseq after an arc continues from its last support.
    session = run_script(":arc 0 -0.8 45 1\n:stepseq 0.1 -0.19 0")  # 5 landings L R L R L
    assert session.plan == stepseq([(0.1, -0.19, 0)], plan=arc(0, -0.8, 45, Side.LEFT))


def test_parameters_reach_the_footstep_functions():
    limits = FeasibilityLimits(enabled=False)
    session = run_script(":stepseq 0 0.095 0 0.2 0.19 0", limits=limits)
    assert session.plan == stepseq([(0, 0.095, 0), (0.2, 0.19, 0)], limits=limits)
    params = WalkingParameters(max_arc_step=0.1)
    session = run_script(":arc 0 0.8 90 1", params=params)
    assert session.plan == arc(0, 0.8, 90, Side.LEFT, params)


def test_script_split_lines_comments_and_several_commands_per_line():
    text = """
    # The seed's corrected example, split as in the seed
    :stepseq 0 0.095 0 0.2 -0.19 0 0.2 0.19 10
    0.2 -0.19 10 0 0.19 0   # continuation line: numbers only

    :omega 5 :stepheight 0.1
    :lastsupport :finish
    """
    commands = parse_script(text)
    assert commands == [
        StepSeq(tuple(tuple(float(v) for v in t) for t in CORRECTED_TRIPLES)),
        SetParameter("landing_angle", math.radians(5)),
        SetParameter("step_height", 0.1),
        LastSupport(),
        Finish(),
    ]
    session = run_script(text)
    assert session.finished_plans[0] == stepseq(CORRECTED_TRIPLES)
    assert session.params.landing_angle == pytest.approx(math.radians(5))
    assert parse_script("") == [] and parse_script("# nothing\n\n") == []


def test_seed_printed_example_is_rejected_with_a_footstep_error_at_step_1():
    text = ":stepseq 0 0.095 0 0.2 0.19 0.0 0.2 -0.19 10.0 0.2 0.19 10.0\n0.0 -0.19 0.0"
    assert len(parse_script(text)[0].steps) == 5
    with pytest.raises(FootstepError) as info:
        run_script(text)
    assert info.value.step_index == 1 and "crossing" in info.value.reason


def test_finish_moves_the_plan_and_a_second_walk_starts_afresh():
    session = run_script(
        ":stepseq 0 0.095 0 0.2 -0.19 0\n:finish\n"
        ":singlesupporttime 0.7\n:stepseq 0 -0.095 0\n:finish"
    )
    assert len(session.finished_plans) == 2 and session.plan is None
    assert session.finished_plans[1] == stepseq([(0, -0.095, 0)])
    assert session.finished_params[0].single_support_time == 0.78
    assert session.finished_params[1].single_support_time == 0.7


def test_apply_is_pure():
    session = CommandSession()
    after = session.apply(parse_command(":stepseq 0 0.095 0"))
    assert session.plan is None and after.plan is not None
    with pytest.raises(dataclasses.FrozenInstanceError):
        after.plan = None  # type: ignore[misc]


# --- errors ------------------------------------------------------------------------------------


def assert_command_error(call, command, *words):
    with pytest.raises(CommandError) as info:
        call()
    assert info.value.command == command, str(info.value)
    for word in words:
        assert word in str(info.value), str(info.value)
    return info.value


def test_unknown_command_lists_the_known_ones():
    error = assert_command_error(lambda: parse_command(":walk 1 2"), ":walk", "unknown command")
    for name in KNOWN_COMMANDS:
        assert name in error.reason
    assert len(KNOWN_COMMANDS) == 13  # with :setVelReference (velocity walk)


@pytest.mark.parametrize(
    ("line", "command", "words"),
    [
        (":arc 0 0.8 90", ":arc", ("expects 4 argument(s)", "got 3")),
        (":arccentered 0.6 0 30 1 2", ":arccentered", ("expects 4", "got 5")),
        (":lastsupport 1", ":lastsupport", ("expects 0",)),
        (":finish now", ":finish", ("expects 0",)),
        (":omega", ":omega", ("expects 1", "got 0")),
        (":stepheight 0.1 0.2", ":stepheight", ("expects 1", "got 2")),
        (":stepseq", ":stepseq", ("groups of 3", "got 0")),
        (":stepseq 0 0.095 0 0.2", ":stepseq", ("groups of 3", "got 4")),
        (":stepseq 0 0.095 zero", ":stepseq", ("'zero' is not a number",)),
        (":comheight 0,8", ":comheight", ("'0,8' is not a number",)),
        (":stepseq 0 nan 0", ":stepseq", ("'nan' is not a finite number",)),
        (":arc 0 0.8 90 0", ":arc", ("foot must be 1 (left) or -1 (right)", "'0'")),
        (":arccentered 0.6 0 30 left", ":arccentered", ("'left' is not a number",)),
        (":arc 0 0.8 90 2", ":arc", ("foot must be",)),
        ("", "", ("empty",)),
    ],
)
def test_command_errors(line, command, words):
    assert_command_error(lambda: parse_command(line), command, *words)


def test_script_errors_give_the_line():
    assert_command_error(lambda: parse_script("\n\n:stepseq 1 2"), ":stepseq", "(line 3)")
    assert_command_error(lambda: parse_script("0 0.095 0\n:finish"), "0", "line 1", "first")
    assert_command_error(lambda: parse_script(":finish\n0 0.1 0"), ":finish", "expects 0")


def test_lastsupport_and_finish_need_a_plan():
    assert_command_error(lambda: run_script(":lastsupport"), ":lastsupport", "no footsteps")
    assert_command_error(lambda: run_script(":finish"), ":finish", "no footsteps")


@pytest.mark.parametrize(
    ("line", "command", "field"),
    [
        (":omega 60", ":omega", "landing_angle"),
        (":samplingperiod 0.007", ":samplingperiod", "single_support_time"),
        (":comheight -1", ":comheight", "com_height"),
        (":singlesupporttime 0.781", ":singlesupporttime", "single_support_time"),
        (":previewcontroltime 0", ":previewcontroltime", "preview_time"),
    ],
)
def test_parameter_errors_are_wrapped_in_command_errors(line, command, field):
    error = assert_command_error(lambda: run_script(line), command, field)
    assert isinstance(error.__cause__, ParameterError)
    assert error.__cause__.name == field


def test_omega_error_mentions_degrees():
    assert_command_error(lambda: run_script(":omega 60"), ":omega", "degrees", "60 deg")


def test_set_parameter_rejects_unknown_fields_and_apply_rejects_non_commands():
    assert_command_error(lambda: SetParameter("omega", 0.1), "SetParameter(omega)", "unknown")
    with pytest.raises(CommandError):
        CommandSession().apply("stepseq")  # type: ignore[arg-type]


def test_footstep_errors_pass_through_unchanged():
    with pytest.raises(FootstepError) as info:
        run_script(":stepseq 0 0.095 0\n:arc 0 0.8 90 1")  # on the left foot, it cannot step first
    assert info.value.step_index == 0
