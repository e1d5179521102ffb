"""Exceptions raised by mpcwalk.

Every error the library raises on purpose derives from :class:`MpcwalkError`. Errors caused by a
bad value given by the caller also derive from :class:`ValueError`, so ``except ValueError`` keeps
working for code that does not know mpcwalk. Each error names what is wrong (the parameter, the
step, the command, the frame) and what would be accepted.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any


def _rebuild(cls: type, args: tuple, state: dict) -> BaseException:
    """An error of class ``cls`` with message arguments ``args`` and attributes ``state`` (unpickling)."""
    error = cls.__new__(cls, *args)
    BaseException.__init__(error, *args)
    error.__dict__.update(state)
    return error


class MpcwalkError(Exception):
    """Base class of every error raised by mpcwalk.

    Errors pickle with their attributes, whatever their constructor's arguments: a Dask worker or
    a process pool raises them back in the caller as they were (the default ``Exception``
    pickling calls the class again with the message alone, which the subclasses' constructors
    refuse, and the caller gets a broken pool instead of the error).
    """

    def __reduce__(self):
        return _rebuild, (type(self), self.args, dict(self.__dict__))


class ParameterError(MpcwalkError, ValueError):
    """A walking, preview, QP or robot parameter is out of its allowed range.

    Attributes:
        name: Name of the offending parameter.
        value: The value that was given.
        allowed: Human-readable description of the allowed values.
    """

    def __init__(self, name: str, value: Any, allowed: str):
        self.name = name
        self.value = value
        self.allowed = allowed
        super().__init__(f"parameter {name}={value!r} is not allowed: {allowed}")


class FootstepError(MpcwalkError, ValueError):
    """A footstep is infeasible or ill-formed.

    Attributes:
        step_index: Index of the offending step in its sequence (0-based), or None.
        reason: What is wrong and what is allowed.
    """

    def __init__(self, step_index: int | None, reason: str):
        self.step_index = step_index
        self.reason = reason
        where = f"step {step_index}" if step_index is not None else "footsteps"
        super().__init__(f"{where}: {reason}")


class ReferenceMismatch(MpcwalkError, ValueError):
    """Two values that must belong together do not.

    A trajectory and its reference, or gains and a reference, differ in length, sampling
    period, CoM height or gravity.

    Attributes:
        quantity: What differs (``sample_count``, ``sampling_period``, ``com_height``, ...).
        expected: The value of the first argument (the trajectory, the gains, the controller).
        got: The value of the reference.
    """

    def __init__(self, quantity: str, expected: Any, got: Any, what: str = "the reference"):
        self.quantity = quantity
        self.expected = expected
        self.got = got
        super().__init__(f"{what} does not match: {quantity}={got!r} where {expected!r} is needed; "
                         "use the reference the trajectory or gains were made for")


class CommandError(MpcwalkError, ValueError):
    """A text command (``:stepseq ...``) could not be parsed.

    Attributes:
        command: The command name (or the whole line when no name could be read).
        reason: What is wrong and what is expected.
    """

    def __init__(self, command: str, reason: str):
        self.command = command
        self.reason = reason
        super().__init__(f"command {command!r}: {reason}")


class GainsFileError(MpcwalkError, ValueError):
    """A preview gains file is malformed or was computed for other parameters."""


class FrameNotFound(MpcwalkError, ValueError):
    """A frame name is not in the robot model.

    Attributes:
        frame: The frame that was asked for.
        available: The frames the model has.
    """

    def __init__(self, frame: str, available: Iterable[str]):
        self.frame = frame
        self.available = sorted(available)
        shown = ", ".join(self.available[:40])
        more = "" if len(self.available) <= 40 else f", ... ({len(self.available)} in all)"
        super().__init__(f"frame {frame!r} is not in the model; available frames: {shown}{more}")


class RobotNotFound(MpcwalkError, ValueError):
    """A robot name is unknown, or its model files are not installed."""


class MissingDependency(MpcwalkError, ImportError):
    """An optional dependency is missing; the message names the extra to install."""

    def __init__(self, package: str, extra: str):
        self.package = package
        self.extra = extra
        super().__init__(
            f"{package} is needed for this feature: pip install 'mpcwalk[{extra}]'"
        )


class NoSolutionFound(MpcwalkError):
    """A QP could not be solved, even after a cold restart.

    Attributes:
        status: The solver's status string (for example ``PROXQP_PRIMAL_INFEASIBLE``).
        cycle: Index of the control cycle that failed, or None.
        problem: The QP that failed (an object with ``P, q, G, h, A, b`` arrays), for inspection.
    """

    def __init__(self, status: str, cycle: int | None = None, problem: Any = None, detail: str = ""):
        self.status = status
        self.cycle = cycle
        self.problem = problem
        where = f" at cycle {cycle}" if cycle is not None else ""
        extra = f": {detail}" if detail else ""
        super().__init__(f"QP has no solution{where} (status {status}){extra}")


class VelocityCommandError(MpcwalkError, ValueError):
    """A velocity command asks for steps the kinematic region does not allow.

    Attributes:
        component: ``'vx'``, ``'vy'`` or ``'wz'``.
        value: The commanded value [m/s or rad/s].
        low: Smallest allowed value.
        high: Largest allowed value.
    """

    def __init__(self, component: str, value: float, low: float, high: float, why: str = ""):
        self.component = component
        self.value = value
        self.low = low
        self.high = high
        reason = f" ({why})" if why else ""
        super().__init__(
            f"velocity command {component}={value:g} is beyond the kinematic region: allowed "
            f"{low:.4g} <= {component} <= {high:.4g}{reason}; lower it, or clamp it "
            "(on_infeasible_command='clamp', --clamp-velocity)"
        )


class VelocityClampedWarning(UserWarning):
    """A velocity command beyond the kinematic region was clamped to the nearest allowed one."""
