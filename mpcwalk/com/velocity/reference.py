"""The velocity references of a cycle: instantaneous and mean over windows, and the headings.

The heading reference integrates the yaw-rate command from ``origin = max(now, start)`` (the
current sample, or the first ZMP shift if it is still ahead): ``theta(k) = theta_now + w_z T
max(0, k - origin)``; standing, stopping or at a zero command it stays ``theta_now``. The
velocity reference at a future sample is the command rotated by the heading there; at a past
sample it is what was used then (:class:`WalkHistory`). The commanded ``(vx, vy)`` is rate
limited: from standing it ramps linearly from zero at the first ZMP shift to the command over
``start_ramp_time`` (:class:`~mpcwalk.com.velocity.params.VelocityQpParameters`), and a new
command while walking is reached the same way from the reference in force when it came. A
mean-velocity window of ``w`` samples ending at MPC sample ``e`` has the mean of the references
at its MPC samples inside ``(e - w, e]``, the heading of its middle ``e - w / 2``, and, when it
starts now or in the past, the CoM position at its start.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .params import VelocityCommand


class WalkHistory:
    """The samples walked: CoM position, velocity reference and heading reference of each.

    Stored in numpy arrays indexed by ``sample - offset``. With ``keep=None`` every sample is
    kept (``offset`` stays 0) and the arrays grow by doubling (amortised constant time per
    sample). With ``keep`` set, the arrays hold at most ``2 keep`` samples (plus one cycle's):
    when full, the last ``keep`` are moved to the front and ``offset`` advances, so memory is
    bounded and a sample costs amortised constant time. A cycle reads at most the samples of
    its longest mean-velocity window back (:func:`window_terms`), so a ``keep`` of at least that
    gives the same references as keeping everything; the walk's first sample (read while a
    window still starts before it) is read only while ``offset`` is 0.

    Args:
        capacity: Initial capacity [samples].
        keep: Samples to keep at least (None: all).
    """

    def __init__(self, capacity: int = 1024, keep: int | None = None):
        self.count = 0  # samples walked (the next sample's index)
        self.offset = 0  # the first sample held
        self.keep = keep
        if keep is not None:
            capacity = max(capacity, 2 * keep)
        self.positions = np.zeros((capacity, 2))
        self.references = np.zeros((capacity, 2))
        self.headings = np.zeros(capacity)

    def copy(self) -> WalkHistory:
        """An independent copy."""
        other = WalkHistory(1)
        other.count, other.offset, other.keep = self.count, self.offset, self.keep
        other.positions, other.references = self.positions.copy(), self.references.copy()
        other.headings = self.headings.copy()
        return other

    def extend(self, positions: np.ndarray, references: np.ndarray, headings: np.ndarray) -> None:
        """Append ``(m, 2)`` positions [m], ``(m, 2)`` references [m/s], ``(m,)`` headings [rad]."""
        held, added = self.reserve(len(positions)), len(positions)
        self.positions[held: held + added] = positions
        self.references[held: held + added] = references
        self.headings[held: held + added] = headings
        self.count += added

    def reserve(self, added: int) -> int:
        """Room for ``added`` more samples (the arrays slid or grown); returns their first row.

        The caller writes them there and adds ``added`` to :attr:`count` (:meth:`extend`).
        """
        held = self.count - self.offset
        if held + added > len(self.headings):
            if self.keep is not None and held > self.keep:  # slide: keep the last ``keep``
                drop = held - self.keep
                for name in ("positions", "references", "headings"):
                    array = getattr(self, name)
                    array[: self.keep] = array[drop: held]
                self.offset += drop
                held = self.keep
            if held + added > len(self.headings):
                size = 2 * (held + added)
                for name in ("positions", "references", "headings"):
                    old = getattr(self, name)
                    new = np.zeros((size, *old.shape[1:]))
                    new[:held] = old[:held]
                    setattr(self, name, new)
        return held


@dataclass(frozen=True)
class HeadingReference:
    """``theta(k)`` of the module docstring, and the start ramp of the commanded speed.

    Attributes:
        heading: Heading now [rad].
        rate: Yaw rate [rad/s] (0 when not walking).
        origin: Sample from which it turns.
        period: Sampling period [s].
        ramp_start: Sample at which the ramp starts: the first ZMP shift, or the command change.
        ramp_samples: Samples over which the velocity reference moves to the command (0: at
            once).
        ramp_from: ``(vx, vy)`` [m/s], robot frame, the ramp starts from (zero from standing,
            the reference in force when the command changed).
    """

    heading: float
    rate: float
    origin: int
    period: float
    ramp_start: int = 0
    ramp_samples: int = 0
    ramp_from: tuple[float, float] = (0.0, 0.0)

    def at(self, samples: np.ndarray | int) -> np.ndarray | float:
        """Headings [rad] at absolute ``samples`` (a float for one ``int`` sample)."""
        if isinstance(samples, int):  # the same arithmetic without numpy's per-call cost
            return self.heading + self.rate * self.period * max(samples - self.origin, 0)
        elapsed = np.maximum(np.asarray(samples) - self.origin, 0)
        return self.heading + self.rate * self.period * elapsed

    def speed_scale(self, samples: np.ndarray) -> np.ndarray | float:
        """Progress ``s`` in [0, 1] of the ramp at ``samples`` (1 after it)."""
        if self.ramp_samples <= 0:
            return 1.0
        return np.clip((np.asarray(samples) - self.ramp_start) / self.ramp_samples, 0.0, 1.0)

    def speed(self, command: VelocityCommand, samples: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Commanded ``(vx, vy)`` [m/s], robot frame, at ``samples``: ``from + s (command - from)``."""
        progress = self.speed_scale(samples)
        vx, vy = self.ramp_from
        return vx + progress * (command.vx - vx), vy + progress * (command.vy - vy)


def instant_reference(samples: np.ndarray, now: int, heading: HeadingReference,
                      command: VelocityCommand, history: WalkHistory, walking: bool) -> np.ndarray:
    """``(len(samples), 2)`` velocity reference [m/s] at absolute samples, world frame."""
    samples = np.asarray(samples)
    reference = np.zeros((len(samples), 2))
    past = (samples >= 0) & (samples < now)
    if past.any():
        reference[past] = history.references[samples[past] - history.offset]
    if walking:
        future = samples >= heading.origin
        angle = heading.at(samples[future])
        vx, vy = heading.speed(command, samples[future])
        cos, sin = np.cos(angle), np.sin(angle)
        reference[future, 0] = cos * vx - sin * vy
        reference[future, 1] = sin * vx + cos * vy
    return reference


def window_terms(windows: list[tuple[int, float, float]], now: int, m: int, n: int,
                 com_position: np.ndarray, heading: HeadingReference, command: VelocityCommand,
                 history: WalkHistory, walking: bool
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The velocity terms of the cycle's MPC samples ``now + m i``, ``i = 1 .. N``.

    The references are evaluated once on the grid ``now + m j`` that every window covers (each
    window is a whole number of MPC periods), the window means by cumulative sums.

    Returns:
        ``(W, N, 2)`` mean references [m/s], ``(W, N, 2)`` known window starts [m] (NaN in
        the horizon), ``(W, N)`` headings [rad], and the ``(N, 2)`` instantaneous velocity
        reference [m/s] at the MPC samples.
    """
    lengths = [window // m for window, _, _ in windows]
    low = 1 - max(lengths, default=0)
    grid = now + m * np.arange(low, n + 1)
    reference = instant_reference(grid, now, heading, command, history, walking)
    sums = np.zeros((len(grid) + 1, 2))
    np.cumsum(reference, axis=0, out=sums[1:])
    rows = np.arange(1, n + 1)
    ends = now + m * rows
    means, known, headings = [], [], []
    for (window, _, _), length in zip(windows, lengths):
        if length * m != window:
            raise ValueError("a mean-velocity window must be a whole number of MPC periods")
        means.append((sums[rows - low + 1] - sums[rows - length - low + 1]) / length)
        middles = ends - window // 2
        angle = heading.at(middles)
        past = (middles >= 0) & (middles < now)
        angle[past] = history.headings[middles[past] - history.offset]
        if history.count:
            angle[middles < 0] = history.headings[0]
        headings.append(angle)
        starts = ends - window
        positions = np.full((n, 2), np.nan)
        positions[starts == now] = com_position
        before = starts < now
        positions[before] = (history.positions[np.maximum(starts[before], 0) - history.offset]
                             if history.count
                             else com_position)
        known.append(positions)
    return np.array(means), np.array(known), np.array(headings), reference[1 - low:]
