"""Kajita's LQ preview control of the cart-table ZMP (seed sections 2.3.3 and 2.4).

Gains follow Katayama et al. (1985) on the augmented ("derived") system of seed equation 2.24,
whose state is the ZMP error and the state increment, ``X(k) = [e(k), dx(k)]`` with
``e(k) = p(k) - p_ref(k)``:

.. math::

    X(k+1) = \\tilde A X(k) + \\tilde B \\Delta u(k) - \\tilde I \\Delta p_{ref}(k+1),\\quad
    \\tilde A = \\begin{bmatrix} 1 & C A \\\\ 0 & A \\end{bmatrix},\\
    \\tilde B = \\begin{bmatrix} C B \\\\ B \\end{bmatrix},\\
    \\tilde I = \\begin{bmatrix} 1 \\\\ 0 \\end{bmatrix}

The stage cost is ``Qe e^2 + dx^T Qx dx + R du^2`` (seed equation 2.16). With ``P`` the solution
of the discrete algebraic Riccati equation (:func:`scipy.linalg.solve_discrete_are`),
``K = (R + B^T P B)^{-1} B^T P A = [Ks, Kx]`` and ``A_c = A - B K``, the optimal increment is

.. math::

    \\Delta u(k) = -K X(k) + \\sum_{j=1}^{N} F_j \\Delta p_{ref}(k+j),\\quad
    F_j = (R + \\tilde B^T P \\tilde B)^{-1} \\tilde B^T (A_c^T)^{j-1} P \\tilde I

so that ``F_1 = Ks``. Summed over time it is the seed's law (equation 2.17, with the file's sign
convention ``F_j = -G_p(j)``):

.. math::

    u(k) = -K_x x(k) + K_s \\sum_{i \\le k} (p_{ref}(i) - p(i)) + \\sum_{j=1}^{N} F_j p_{ref}(k+j)

The summation constant is carried by the integral state: it starts at the value that makes
``u = 0`` for the robot at rest (:meth:`PreviewController.initial_state`), which makes the summed
law equal to the incremental one exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import solve_discrete_are

from ..bounds import PlausibleRanges, require_finite
from ..errors import GainsFileError, ParameterError
from ..params import GRAVITY, PreviewWeights, samples_in
from ..steps.reference import ZmpReference
from ..trajectory import WalkTrajectory
from .cart_table import CartTable
from .consistency import check_gains_match


@dataclass(frozen=True)
class PreviewGains:
    """Gains of the preview controller and the data they were computed for.

    Attributes:
        com_height: CoM (ZMP-plane) height ``z_c`` [m].
        sampling_period: Sampling period ``T`` [s].
        preview_time: Preview horizon ``N T`` [s].
        gravity: Gravity [m/s^2].
        kx: ``(3,)`` state feedback ``Kx`` on ``[c, c', c'']`` [m/s^3 per m, per m/s, per m/s^2].
        ks: Integral gain ``Ks`` on the summed ZMP error [1/s^3].
        f: ``(N,)`` preview gains ``F_1 .. F_N`` on ``p_ref(k+1) .. p_ref(k+N)`` [1/s^3].
        riccati: ``(4, 4)`` Riccati solution ``P`` of the augmented system (the QP uses it as
            terminal cost); None when the gains were read from a file.
        weights: The weights the gains were computed with (None when read from a file).
    """

    com_height: float
    sampling_period: float
    preview_time: float
    gravity: float
    kx: np.ndarray
    ks: float
    f: np.ndarray
    riccati: np.ndarray | None = field(default=None, compare=False)
    weights: PreviewWeights | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        for name in ("com_height", "sampling_period", "preview_time", "gravity"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ParameterError(name, value, "must be finite and > 0")
        for name in ("kx", "ks", "f"):
            require_finite(name, getattr(self, name))
        if np.shape(self.kx) != (3,) or np.ndim(self.f) != 1 or len(self.f) == 0:
            raise ParameterError("kx", self.kx, "kx holds 3 gains and f at least one")

    @property
    def preview_samples(self) -> int:
        """Number ``N`` of previewed samples."""
        return len(self.f)

    @property
    def model(self) -> CartTable:
        """The cart-table model the gains are for."""
        return CartTable(self.sampling_period, self.com_height, self.gravity)

    def check_matches(self, com_height: float, sampling_period: float, preview_time: float) -> None:
        """Raise :class:`GainsFileError` unless the gains were computed for these parameters."""
        expected = {
            "com_height": com_height, "sampling_period": sampling_period, "preview_time": preview_time
        }
        for name, value in expected.items():
            mine = getattr(self, name)
            if not math.isclose(mine, value, rel_tol=1e-9, abs_tol=1e-12):
                raise GainsFileError(
                    f"gains were computed for {name}={mine:g}, but {name}={value:g} was requested; "
                    "recompute them (mpcwalk gains) instead of reusing them"
                )


def augmented_system(model: CartTable) -> tuple[np.ndarray, np.ndarray]:
    """Katayama's augmented matrices ``(A~ (4x4), B~ (4,))`` for the state ``[e, dx]``."""
    a, b, c = model.state_matrix, model.input_matrix, model.output_matrix
    a_aug = np.zeros((4, 4))
    a_aug[0, 0] = 1.0
    a_aug[0, 1:] = c @ a
    a_aug[1:, 1:] = a
    b_aug = np.concatenate([[c @ b], b])
    return a_aug, b_aug


def augmented_state_weight(weights: PreviewWeights) -> np.ndarray:
    """Stage weight ``diag(Qe, Qx)`` of the augmented state (4x4)."""
    q = np.zeros((4, 4))
    q[0, 0] = weights.zmp_error_weight
    q[1:, 1:] = weights.state_increment_matrix
    return q


def compute_gains(
    com_height: float = 0.814,
    sampling_period: float = 0.005,
    preview_time: float = 1.6,
    gravity: float = GRAVITY,
    weights: PreviewWeights | None = None,
    ranges: PlausibleRanges | None = None,
) -> PreviewGains:
    """Preview gains from the discrete algebraic Riccati equation (scipy).

    Args:
        com_height: CoM height ``z_c`` [m].
        sampling_period: Sampling period ``T`` [s].
        preview_time: Preview horizon [s], a whole number of periods.
        gravity: Gravity [m/s^2].
        weights: Cost weights; the seed's defaults (Qe = 1, Qx = 0, R = 1e-6) if None.
        ranges: Plausible ranges of the four values above (the defaults if None).

    Returns:
        The gains ``Kx, Ks, F_1..F_N`` with the Riccati solution ``P``.

    Raises:
        ParameterError: If a value is not finite and positive or outside its plausible range.
    """
    weights = weights or PreviewWeights()
    ranges = ranges or PlausibleRanges()
    for name, value in (("com_height", com_height), ("sampling_period", sampling_period),
                        ("preview_time", preview_time), ("gravity", gravity)):
        if not (math.isfinite(value) and value > 0):
            raise ParameterError(name, value, "must be finite and > 0")
        ranges.check(name, value)
    count = samples_in("preview_time", preview_time, sampling_period, minimum=1)
    model = CartTable(sampling_period, com_height, gravity)
    a_aug, b_aug = augmented_system(model)
    q_aug = augmented_state_weight(weights)
    r = weights.input_increment_weight
    p = solve_discrete_are(a_aug, b_aug[:, None], q_aug, np.array([[r]]))
    p = 0.5 * (p + p.T)
    scale = 1.0 / (r + b_aug @ p @ b_aug)
    k = scale * (b_aug @ p @ a_aug)
    closed_loop_t = (a_aug - np.outer(b_aug, k)).T
    f = np.empty(count)
    column = p[:, 0].copy()  # P I~, then (A_c^T)^{j-1} P I~
    for j in range(count):
        f[j] = scale * (b_aug @ column)
        column = closed_loop_t @ column
    return PreviewGains(
        com_height=com_height,
        sampling_period=sampling_period,
        preview_time=preview_time,
        gravity=gravity,
        kx=k[1:].copy(),
        ks=float(k[0]),
        f=f,
        riccati=p,
        weights=weights,
    )


# --------------------------------------------------------------------------------------------
# The controller.


@dataclass(frozen=True)
class PreviewState:
    """State of the preview controller between two cycles.

    Attributes:
        com_state: ``(3, 2)`` cart-table state ``[c, c', c'']`` of the x and y axes.
        error_sum: ``(2,)`` summed ZMP error ``sum_{i<=k} (p_ref(i) - p(i))`` [m].
        sample: Index ``k`` of the sample the state is at.
    """

    com_state: np.ndarray
    error_sum: np.ndarray
    sample: int = 0

    @property
    def com_position(self) -> np.ndarray:
        """``(2,)`` CoM position [m]."""
        return self.com_state[0]


class PreviewController:
    """Kajita's preview controller on the x and y cart-tables.

    One cycle (:meth:`step`) costs one ``(N,) @ (N, 2)`` product and a 3x3 update: O(N) with no
    Python loop over the preview window. :meth:`run` computes every preview term at once and
    then iterates the 3x3 recursion; it gives the same trajectory as calling :meth:`step` every
    sample.

    Args:
        gains: The preview gains (see :func:`compute_gains`).
    """

    name = "preview"

    def __init__(self, gains: PreviewGains):
        self.gains = gains
        model = gains.model
        self._a = model.state_matrix
        self._b = model.input_matrix
        self._c = model.output_matrix
        self._kx = gains.kx
        self._ks = gains.ks
        self._f = gains.f
        self._rest_integral = (gains.kx[0] - gains.f.sum()) / gains.ks

    @property
    def preview_samples(self) -> int:
        """Number ``N`` of previewed samples."""
        return self.gains.preview_samples

    def initial_state(self, com_xy: np.ndarray) -> PreviewState:
        """The robot at rest with its CoM above ``com_xy`` [m] and the ZMP under it.

        The error sum starts at ``(Kx_0 - sum_j F_j) c / Ks``, the value for which ``u = 0`` at
        rest: the summed law then equals Katayama's incremental law from rest.
        """
        com_xy = require_finite("com_xy", com_xy)
        state = np.zeros((3, 2))
        state[0] = com_xy
        return PreviewState(state, self._rest_integral * com_xy, 0)

    def step(self, state: PreviewState, zmp_window: np.ndarray) -> tuple[PreviewState, np.ndarray]:
        """One control cycle.

        Args:
            state: The state at sample ``k``.
            zmp_window: ``(N + 1, 2)`` ZMP reference ``p_ref(k), p_ref(k+1), ..., p_ref(k+N)``.

        Returns:
            The state at sample ``k + 1`` and the jerk ``u(k)`` (2,) [m/s^3] applied in between.
        """
        x = state.com_state
        if not (np.isfinite(zmp_window).all() and np.isfinite(x).all()
                and np.isfinite(state.error_sum).all()):
            require_finite("zmp_window", zmp_window)
            require_finite("state.com_state", x)
            require_finite("state.error_sum", state.error_sum)
        error_sum = state.error_sum + zmp_window[0] - self._c @ x
        jerk = -self._kx @ x + self._ks * error_sum + self._f @ zmp_window[1:]
        next_x = self._a @ x + np.outer(self._b, jerk)
        return PreviewState(next_x, error_sum, state.sample + 1), jerk

    def run(self, reference: ZmpReference, initial: PreviewState | None = None) -> WalkTrajectory:
        """The whole trajectory for a ZMP reference (held at its last value past the end).

        Raises:
            ReferenceMismatch: If the reference was sampled with another period, CoM height or
                gravity than the gains were computed for.
        """
        check_gains_match(self.gains, reference)
        count = reference.sample_count
        window = self.preview_samples
        padded = reference.padded_zmp(window)
        # feedforward[k] = sum_j F_j p_ref(k + j), all k at once.
        windows = np.lib.stride_tricks.sliding_window_view(padded[1:], window, axis=0)
        feedforward = np.einsum("kdn,n->kd", windows[:count], self._f)
        state = initial or self.initial_state(reference.zmp[0])
        require_finite("reference.zmp", reference.zmp)
        require_finite("initial.com_state", state.com_state)
        require_finite("initial.error_sum", state.error_sum)
        x, error_sum = state.com_state.copy(), state.error_sum.copy()
        a, b, c, kx, ks = self._a, self._b, self._c, self._kx, self._ks
        states = np.empty((count, 3, 2))
        jerks = np.empty((count, 2))
        zmp_ref = reference.zmp
        for k in range(count):
            states[k] = x
            error_sum = error_sum + zmp_ref[k] - c @ x
            jerk = -kx @ x + ks * error_sum + feedforward[k]
            jerks[k] = jerk
            x = a @ x + np.outer(b, jerk)
        return WalkTrajectory.from_states(reference, states, jerks, self.name)
