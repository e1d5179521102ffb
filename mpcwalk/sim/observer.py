"""What the closed loop observes: the Smith predictor, the drift integral, the notch, the Kalman filter.

The Smith predictor gives the measurement the commands predict; the slow drift integral, the
innovation's notch filter and the Kalman filter past the sway mode follow it below.

The robot is position controlled: its CoM follows the commanded CoM through stiff joint servos,
with a lag. Replanning from the raw measurement every cycle treats that lag (and any steady
offset between command and measurement) as a state error and integrates it cycle after cycle.
Smith's predictor (O. J. M. Smith, 1957, "Closer control of loops with dead time", Chemical
Engineering Progress 53(5)) closes the loop on the *innovation* instead: the measured state
minus the state a model of the command-to-measurement transfer predicts from the commands sent,
added to the controller's own undelayed model (the generator's cart-table state).

The transfer is modelled per horizontal axis as a first-order lag of time constant :math:`\\tau`
with the command :math:`c` held over the control period :math:`T`:

.. math::

    \\hat y_{k+1} = c_k + (\\hat y_k - c_k)\\, e^{-T / \\tau}, \\qquad
    \\dot{\\hat y}_{k+1} = (c_k - \\hat y_{k+1}) / \\tau,

(:math:`\\tau = 0`: the measurement is expected to equal the command). With an exact model the
innovation is the disturbance alone (a push, a model error, a slip), so that the generator's law,
fed with its state plus the innovation at gain 1, answers the disturbance as designed and never the
servo lag.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError


class TrackingLag:
    """The first-order lag model of the module docstring, one control cycle at a time.

    Args:
        time_constant: :math:`\\tau` [s] (0: no lag).
        period: Control period :math:`T` [s].
        start: ``(2,)`` CoM at rest at the start [m].
    """

    def __init__(self, time_constant: float, period: float, start: np.ndarray):
        if not math.isfinite(time_constant) or time_constant < 0.0:
            raise ParameterError("tracking_lag", time_constant, "a finite number >= 0 s")
        self.time_constant = time_constant
        self.decay = math.exp(-period / time_constant) if time_constant > 0.0 else 0.0
        self.position = np.array(start, dtype=float)

    def expected(self, command: np.ndarray, command_velocity: np.ndarray) -> np.ndarray:
        """``(2, 2)`` expected measured CoM position and velocity after a command.

        Args:
            command: ``(2,)`` commanded CoM [m].
            command_velocity: ``(2,)`` its velocity [m/s] (the expectation when :math:`\\tau = 0`).
        """
        command = np.asarray(command, dtype=float)
        self.position = command + (self.position - command) * self.decay
        if self.time_constant > 0.0:
            velocity = (command - self.position) / self.time_constant
        else:
            velocity = np.asarray(command_velocity, dtype=float)
        return np.array([self.position.copy(), velocity])


def drift_step(drift: np.ndarray, error: np.ndarray, period: float, time_constant: float,
               limit: float | None) -> np.ndarray:
    r"""One cycle of the loop's drift integral: :math:`d + (T / \tau_d)\, \mathrm{clip}(e, -l, l)`.

    The drift integral (:attr:`~mpcwalk.sim.params.ControlParameters.com_drift_time`) removes a
    slow offset of the measured CoM from the intended one (contact compliance, slip) that the
    model-error correction leaves. Each cycle's error :math:`e` enters it clipped per axis to
    ``limit`` :math:`l` (None: unclipped), a conditional-integration anti-windup (Åström and
    Hägglund, "Advanced PID control", 2006, section 3.5): a push displaces the measured CoM by
    centimetres for a second, and integrated unclipped that displacement became a command
    offset of the same order, against the recovery: the robot then rocked on its soles and fell
    after pushes it survives with the error clipped (README, "Step adjustment").

    Args:
        drift: ``(2,)`` the integral [m].
        error: ``(2,)`` measured minus intended CoM [m].
        period: Control period :math:`T` [s].
        time_constant: :math:`\tau_d` [s] (> 0).
        limit: :math:`l` [m], or None.
    """
    error = np.asarray(error, dtype=float)
    if limit is not None:
        error = np.clip(error, -limit, limit)
    return np.asarray(drift, dtype=float) + (period / time_constant) * error


class InnovationNotch:
    r"""A notch filter on the innovation, one control cycle at a time (every channel apart).

    The command-to-measurement transfer has a lightly damped sway mode that the planner's model
    does not have: the robot rocking on its servos and its soles' contact compliance (hrp2like
    standing on the 10 ms contact: gain 1.08 at 1 Hz, 1.29 at 2 Hz with 36 degrees of lag, 0.61 at
    2.5 Hz; README, "Replanning from the measured state"). Fed back at gain 1 through that
    mode, the innovation excites it and the measured loop falls after a 2 N s push (1 N s on the 20 ms
    contact with fixed footsteps). A notch
    filter removes the band around an unmodelled lightly damped mode from a feedback signal and
    keeps the rest: the steady part (model errors, a push's displacement) and the fast part (a push's
    velocity step). This is the classical treatment of a structural mode in a feedback loop
    (Franklin, Powell and Emami-Naeini, "Feedback control of dynamic systems", section 10.2 on
    notch compensation). The coefficients are scipy's :func:`scipy.signal.iirnotch` at the control
    rate; the filter runs in transposed direct form II (:func:`scipy.signal.lfilter`'s).

    Args:
        frequency: Centre frequency [Hz], below the Nyquist frequency ``1 / (2 period)``.
        quality: Quality factor ``Q`` (> 0): the -3 dB band is ``frequency / Q`` wide.
        period: Control period [s].
        shape: Shape of the filtered signal (``(2, 2)``: position and velocity, x and y).
    """

    def __init__(self, frequency: float, quality: float, period: float, shape: tuple[int, ...] = (2, 2)):
        from scipy.signal import iirnotch  # noqa: PLC0415

        nyquist = 0.5 / period
        if not (math.isfinite(frequency) and 0.0 < frequency < nyquist):
            raise ParameterError("innovation_notch_frequency", frequency,
                                 f"a frequency in (0, {nyquist:g}) Hz (below the Nyquist frequency)")
        if not (math.isfinite(quality) and quality > 0.0):
            raise ParameterError("innovation_notch_quality", quality, "a finite number > 0")
        self.b, self.a = iirnotch(frequency, quality, fs=1.0 / period)
        self.state = np.zeros((*shape, 2))

    def __call__(self, value: np.ndarray) -> np.ndarray:
        """The filtered sample for the input sample ``value`` (the filter's state advances)."""
        b, a, z = self.b, self.a, self.state
        value = np.asarray(value, dtype=float)
        out = b[0] * value + z[..., 0]
        z[..., 0] = b[1] * value - a[1] * out + z[..., 1]
        z[..., 1] = b[2] * value - a[2] * out
        return out


class SwayKalman:
    r"""The LIPM-state offset estimated past the sway mode: a steady-state Kalman filter.

    Per horizontal axis the measured CoM position and velocity are modelled as

    .. math::

        y_k = \underbrace{G(c)_k}_{\text{commands}} + \underbrace{C_\xi \xi_k}_{\text{sway}}
              + \underbrace{d_k}_{\text{offset}} + v_k,

    - :math:`G(c)`: the identified sway transfer (:class:`~mpcwalk.sim.sway.SwayModel`) driven by
      the commands sent, computed exactly (no uncertainty): the measurement the commands predict,
      the Smith predictor's model (Smith 1957) with the sway mode in it;
    - :math:`\xi`: the same mode excited by what the commands do not explain (a push, an impact),
      :math:`\xi_{k+1} = \Phi \xi_k + \Gamma w^\xi_k`, :math:`w^\xi` white of standard deviation
      ``sway_excitation`` [m] as a command-equivalent input held over a period;
    - :math:`d = (d_p, d_v)`: the offset of the robot's cart-table state from the generator's
      (a model error, a push's displacement and velocity), a discrete white-noise-acceleration
      model :math:`d_{k+1} = [[1, T], [0, 1]] d_k + [T^2/2, T]^T w^d_k`, :math:`w^d` of standard
      deviation ``offset_acceleration`` [m/s²] (Bar-Shalom, Li and Kirubarajan, "Estimation with
      applications to tracking and navigation", 2001, section 6.3.2);
    - :math:`v`: measurement noise (position, velocity), standing for the sway model's error.

    The filter is Kalman's (R. E. Kalman, "A new approach to linear filtering and prediction
    problems", J. Basic Eng. 82, 1960) at its steady state: the a-priori covariance :math:`P`
    solves the discrete algebraic Riccati equation (:func:`scipy.linalg.solve_discrete_are` of
    :math:`(\Phi^T, C^T, Q, R)`), the gain is :math:`L = P C^T (C P C^T + R)^{-1}`, and each cycle
    :math:`\hat x \leftarrow \hat x + L (r - C \hat x)` on the residual :math:`r = y - G(c)`, then
    :math:`\hat x \leftarrow A \hat x`. The estimate handed to the generator is the offset
    :math:`\hat d`: added to the generator's own state it is the LIPM state the generator replans
    from, the sway of the servos and soles left out (it is no cart-table motion). Kajita et al.
    ("Biped walking stabilization based on linear inverted pendulum tracking", IROS 2010)
    likewise design their stabilizer on a model of how the position-controlled robot responds to
    its commands (there the ZMP's, a first-order lag) rather than on the ideal cart-table.
    The sway model is identified standing: in single support the robot sways otherwise, and the
    filter's bandwidth (``offset_acceleration``) is kept below the walk's lateral sway for that
    reason (:class:`~mpcwalk.sim.params.ControlParameters`).

    Args:
        models: The sway models of the x and y axes.
        period: Control period :math:`T` [s].
        start: ``(2,)`` CoM at rest at the start [m].
        sway_excitation: Standard deviation of :math:`w^\xi` [m].
        offset_acceleration: Standard deviation of :math:`w^d` [m/s²].
        position_noise: Standard deviation of the position measurement's :math:`v` [m].
        velocity_noise: Standard deviation of the velocity measurement's :math:`v` [m/s].
    """

    def __init__(self, models, period: float, start: np.ndarray, sway_excitation: float,
                 offset_acceleration: float, position_noise: float, velocity_noise: float):
        from scipy.linalg import solve_discrete_are  # noqa: PLC0415

        for name, value in (("kalman_sway_excitation", sway_excitation),
                            ("kalman_offset_acceleration", offset_acceleration)):
            if not (math.isfinite(value) and value >= 0.0):
                raise ParameterError(name, value, "a finite number >= 0")
        for name, value in (("kalman_position_noise", position_noise),
                            ("kalman_velocity_noise", velocity_noise)):
            if not (math.isfinite(value) and value > 0.0):
                raise ParameterError(name, value, "a finite number > 0")
        self.commands = []  # per axis: (F, G, H, J, state) of the commands' response
        self.filters = []  # per axis: (A, C, L, estimate)
        start = np.asarray(start, dtype=float)
        for axis, model in enumerate(models):
            f, g, h, j = model.discrete(period)
            # at rest on the start: xi = -A^{-1} B c (unit static gain: C xi + D c = c)
            a, b, _, _ = model.continuous()
            state = np.r_[np.linalg.solve(a, -b[:, 0] * start[axis]), start[axis]]
            self.commands.append([f, g, h, j, state])
            a_matrix, c_matrix, q = self.model_matrices(model, period, sway_excitation,
                                                        offset_acceleration)
            r = np.diag([position_noise**2, velocity_noise**2])
            p = solve_discrete_are(a_matrix.T, c_matrix.T, q, r)
            gain = p @ c_matrix.T @ np.linalg.inv(c_matrix @ p @ c_matrix.T + r)
            self.filters.append([a_matrix, c_matrix, gain, np.zeros(len(a_matrix))])
        self.expected = np.array([start, np.zeros(2)])  # at rest on the start

    @staticmethod
    def model_matrices(model, period: float, sway_excitation: float,
                       offset_acceleration: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(A, C, Q)`` of the residual's model (class docstring): states ``(xi, d_p, d_v)``."""
        from scipy.linalg import expm  # noqa: PLC0415

        a, b, c, _ = model.continuous()
        n = a.shape[0]
        block = np.zeros((n + 1, n + 1))
        block[:n, :n], block[:n, n:] = a, b
        step = expm(block * period)
        phi, gamma = step[:n, :n], step[:n, n]
        a_matrix = np.zeros((n + 2, n + 2))
        a_matrix[:n, :n] = phi
        a_matrix[n:, n:] = [[1.0, period], [0.0, 1.0]]
        c_matrix = np.zeros((2, n + 2))
        c_matrix[0, :n], c_matrix[1, :n] = c[0], (c @ a)[0]
        c_matrix[0, n], c_matrix[1, n + 1] = 1.0, 1.0
        noise = np.zeros((n + 2, 2))
        noise[:n, 0] = sway_excitation * gamma
        noise[n:, 1] = offset_acceleration * np.array([period**2 / 2, period])
        return a_matrix, c_matrix, noise @ noise.T

    def offset(self, measured: np.ndarray) -> np.ndarray:
        """``(2, 2)`` the filtered offset :math:`\\hat d` (position, velocity rows; x, y columns).

        Args:
            measured: ``(2, 2)`` the measured CoM position and velocity of this sample.
        """
        residual = np.asarray(measured, dtype=float) - self.expected
        out = np.empty((2, 2))
        for axis, entry in enumerate(self.filters):
            a_matrix, c_matrix, gain, estimate = entry
            estimate = estimate + gain @ (residual[:, axis] - c_matrix @ estimate)
            out[:, axis] = estimate[-2:]
            entry[3] = a_matrix @ estimate
        return out

    def command(self, command: np.ndarray) -> None:
        """Advance the commands' response by the command ``(2,)`` sent this cycle [m]."""
        for axis, entry in enumerate(self.commands):
            f, g, h, j, state = entry
            self.expected[:, axis] = h @ state + j * command[axis]
            entry[4] = f @ state + g * command[axis]
