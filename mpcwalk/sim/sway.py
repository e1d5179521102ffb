r"""The sway mode: the identified transfer from the commanded CoM to the measured one.

The robot is position controlled, and its measured CoM follows the commanded one through its
servos and its soles' contact compliance, which the cart-table model does not have. Standing
(hrp2like, 10 ms contact), the lateral transfer peaks at 1.3 near 2 Hz and dips to 0.55 near
2.6 Hz: a lightly damped pole pair with a zero pair above it. Per horizontal axis it is modelled as

.. math::

    G(s) = \frac{\omega_p^2}{\omega_z^2}\,
           \frac{s^2 + 2 \zeta_z \omega_z s + \omega_z^2}{s^2 + 2 \zeta_p \omega_p s + \omega_p^2}\,
           \frac{1}{\tau s + 1}

(unit static gain; :math:`\tau` the servos' lag), driven, as the loop drives the servos, by the
command ramped over each control period from the previous command :math:`c_{k-1}` to the new one
:math:`c_k` (a first-order hold delayed by one period, :mod:`mpcwalk.sim.loop`). Its exact
discretisation (the ramp's input and slope as states of one matrix exponential, Van Loan, "Computing
integrals involving the matrix exponential", IEEE TAC 23(3), 1978) has the state
:math:`(\xi_k, c_{k-1})`, the input :math:`c_k` and the outputs, at the next sample, the measured CoM
position and velocity that the commands alone predict.

**Identification** (:func:`mpcwalk.sim.loop.identify_sway`) follows the classical frequency-domain
route (Pintelon and Schoukens, "System identification: a frequency domain approach", 2012, chapters 2-3): the
robot stands in the default loop with its corrections off, a multisine of random phases is added
to the commanded CoM (odd multiples of the base frequency on x, even ones on y, so that the axes'
responses fall on different lines), the frequency response is the ratio of the measured
position's and the command's Fourier coefficients at the excited lines over whole periods, and
the five parameters are fitted to it by :func:`scipy.optimize.least_squares` (with four more, a
second pole and zero pair, kept when they divide the squared error by 4: :func:`fit_sway`). One
identification simulates :data:`IDENTIFICATION_TIME` seconds of standing (about 5 s of computation
on this machine when idle, 12-15 s at a load of 6.6) and is cached per robot and ground
(:func:`mpcwalk.sim.loop.identify_sway`, under :func:`functools.lru_cache`: a Dask worker
identifies once per process).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError

#: Base frequency of the identification multisine [Hz] (its period: 1 / BASE_FREQUENCY).
BASE_FREQUENCY = 0.1
#: Highest excited frequency [Hz].
TOP_FREQUENCY = 4.0
#: Amplitude of the multisine per axis, root mean square [m].
EXCITATION_RMS = 0.0007
#: A second pole and zero pair is kept when it divides the fit's squared error by more than this.
SECTION_GAIN = 4.0
#: Simulated standing time of one identification [s]: 1 s ramp, 1 s settling, two periods.
IDENTIFICATION_TIME = 2.0 + 2.0 / BASE_FREQUENCY


@dataclass(frozen=True)
class SwayModel:
    r"""The sway transfer :math:`G(s)` of the module docstring, one horizontal axis.

    Attributes:
        pole_frequency: :math:`\omega_p / 2\pi` [Hz].
        pole_damping: :math:`\zeta_p`.
        zero_frequency: :math:`\omega_z / 2\pi` [Hz].
        zero_damping: :math:`\zeta_z`.
        lag: :math:`\tau` [s].
        static_gain: :math:`G(0)` (1: the robot stands where it is commanded).
        sections: Further pole and zero pairs ``(pole_frequency, pole_damping, zero_frequency,
            zero_damping)``, each a factor of :math:`G` of the first pair's form.
    """

    pole_frequency: float
    pole_damping: float
    zero_frequency: float
    zero_damping: float
    lag: float
    static_gain: float = 1.0
    sections: tuple[tuple[float, float, float, float], ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "sections", tuple(tuple(float(v) for v in s) for s in self.sections))
        for section in ((self.pole_frequency, self.pole_damping, self.zero_frequency,
                         self.zero_damping), *self.sections):
            if len(section) != 4:
                raise ParameterError("sections", section, "four numbers: pole Hz, damping, zero Hz, damping")
            for name, value in zip(("pole_frequency", "pole_damping", "zero_frequency", "zero_damping"),
                                   section):
                if not (math.isfinite(value) and value >= 0.0):
                    raise ParameterError(name, value, "a finite number >= 0")
                if value == 0.0 and name != "zero_damping":
                    raise ParameterError(name, value, "> 0 (a stable mode at a frequency > 0)")
        if not (math.isfinite(self.lag) and self.lag >= 0.0):
            raise ParameterError("lag", self.lag, "a finite number >= 0 s")
        if not (math.isfinite(self.static_gain) and self.static_gain > 0.0):
            raise ParameterError("static_gain", self.static_gain, "a finite number > 0")

    def continuous(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(A, B, C, D)`` of :math:`G(s)` (controller canonical form, :func:`scipy.signal.tf2ss`)."""
        from scipy.signal import tf2ss  # noqa: PLC0415

        numerator, denominator = np.array([self.static_gain]), np.array([self.lag, 1.0])
        for fp, zp, fz, zz in ((self.pole_frequency, self.pole_damping, self.zero_frequency,
                                self.zero_damping), *self.sections):
            wp, wz = 2.0 * math.pi * fp, 2.0 * math.pi * fz
            numerator = np.polymul(numerator, (wp / wz) ** 2 * np.array([1.0, 2.0 * zz * wz, wz**2]))
            denominator = np.polymul(denominator, [1.0, 2.0 * zp * wp, wp**2])
        return tf2ss(numerator, np.trim_zeros(denominator, "f"))

    def discrete(self, period: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        r"""``(F, G, H, J)``: :math:`z_{k+1} = F z_k + G c_k`, :math:`[y, \dot y]_{k+1} = H z_k + J c_k`.

        The state is :math:`z_k = (\xi_k, c_{k-1})`; the input the command :math:`c_k`, ramped
        from :math:`c_{k-1}` over the period; the outputs the CoM position and velocity at the
        end of the period (velocity :math:`C (A \xi + B u) + D \dot u`, with the ramp's slope).
        """
        from scipy.linalg import expm  # noqa: PLC0415

        a, b, c, d = self.continuous()
        n = a.shape[0]
        block = np.zeros((n + 2, n + 2))  # states xi, u, du/dt (constant over the period)
        block[:n, :n], block[:n, n:n + 1] = a, b
        block[n, n + 1] = 1.0
        step = expm(block * period)
        phi, gamma_u, gamma_r = step[:n, :n], step[:n, n], step[:n, n + 1]
        # u(0) = c_{k-1}, du/dt = (c_k - c_{k-1}) / T
        f = np.zeros((n + 1, n + 1))
        f[:n, :n] = phi
        f[:n, n] = gamma_u - gamma_r / period
        g = np.zeros(n + 1)
        g[:n] = gamma_r / period
        g[n] = 1.0
        c, d = c[0], float(d[0, 0])
        h = np.zeros((2, n + 1))
        j = np.zeros(2)
        h[0] = c @ f[:n]
        j[0] = c @ g[:n] + d
        # velocity at the period's end, where u = c_k: C (A xi_{k+1} + B c_k) + D (c_k - c_{k-1}) / T
        h[1] = (c @ a) @ f[:n]
        h[1, n] -= d / period
        j[1] = (c @ a) @ g[:n] + float(c @ b[:, 0]) + d / period
        return f, g, h, j

    def response(self, frequencies: np.ndarray, period: float) -> np.ndarray:
        """``(F, 2)`` response of the measured position and velocity at ``frequencies`` [Hz].

        The measurement of sample ``k + 1`` over the command of sample ``k``.
        """
        f, g, h, j = self.discrete(period)
        out = np.empty((len(frequencies), 2), dtype=complex)
        for i, frequency in enumerate(np.asarray(frequencies, dtype=float)):
            z = np.exp(2j * math.pi * frequency * period)
            state = np.linalg.solve(z * np.eye(len(f)) - f, g)  # z_k / c_k
            out[i] = h @ state + j
        return out


def fit_sway(frequencies: np.ndarray, response: np.ndarray, period: float, sections: int = 1) -> SwayModel:
    """The :class:`SwayModel` whose position response best fits ``response`` (least squares).

    The static gain stays 1: a translation of the command with the feet translates the robot
    (the standing identification's 2-9 % above 1 at 0.2 Hz is the soles' compliance relative to
    feet that stay put, which a walk's progress does not have). With ``sections = 2`` a second
    pole and zero pair starts at the frequency of the first fit's largest error and is kept only
    if it divides the squared error by more than :data:`SECTION_GAIN`.

    Args:
        frequencies: ``(F,)`` frequencies [Hz].
        response: ``(F,)`` measured position (sample ``k + 1``) over command (sample ``k``), complex.
        period: Control period [s].
        sections: Number of pole and zero pairs (1 or 2).
    """
    from scipy.optimize import least_squares  # noqa: PLC0415

    frequencies = np.asarray(frequencies, dtype=float)
    response = np.asarray(response, dtype=complex)

    def model(p: np.ndarray) -> SwayModel:
        p = [float(v) for v in p]
        rest = tuple(tuple(p[5 + 4 * i:9 + 4 * i]) for i in range((len(p) - 5) // 4))
        return SwayModel(*p[:5], sections=rest)

    def residual(p: np.ndarray) -> np.ndarray:
        error = model(p).response(frequencies, period)[:, 0] - response
        return np.r_[error.real, error.imag]

    best = None
    low, high = [0.05, 1e-3, 0.05, 0.0, 0.0], [20.0, 2.0, 20.0, 2.0, 0.1]
    peak = float(frequencies[np.argmax(np.abs(response))])  # a start at the largest gain
    for start in (peak, 1.0, 2.0, 3.0):
        solution = least_squares(residual, [start, 0.1, 1.2 * start, 0.1, 0.005], bounds=(low, high))
        if best is None or solution.cost < best.cost:
            best = solution
    if sections >= 2:
        error = np.abs(model(best.x).response(frequencies, period)[:, 0] - response)
        start = float(frequencies[np.argmax(error)])
        guess = np.r_[best.x, start, 0.1, 1.2 * start, 0.1]
        second = least_squares(residual, guess, bounds=(low + [0.05, 1e-3, 0.05, 0.0],
                                                        high + [20.0, 2.0, 20.0, 2.0]))
        if second.cost * SECTION_GAIN < best.cost:
            best = second
    return model(best.x)


def excitation_lines(axis: int) -> np.ndarray:
    """Frequencies [Hz] the identification excites on ``axis`` (0: x, odd lines; 1: y, even)."""
    lines = np.arange(1, int(round(TOP_FREQUENCY / BASE_FREQUENCY)) + 1)
    lines = lines[lines >= 2]
    return BASE_FREQUENCY * lines[lines % 2 == (1 - axis)]


def multisine(seed: int = 0):
    """``t -> (2,)`` the identification's excitation [m] (ramped in over the first second)."""
    rng = np.random.default_rng(seed)
    lines = [excitation_lines(axis) for axis in (0, 1)]
    phases = [rng.uniform(0.0, 2.0 * math.pi, len(f)) for f in lines]
    amplitudes = [EXCITATION_RMS * math.sqrt(2.0 / len(f)) for f in lines]

    def excitation(t: float) -> np.ndarray:
        ramp = min(1.0, t)
        return ramp * np.array([amplitudes[i] * np.sin(2 * math.pi * lines[i] * t + phases[i]).sum()
                                for i in (0, 1)])

    return excitation


def measured_response(time: np.ndarray, command: np.ndarray, measured: np.ndarray,
                      lines: np.ndarray, period: float) -> np.ndarray:
    """Ratio of the Fourier coefficients of ``measured`` and ``command`` at ``lines`` [Hz].

    Over the last two whole periods of the multisine (``1 / BASE_FREQUENCY`` each).
    """
    samples = int(round(2.0 / BASE_FREQUENCY / period))
    if len(time) < samples:
        raise ParameterError("identification record", len(time), f">= {samples} samples")
    grid = np.fft.rfftfreq(samples, period)
    bins = [int(np.argmin(np.abs(grid - f))) for f in lines]
    c = np.fft.rfft(command[-samples:])[bins]
    y = np.fft.rfft(measured[-samples:])[bins]
    return y / c


def sway_models(result, period: float) -> tuple[SwayModel, SwayModel]:
    """The sway models ``(x, y)`` fitted to an identification run (module docstring).

    Args:
        result: The :class:`~mpcwalk.sim.result.SimulationResult` of the standing excitation
            (:func:`mpcwalk.sim.loop.identify_sway` runs it).
        period: Control period [s].

    Raises:
        ParameterError: If the robot fell during the excitation.
    """
    if not result.summary["upright"]:
        raise ParameterError("identification", result.summary["robot"], "a robot that stands the excitation")
    models = []
    for axis in (0, 1):
        lines = excitation_lines(axis)
        # the command of row k reaches the measurement of row k + 1
        response = measured_response(result.time[1:], result.com_commanded[:-1, axis],
                                     result.com_measured[1:, axis], lines, period)
        models.append(fit_sway(lines, response, period, sections=2))
    return models[0], models[1]
