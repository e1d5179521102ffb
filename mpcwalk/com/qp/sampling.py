"""Where in the horizon the ZMP is constrained, so that it is inside its polygon at every sample.

With a jerk constant over each MPC period of ``m`` sampling periods, the ZMP between two
sampling instants is a cubic, ``p(t) = c(t) - z_c/g c''(t)``. Three strategies
(:class:`~mpcwalk.com.qp.params.ConstraintSampling`):

``every_sample``
    Constrain all ``N m`` samples: exact, but for ``m > 1`` neighbouring rows are nearly
    parallel (one jerk drives ``m`` samples), which makes the QP degenerate: proxsuite has been
    seen to report ``PROXQP_PRIMAL_INFEASIBLE`` on such feasible problems.
``mpc_samples``
    Constrain the ``N`` MPC samples only (no guarantee in between).
``key_samples`` (default)
    Constrain *key samples*: the MPC samples, ``points_per_period - 1`` evenly spaced samples in
    each period, and the first and last sample of every support phase, and bound the CoM
    acceleration ``|c''| <= a_max`` per axis at the MPC samples. Within one MPC period
    ``p'' = c''`` (the fourth derivative of ``c`` is zero), and ``c''`` is linear in time, so it
    is bounded by ``a_max`` everywhere. Between two consecutive key samples ``t_1 < t_2`` of the
    same phase, the ZMP deviates from the chord by at most

    .. math::

        n^T (p(t) - \\text{chord}(t)) \\le (|n_x| + |n_y|)\\, a_{max}\\, (t_2 - t_1)^2 / 8

    so shrinking each key sample's half-plane by this amount (for the longer of its two
    intervals) keeps the ZMP inside the polygon at every sample between them; the chord stays
    inside because the polygon is convex. The shrink is 1.25 mm with the defaults
    (``a_max = 4 m/s^2``, two points per 0.1 s period, axis-aligned edges). With ``m = 1`` every
    sample is an MPC sample: there is nothing in between, no shrink and no acceleration bound.
"""

from __future__ import annotations

import numpy as np

from .params import ConstraintSampling, QpParameters


class KeySampler:
    """Constraint samples and interpolation margins of each cycle.

    Args:
        qp_params: QP settings (sampling strategy, points per period, acceleration bound).
        samples_per_period: ``m``.
        period_count: ``N``.
        sampling_period: ``T`` [s].
    """

    def __init__(self, qp_params: QpParameters, samples_per_period: int, period_count: int,
                 sampling_period: float):
        self.strategy = ConstraintSampling(qp_params.constraint_sampling)
        self.m, self.n, self.sampling_period = samples_per_period, period_count, sampling_period
        self.fine_count = samples_per_period * period_count
        self.max_com_acceleration = qp_params.max_com_acceleration
        mpc = samples_per_period * np.arange(1, period_count + 1)
        inner = np.unique(np.round(np.arange(1, qp_params.points_per_period)
                                   * samples_per_period / qp_params.points_per_period).astype(int))
        inner = inner[(inner > 0) & (inner < samples_per_period)]
        self._grid = np.union1d(mpc, (mpc[:, None] - samples_per_period + inner[None, :]).ravel())
        self._cache: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}

    @property
    def bounds_acceleration(self) -> bool:
        """Whether the CoM acceleration is bounded (key samples with ``m > 1``)."""
        return self.strategy is ConstraintSampling.KEY_SAMPLES and self.m > 1

    def fixed_steps(self) -> np.ndarray:
        """Fine steps constrained in every cycle with key samples: MPC samples and inner points."""
        return self._grid

    @property
    def adds_phase_boundaries(self) -> bool:
        """Whether the last and first sample of every phase in the horizon are constrained."""
        return self.bounds_acceleration

    @property
    def grid(self) -> np.ndarray:
        """Fine steps constrained in every cycle, whatever the phases (sorted, 1-based)."""
        if self.bounds_acceleration:
            return self._grid.copy()
        return self.steps(0, np.zeros(0, dtype=int))

    def capacity(self, phase_starts: np.ndarray) -> int:
        """Largest number of constrained samples in one cycle for phases starting at ``phase_starts``."""
        if self.strategy is ConstraintSampling.EVERY_SAMPLE:
            return self.fine_count
        if self.strategy is ConstraintSampling.MPC_SAMPLES or self.m == 1:
            return self.n
        starts = np.asarray(phase_starts)
        starts = starts[starts > 0]
        window = np.searchsorted(starts, starts + self.fine_count, side="right") - np.arange(len(starts))
        return len(self._grid) + 2 * int(window.max(initial=0))

    def steps(self, sample: int, phase_starts: np.ndarray) -> np.ndarray:
        """Sorted fine steps ``j`` (1-based) constrained in the cycle at ``sample``."""
        if self.strategy is ConstraintSampling.EVERY_SAMPLE:
            return np.arange(1, self.fine_count + 1)
        if self.strategy is ConstraintSampling.MPC_SAMPLES or self.m == 1:
            return self.m * np.arange(1, self.n + 1)
        starts = np.asarray(phase_starts)
        boundaries = starts[(starts > sample) & (starts <= sample + self.fine_count)] - sample
        ends = np.concatenate([boundaries - 1, boundaries])
        ends = ends[(ends >= 1) & (ends <= self.fine_count)]
        return np.union1d(self._grid, ends)

    def steps_and_coefficients(self, sample: int,
                               phase_starts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`steps` and their :meth:`margin_coefficients` (read-only arrays).

        Both only depend on where the phase boundaries fall in the horizon, so they are cached
        on those offsets: a walk has few distinct patterns.
        """
        starts = np.asarray(phase_starts)
        if self.strategy is ConstraintSampling.KEY_SAMPLES and self.m > 1:
            key = (starts[(starts > sample) & (starts <= sample + self.fine_count)] - sample).tobytes()
        else:
            key = b""
        cached = self._cache.get(key)
        if cached is None:
            if len(self._cache) >= 1024:
                self._cache.clear()
            steps = self.steps(sample, starts)
            coefficients = self.margin_coefficients(steps)
            for array in (steps, coefficients):
                array.setflags(write=False)
            cached = self._cache[key] = (steps, coefficients)
        return cached

    def margin_coefficients(self, steps: np.ndarray) -> np.ndarray:
        """``(S,)`` coefficients ``dt^2 / 8`` [s^2] of each step's longer interval with samples inside.

        The row shrink is ``(|n_x| + |n_y|) a_max`` times this.
        """
        if not self.bounds_acceleration:
            return np.zeros(len(steps))
        gaps = np.diff(np.concatenate([[0], steps]))  # gap to the previous key sample
        inside = np.where(gaps >= 2, gaps, 0)
        right = np.concatenate([inside[1:], [0]])
        longest = np.maximum(inside, right) * self.sampling_period
        return longest**2 / 8.0

