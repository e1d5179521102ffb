"""The seed's text commands (``:stepseq 0 0.095 0 ...``), a thin adapter over the typed API.

A line is parsed into a frozen command value by :func:`parse_command`; a script (several lines,
``#`` comments) by :func:`parse_script`. A :class:`CommandSession` applies commands one by one,
each giving a new session, by calling :mod:`mpcwalk.steps.footsteps` and :func:`dataclasses.replace`
on :class:`~mpcwalk.params.WalkingParameters`.

Commands (units as in the seed's interface):

===========================  ===================================================================
``:stepseq dx dy dth ...``   relative steps, :func:`~mpcwalk.steps.footsteps.stepseq` ([m, m, deg])
``:arc x y angle foot``      :func:`~mpcwalk.steps.arcs.arc`; ``foot``: first foot placed, 1 left, -1 right
``:arccentered x y a foot``  :func:`~mpcwalk.steps.arcs.arc_centered` (``foot`` as for ``:arc``)
``:lastsupport``             :func:`~mpcwalk.steps.footsteps.last_support`
``:finish``                  the current plan becomes a finished walk
``:omega deg``               landing angle in degrees (stored in [rad] as ``landing_angle``)
``:stepheight m``            ``step_height`` [m]
``:singlesupporttime s``     ``single_support_time`` [s]
``:doublesupporttime s``     ``double_support_time`` [s]
``:comheight m``             ``com_height`` [m]
``:samplingperiod s``        ``sampling_period`` [s]
``:previewcontroltime s``    ``preview_time`` [s]
``:setVelReference vx vy w`` walking velocity [m/s, m/s, rad/s], robot frame (jrl-walkgen's
                             ``ZMPVelocityReferencedQP``): parsed here into
                             :class:`SetVelocityReference`, executed by the velocity walker
                             (:meth:`mpcwalk.com.velocity.VelocityWalker.apply_command`)
===========================  ===================================================================

Errors: text that cannot be read raises :class:`~mpcwalk.errors.CommandError` naming the
command; a parameter value that :class:`~mpcwalk.params.WalkingParameters` rejects is re-raised
as a :class:`~mpcwalk.errors.CommandError` naming the command (the
:class:`~mpcwalk.errors.ParameterError` is its ``__cause__``); an infeasible footstep raises
:class:`~mpcwalk.errors.FootstepError` unchanged, with its index in the plan's supports.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, fields, replace

from ..errors import CommandError, ParameterError
from ..params import FeasibilityLimits, WalkingParameters
from .arcs import arc, arc_centered
from .footsteps import FootstepPlan, Side, last_support, stepseq


@dataclass(frozen=True)
class StepSeq:
    """``:stepseq``: relative steps ``(dx [m], dy [m], dtheta_deg [degrees])``."""

    steps: tuple[tuple[float, float, float], ...]


@dataclass(frozen=True)
class Arc:
    """``:arc``: walk tangent to the arc of centre ``(x, y)`` [m], ``angle_deg`` [degrees]."""

    x: float
    y: float
    angle_deg: float
    first_support: Side


@dataclass(frozen=True)
class ArcCentered:
    """``:arccentered``: face the centre ``(x, y)`` [m] and step sideways ``angle_deg``."""

    x: float
    y: float
    angle_deg: float
    first_support: Side


@dataclass(frozen=True)
class LastSupport:
    """``:lastsupport``: bring the feet side by side."""


@dataclass(frozen=True)
class Finish:
    """``:finish``: the current plan is complete and becomes a walk to run."""


#: Seed command -> (WalkingParameters field, conversion from the command's unit to SI).
PARAMETER_COMMANDS: dict[str, tuple[str, Callable[[float], float]]] = {
    ":omega": ("landing_angle", math.radians),
    ":stepheight": ("step_height", float),
    ":singlesupporttime": ("single_support_time", float),
    ":doublesupporttime": ("double_support_time", float),
    ":comheight": ("com_height", float),
    ":samplingperiod": ("sampling_period", float),
    ":previewcontroltime": ("preview_time", float),
}
_COMMAND_OF_PARAMETER = {name: command for command, (name, _) in PARAMETER_COMMANDS.items()}
_PARAMETER_NAMES = frozenset(f.name for f in fields(WalkingParameters))


@dataclass(frozen=True)
class SetParameter:
    """Set one walking parameter.

    Attributes:
        name: A :class:`~mpcwalk.params.WalkingParameters` field (``landing_angle``, ...).
        value: New value, in SI units ([rad] for ``landing_angle``).
    """

    name: str
    value: float

    def __post_init__(self) -> None:
        if self.name not in _PARAMETER_NAMES:
            raise CommandError(
                self.command, f"unknown parameter; known: {', '.join(sorted(_PARAMETER_NAMES))}"
            )

    @property
    def command(self) -> str:
        """The seed command that sets this parameter, for messages."""
        return _COMMAND_OF_PARAMETER.get(self.name, f"SetParameter({self.name})")


@dataclass(frozen=True)
class SetVelocityReference:
    """``:setVelReference vx vy vyaw``: the walking velocity in the robot's frame.

    Attributes:
        vx: Forward velocity [m/s].
        vy: Lateral velocity, to the left [m/s].
        vyaw: Yaw rate [rad/s] (radians, as jrl-walkgen's ``Local.Yaw``).
    """

    vx: float
    vy: float
    vyaw: float


#: Any parsed command.
Command = StepSeq | Arc | ArcCentered | LastSupport | Finish | SetParameter | SetVelocityReference

_FOOT_CODES = {1.0: Side.LEFT, -1.0: Side.RIGHT}


def _numbers(command: str, tokens: list[str]) -> list[float]:
    values = []
    for token in tokens:
        try:
            value = float(token)
        except ValueError:
            raise CommandError(command, f"{token!r} is not a number") from None
        if not math.isfinite(value):
            raise CommandError(command, f"{token!r} is not a finite number")
        values.append(value)
    return values


def _expect(command: str, tokens: list[str], count: int, usage: str) -> list[float]:
    if len(tokens) != count:
        raise CommandError(
            command, f"expects {count} argument(s) ({usage}), got {len(tokens)}: {' '.join(tokens)}"
        )
    return _numbers(command, tokens)


def _parse_stepseq(command: str, tokens: list[str]) -> StepSeq:
    values = _numbers(command, tokens)
    if not values or len(values) % 3:
        raise CommandError(
            command, f"expects groups of 3 numbers (dx dy dtheta_deg), got {len(values)} number(s)"
        )
    triples = (tuple(values[i : i + 3]) for i in range(0, len(values), 3))
    return StepSeq(tuple(triples))  # type: ignore[arg-type]


def _parse_arc(command: str, tokens: list[str]) -> Arc | ArcCentered:
    x, y, angle_deg, foot = _expect(command, tokens, 4, "x y angle_deg foot")
    if foot not in _FOOT_CODES:
        raise CommandError(command, f"foot must be 1 (left) or -1 (right), got {tokens[3]!r}")
    kind = Arc if command == ":arc" else ArcCentered
    return kind(x, y, angle_deg, _FOOT_CODES[foot])


_Parser = Callable[[str, list[str]], "Command"]


def _parse_no_argument(kind: type[LastSupport] | type[Finish]) -> _Parser:
    def parse(command: str, tokens: list[str]) -> Command:
        _expect(command, tokens, 0, "none")
        return kind()

    return parse


def _parse_parameter(command: str, tokens: list[str]) -> SetParameter:
    name, to_si = PARAMETER_COMMANDS[command]
    (value,) = _expect(command, tokens, 1, name)
    return SetParameter(name, to_si(value))


def _parse_velocity(command: str, tokens: list[str]) -> SetVelocityReference:
    return SetVelocityReference(*_expect(command, tokens, 3, "vx [m/s] vy [m/s] vyaw [rad/s]"))


_PARSERS: dict[str, _Parser] = {
    ":setVelReference": _parse_velocity,
    ":stepseq": _parse_stepseq,
    ":arc": _parse_arc,
    ":arccentered": _parse_arc,
    ":lastsupport": _parse_no_argument(LastSupport),
    ":finish": _parse_no_argument(Finish),
    **{command: _parse_parameter for command in PARAMETER_COMMANDS},
}

#: The command names :func:`parse_command` knows.
KNOWN_COMMANDS = tuple(sorted(_PARSERS))


def parse_command(line: str) -> Command:
    """Parse one command such as ``:stepseq 0 0.095 0 0.2 -0.19 0``.

    Raises:
        CommandError: For an empty line, an unknown command (the message lists the known ones),
            a wrong number of arguments, a token that is not a number, or a bad foot code.
    """
    tokens = line.split()
    if not tokens:
        raise CommandError(line, "empty command")
    name, arguments = tokens[0], tokens[1:]
    parser = _PARSERS.get(name)
    if parser is None:
        raise CommandError(name, f"unknown command; known commands: {', '.join(KNOWN_COMMANDS)}")
    return parser(name, arguments)


def _is_command(token: str) -> bool:
    return token.startswith(":")


def parse_script(text: str) -> list[Command]:
    """Parse a script: commands separated by lines or by their ``:name``, ``#`` comments.

    A line that starts with a number continues the previous command (the seed splits a long
    ``:stepseq`` that way); a line may also hold several commands (``:lastsupport :finish``).
    Blank lines are ignored.

    Raises:
        CommandError: As :func:`parse_command`, with the line number added to the reason; also
            for numbers before the first command.
    """
    pending: list[tuple[int, list[str]]] = []
    for number, raw in enumerate(text.splitlines(), start=1):
        for token in raw.split("#", 1)[0].split():
            if _is_command(token):
                pending.append((number, [token]))
            elif pending:
                pending[-1][1].append(token)
            else:
                raise CommandError(token, f"line {number}: text before the first ':command'")
    commands = []
    for number, tokens in pending:
        try:
            commands.append(parse_command(" ".join(tokens)))
        except CommandError as error:
            raise CommandError(error.command, f"{error.reason} (line {number})") from None
    return commands


@dataclass(frozen=True)
class CommandSession:
    """The state of a command session: parameters, the plan being built and finished walks.

    Attributes:
        params: Current walking parameters.
        plan: The plan being built, or None before the first footstep command.
        finished_plans: Plans completed by ``:finish``, in order. Each is in its own frame:
            the robot's frame at the start of that walk.
        finished_params: Parameters in force when each finished plan was finished.
        limits: Step limits used by every footstep command.
    """

    params: WalkingParameters = field(default_factory=WalkingParameters)
    plan: FootstepPlan | None = None
    finished_plans: tuple[FootstepPlan, ...] = ()
    finished_params: tuple[WalkingParameters, ...] = ()
    limits: FeasibilityLimits = field(default_factory=FeasibilityLimits)

    def apply(self, command: Command) -> CommandSession:
        """The session after ``command`` (this session is not modified).

        Raises:
            CommandError: For ``:lastsupport``/``:finish`` with no plan, or a rejected parameter.
            FootstepError: If a footstep command gives an infeasible plan.
        """
        handler = _HANDLERS.get(type(command))
        if handler is None:
            raise CommandError(repr(command), "not a command value")
        return handler(self, command)


def _apply_stepseq(session: CommandSession, command: StepSeq) -> CommandSession:
    plan = stepseq(command.steps, session.params, session.limits, session.plan)
    return replace(session, plan=plan)


def _apply_arc(session: CommandSession, command: Arc | ArcCentered) -> CommandSession:
    build = arc if isinstance(command, Arc) else arc_centered
    plan = build(
        command.x,
        command.y,
        command.angle_deg,
        command.first_support,
        session.params,
        session.limits,
        session.plan,
    )
    return replace(session, plan=plan)


def _require_plan(session: CommandSession, command: str) -> FootstepPlan:
    if session.plan is None:
        raise CommandError(command, "no footsteps yet: give :stepseq, :arc or :arccentered first")
    return session.plan


def _apply_last_support(session: CommandSession, command: LastSupport) -> CommandSession:
    plan = _require_plan(session, ":lastsupport")
    return replace(session, plan=last_support(plan, session.params, session.limits))


def _apply_finish(session: CommandSession, command: Finish) -> CommandSession:
    plan = _require_plan(session, ":finish")
    return replace(
        session,
        plan=None,
        finished_plans=session.finished_plans + (plan,),
        finished_params=session.finished_params + (session.params,),
    )


def _apply_parameter(session: CommandSession, command: SetParameter) -> CommandSession:
    try:
        params = replace(session.params, **{command.name: command.value})
    except ParameterError as error:
        reason = str(error)
        if command.name == "landing_angle":
            reason += f" (:omega is in degrees: {math.degrees(command.value):.4g} deg given)"
        raise CommandError(command.command, reason) from error
    return replace(session, params=params)


def _apply_velocity(session: CommandSession, command: SetVelocityReference) -> CommandSession:
    raise CommandError(":setVelReference", "a velocity command drives the velocity walker "
                       "(mpcwalk.com.velocity.VelocityWalker.apply_command, or mpcwalk walk "
                       "--velocity), not a footstep session")


_HANDLERS: dict[type, Callable[[CommandSession, Command], CommandSession]] = {
    SetVelocityReference: _apply_velocity,
    StepSeq: _apply_stepseq,
    Arc: _apply_arc,
    ArcCentered: _apply_arc,
    LastSupport: _apply_last_support,
    Finish: _apply_finish,
    SetParameter: _apply_parameter,
}


def run_script(
    text: str,
    params: WalkingParameters | None = None,
    limits: FeasibilityLimits | None = None,
) -> CommandSession:
    """Parse and apply a script, from a fresh session.

    Args:
        text: The script (see :func:`parse_script`).
        params: Starting walking parameters (defaults if None).
        limits: Step limits (defaults if None).

    Returns:
        The final session; ``finished_plans`` holds the walks ended by ``:finish`` and ``plan``
        any plan left unfinished.
    """
    session = CommandSession(
        params=params if params is not None else WalkingParameters(),
        limits=limits if limits is not None else FeasibilityLimits(),
    )
    for command in parse_script(text):
        session = session.apply(command)
    return session
