"""Velocity commands: what the kinematic region allows, and schedules of commands in time.

**Allowed commands.** In steady walking at ``(vx, vy, wz)`` with steps of ``T_s`` seconds
(double plus single support), every step advances ``vx T_s`` along the heading, turns by
``wz T_s`` and, over two steps, moves sideways by ``2 vy T_s``. The region allows it when
``vx T_s`` is within its forward range, ``|wz| T_s <= max_turn``, and two lateral offsets
``w_L, w_R`` of the region at that ``dx`` differ by ``2 |vy| T_s``, that is
``2 |vy| T_s <= high(dx) - low(dx)`` (:meth:`KinematicRegion.lateral_interval`). Only the
fraction :data:`STEADY_FRACTION` of each range is offered to steady walking: the steps that
start, stop or change the gait are longer than the steady ones, and a command at the very edge
leaves them no room (the QP would be infeasible). Clamping takes ``wz``, then ``vx``, then
``vy`` to the nearest allowed value in that order.

**Schedules.** A velocity file holds lines ``t vx vy wz`` (``#`` comments), times increasing
from 0 [s, m/s, m/s, rad/s]; each command holds until the next line's time.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

from ...errors import CommandError, VelocityClampedWarning, VelocityCommandError
from .params import CommandPolicy, KinematicRegion, VelocityCommand

#: Fraction of the region's ranges a steady command may use (the rest is for transients).
STEADY_FRACTION = 0.75


def allowed_command(command: VelocityCommand, region: KinematicRegion, step_time: float,
                    policy: str = "error") -> VelocityCommand:
    """``command`` if the region allows it, else an error or the clamped command with a warning.

    Args:
        command: The command, robot frame.
        region: The kinematic region.
        step_time: Double plus single support time [s].
        policy: ``'error'`` or ``'clamp'``.

    Raises:
        VelocityCommandError: With ``policy='error'``, naming the first component out of range
            and its allowed interval.
    """
    clamp = CommandPolicy(policy) is CommandPolicy.CLAMP
    values = {"vx": command.vx, "vy": command.vy, "wz": command.wz}
    fraction = STEADY_FRACTION
    turn = fraction * region.max_turn / step_time
    low_x, high_x = (fraction * v / step_time for v in region.forward_range())
    ranges = {"wz": (-turn, turn, f"{fraction:g} x {region.max_turn:g} rad per {step_time:g} s step"),
              "vx": (low_x, high_x, f"steady steps of {low_x * step_time:.3g} to {high_x * step_time:.3g} m")}
    clamped = []
    for name in ("wz", "vx"):
        low, high, why = ranges[name]
        if not low - 1e-12 <= values[name] <= high + 1e-12:
            if not clamp:
                raise VelocityCommandError(name, values[name], low, high, why)
            clamped.append((name, values[name], low, high))
            values[name] = min(max(values[name], low), high)
    low_y, high_y = region.lateral_interval(values["vx"] * step_time)
    lateral = fraction * max(0.0, high_y - low_y) / (2 * step_time)
    if abs(values["vy"]) > lateral + 1e-12:
        if not clamp:
            raise VelocityCommandError(
                "vy", values["vy"], -lateral, lateral,
                f"{fraction:g} x the {max(0.0, high_y - low_y):.3g} m span of lateral offsets at "
                f"dx={values['vx'] * step_time:.3g} m")
        clamped.append(("vy", values["vy"], -lateral, lateral))
        values["vy"] = math.copysign(lateral, values["vy"])
    for name, value, low, high in clamped:
        warnings.warn(VelocityClampedWarning(
            f"velocity command {name}={value:g} clamped to {values[name]:.4g} (allowed {low:.4g} .. "
            f"{high:.4g} by the kinematic region)"), stacklevel=3)
    return VelocityCommand(values["vx"], values["vy"], values["wz"])


@dataclass(frozen=True)
class VelocitySchedule:
    """Velocity commands in time.

    Attributes:
        times: Increasing times [s] at which each command starts; the first is 0.
        commands: The commands.
    """

    times: tuple[float, ...]
    commands: tuple[VelocityCommand, ...]

    def __post_init__(self) -> None:
        if not self.times or len(self.times) != len(self.commands):
            raise CommandError("velocity schedule", "one command per time, at least one")
        if abs(self.times[0]) > 1e-12:
            raise CommandError("velocity schedule", f"the first time must be 0, got {self.times[0]:g} s")
        for before, after in zip(self.times, self.times[1:]):
            if not after > before:
                raise CommandError("velocity schedule", f"times must increase: {before:g} then {after:g} s")

    @classmethod
    def constant(cls, command: VelocityCommand | Sequence[float]) -> VelocitySchedule:
        """One command from t = 0."""
        return cls((0.0,), (VelocityCommand.of(command),))

    def at(self, time: float) -> VelocityCommand:
        """The command in force at ``time`` [s]."""
        current = self.commands[0]
        for start, command in zip(self.times, self.commands):
            if start <= time + 1e-9:
                current = command
        return current


def parse_velocity_schedule(text: str, source: str = "velocity file") -> VelocitySchedule:
    """Read ``t vx vy wz`` lines (``#`` comments, blank lines ignored).

    Raises:
        CommandError: Naming the line that is not four finite numbers, or times that do not
            start at 0 and increase.
    """
    times, commands = [], []
    for number, raw in enumerate(text.splitlines(), start=1):
        tokens = raw.split("#", 1)[0].split()
        if not tokens:
            continue
        try:
            values = [float(token) for token in tokens]
        except ValueError:
            raise CommandError(source, f"line {number}: {raw.strip()!r} is not numbers "
                               "(expected 't vx vy wz' [s m/s m/s rad/s])") from None
        if len(values) != 4 or not all(math.isfinite(v) for v in values):
            raise CommandError(source, f"line {number}: expected four finite numbers 't vx vy wz', "
                               f"got {raw.strip()!r}")
        times.append(values[0])
        commands.append(VelocityCommand(*values[1:]))
    if not times:
        raise CommandError(source, "no 't vx vy wz' line")
    try:
        return VelocitySchedule(tuple(times), tuple(commands))
    except CommandError as error:
        raise CommandError(source, error.reason) from None
