"""The Smith predictor of the closed loop: the measurement the commands predict.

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
