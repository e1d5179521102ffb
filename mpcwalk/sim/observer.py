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
