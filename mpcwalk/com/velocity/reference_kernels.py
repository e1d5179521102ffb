"""The velocity references of a cycle, compiled: :func:`~.reference.window_terms` in one call.

The same rules as :mod:`~mpcwalk.com.velocity.reference` (the numpy reference, kept and tested to
agree to 1e-12): the heading ``theta(k) = theta_now + w_z T max(0, k - origin)``, the commanded
speed ramped from ``ramp_from`` over ``ramp_samples``, rotated by the heading at future samples,
the history's reference at past ones; the window means by direct sums over their MPC samples.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .params import VelocityCommand
from .reference import HeadingReference, WalkHistory


@njit(cache=True, nogil=True)
def _reference_at(sample, now, heading, rate, origin, period, ramp_start, ramp_samples,  # pragma: no cover
                  from_x, from_y, command_x, command_y, past_references, offset, walking, out):
    """``out[:] =`` the velocity reference [m/s] at one absolute sample (world frame)."""
    out[0] = 0.0
    out[1] = 0.0
    if 0 <= sample < now:
        out[0] = past_references[sample - offset, 0]
        out[1] = past_references[sample - offset, 1]
    if walking and sample >= origin:
        angle = heading + rate * period * max(sample - origin, 0)
        progress = 1.0
        if ramp_samples > 0:
            progress = min(max((sample - ramp_start) / ramp_samples, 0.0), 1.0)
        vx = from_x + progress * (command_x - from_x)
        vy = from_y + progress * (command_y - from_y)
        cos, sin = np.cos(angle), np.sin(angle)
        out[0] = cos * vx - sin * vy
        out[1] = sin * vx + cos * vy


@njit(cache=True, nogil=True)
def references(now, m, n, lengths, com_position, heading, rate, origin, period,  # pragma: no cover
               ramp_start, ramp_samples, from_x, from_y, command_x, command_y,
               past_positions, past_references, past_headings, count, offset, walking,
               means, known, headings, instant, current):
    """Fill the outputs of :func:`window_terms_compiled` (``lengths``: windows in MPC periods).

    The past arrays hold samples ``offset ..`` (:class:`~.reference.WalkHistory`).
    """
    low = 1
    for length in lengths:
        low = min(low, 1 - length)
    grid = np.empty((n + 1 - low, 2))
    for j in range(low, n + 1):
        _reference_at(now + m * j, now, heading, rate, origin, period, ramp_start, ramp_samples,
                      from_x, from_y, command_x, command_y, past_references, offset, walking,
                      grid[j - low])
    for i in range(n):
        instant[i, 0] = grid[i + 1 - low, 0]
        instant[i, 1] = grid[i + 1 - low, 1]
    for s in range(m):
        _reference_at(now + s, now, heading, rate, origin, period, ramp_start, ramp_samples,
                      from_x, from_y, command_x, command_y, past_references, offset, walking, current[s])
    for w in range(lengths.shape[0]):
        length = lengths[w]
        window = length * m
        for i in range(n):
            row = i + 1
            sx = 0.0
            sy = 0.0
            for j in range(row - length + 1, row + 1):
                sx += grid[j - low, 0]
                sy += grid[j - low, 1]
            means[w, i, 0] = sx / length
            means[w, i, 1] = sy / length
            end = now + m * row
            middle = end - window // 2
            if 0 <= middle < now:
                headings[w, i] = past_headings[middle - offset]
            elif middle < 0 and count > 0:
                headings[w, i] = past_headings[0]
            else:
                headings[w, i] = heading + rate * period * max(middle - origin, 0)
            start = end - window
            if start == now or (start < now and count == 0):
                known[w, i, 0] = com_position[0]
                known[w, i, 1] = com_position[1]
            elif start < now:
                known[w, i, 0] = past_positions[max(start, 0) - offset, 0]
                known[w, i, 1] = past_positions[max(start, 0) - offset, 1]
            else:
                known[w, i, 0] = np.nan
                known[w, i, 1] = np.nan


#: Window lengths in MPC periods by ``(windows, m)``, checked once.
_LENGTHS: dict = {}


def window_terms_compiled(windows: list[tuple[int, float, float]], now: int, m: int, n: int,
                          com_position: np.ndarray, heading: HeadingReference,
                          command: VelocityCommand, history: WalkHistory, walking: bool
                          ) -> tuple[np.ndarray, ...]:
    """:func:`~.reference.window_terms`, then the instantaneous reference of the current period.

    Returns:
        ``(W, N, 2)`` mean references [m/s], ``(W, N, 2)`` known window starts [m] (NaN in the
        horizon), ``(W, N)`` headings [rad], ``(N, 2)`` instantaneous reference at the MPC
        samples [m/s], and ``(m, 2)`` the instantaneous reference at ``now .. now + m - 1``
        (:func:`~.reference.instant_reference` of those samples).

    Raises:
        ValueError: If a window is not a whole number of MPC periods.
    """
    key = (tuple(windows), m)
    lengths = _LENGTHS.get(key)
    if lengths is None:
        lengths = np.array([window // m for window, _, _ in windows], dtype=np.int64)
        for (window, _, _), length in zip(windows, lengths):
            if length * m != window:
                raise ValueError("a mean-velocity window must be a whole number of MPC periods")
        _LENGTHS[key] = lengths
    count = len(windows)
    means, known = np.empty((count, n, 2)), np.empty((count, n, 2))
    headings, instant, current = np.empty((count, n)), np.empty((n, 2)), np.empty((m, 2))
    from_x, from_y = heading.ramp_from
    references(now, m, n, lengths, np.asarray(com_position, dtype=float), float(heading.heading),
               float(heading.rate), int(heading.origin), float(heading.period),
               int(heading.ramp_start), int(heading.ramp_samples), float(from_x), float(from_y),
               float(command.vx), float(command.vy), history.positions, history.references,
               history.headings, int(history.count), int(history.offset), bool(walking),
               means, known, headings, instant, current)
    return means, known, headings, instant, current
