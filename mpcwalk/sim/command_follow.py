r"""The QP loop's command follows the measured capture point beyond a band (opt-in push response).

The default closed loop keeps the commanded CoM (the generator's own cart-table state :math:`s`)
on its plan and replans from it: a push displaces the measured CoM, the stiff servos pull it back
and ask the ankle for more than the sole carries, and the QP never sees a state its constraints
bind on (README, "Push-recovery study"). Here, every control cycle, the command is moved towards
the measured state by the part of their capture-point difference
:math:`\nu_\xi = \nu_c + \nu_{\dot c} / \omega` (:math:`\nu` the measured minus the commanded CoM
position and velocity, :math:`\xi = c + \dot c / \omega`, Englsberger et al. 2011, "Bipedal
walking control based on Capture Point dynamics", IROS) that lies outside a band :math:`\pm\delta`
per axis of the stance foot's frame (a dead zone; the feet's mean heading in double support, so
that the band does not depend on which way the robot faces)

.. math::

    e = \mathrm{sign}(\nu_\xi) \max(|\nu_\xi| - \delta, 0), \qquad
    \Delta s = \frac{T}{\tau} \frac{e}{\nu_\xi} (\nu_c, \nu_{\dot c}, 0),

at the rate :math:`T / \tau` per cycle (period :math:`T`, time constant :math:`\tau`): the
command's capture point moves by :math:`(T/\tau) e`, its position and velocity in the proportion
of the measured innovation's. The QP then replans from a state near the measured one, and its ZMP
constraints bound the ZMP it commands to the supports (Wieber 2006, "Trajectory free linear model
predictive control for stable walking in the presence of strong perturbations", Humanoids, where
the MPC restarts from the perturbed state; here without a reset, the command drawn towards the
measurement only beyond the band). The band keeps hrp2like's nominal walks out of it (their
capture-point innovation stays below 5 cm: they are the default loop's); G1's default walk
exceeds it in 51 cycles (README). A step
of the command's velocity is not an acceleration: the loop keeps it out of the inverse-dynamics
feedforward (otherwise it commands a CoM acceleration towards the push, which runs away).

``axes="sagittal"`` (the default) keeps only the part along the foot's heading: outwards of the
stance foot no step can follow a push (the kinematic region keeps the feet apart), and laterally
the default loop's pull back to the plan survives more (README).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..geometry import rotation_2d

#: What :attr:`CommandFollow.axes` may be.
FOLLOW_AXES = ("both", "sagittal")


@dataclass(frozen=True)
class CommandFollow:
    r"""How the QP loop's command follows the measured state (module docstring).

    The defaults are the study's ``qp-follow`` loop (README, "Push-recovery study").

    Attributes:
        time_constant: :math:`\tau` [s] (> 0).
        band: :math:`\delta`, per axis on the capture point [m] (>= 0); above the nominal sway.
        axes: ``"both"``, or ``"sagittal"``: along the stance foot's heading only.
    """

    time_constant: float = 0.05
    band: float = 0.05
    axes: str = "sagittal"

    def __post_init__(self) -> None:
        if not (math.isfinite(self.time_constant) and self.time_constant > 0.0):
            raise ParameterError("command_follow.time_constant", self.time_constant,
                                 "a finite number > 0 [s]")
        if not (math.isfinite(self.band) and self.band >= 0.0):
            raise ParameterError("command_follow.band", self.band, "a finite number >= 0 [m]")
        if self.axes not in FOLLOW_AXES:
            raise ParameterError("command_follow.axes", self.axes, " or ".join(FOLLOW_AXES))

    def shift(self, innovation: np.ndarray, omega: float, period: float, support: str,
              left_yaw: float, right_yaw: float) -> np.ndarray:
        """``(3, 2)`` move of the command's state this cycle, world frame (:func:`follow_shift`).

        The innovation is taken into the stance foot's frame (:func:`support_heading`), the band
        and the shift applied there (``"sagittal"``: its forward axis only), and the shift
        brought back to the world frame.
        """
        foot_to_world = rotation_2d(support_heading(support, left_yaw, right_yaw))
        local = follow_shift(np.asarray(innovation, dtype=float) @ foot_to_world, omega, self.band,
                             period, self.time_constant)
        if self.axes == "sagittal":
            local[:, 1] = 0.0
        return local @ foot_to_world.T


def dcm_excess(innovation: np.ndarray, omega: float, band: float) -> np.ndarray:
    r"""``(2,)`` the capture point's innovation outside the band :math:`\pm\delta`, per axis [m].

    Args:
        innovation: ``(2, 2)`` measured minus commanded CoM position [m] and velocity [m/s].
        omega: :math:`\sqrt{g / z_c}` [1/s].
        band: :math:`\delta` [m] (>= 0).
    """
    if not (math.isfinite(band) and band >= 0.0):
        raise ParameterError("command_follow_band", band, "a finite number >= 0 [m]")
    nu = np.asarray(innovation[0], dtype=float) + np.asarray(innovation[1], dtype=float) / omega
    return np.sign(nu) * np.maximum(np.abs(nu) - band, 0.0)


def follow_shift(innovation: np.ndarray, omega: float, band: float, period: float,
                 time_constant: float) -> np.ndarray:
    r"""``(3, 2)`` move of the command's cart-table state ``[c, c', c'']`` for one cycle.

    :math:`\Delta s = (T/\tau)(e / \nu_\xi)(\nu_c, \nu_{\dot c}, 0)` per axis (zero inside the band).

    Args:
        innovation: ``(2, 2)`` measured minus commanded CoM position and velocity.
        omega: :math:`\sqrt{g / z_c}` [1/s].
        band: :math:`\delta` [m].
        period: Control period :math:`T` [s].
        time_constant: :math:`\tau` [s] (> 0; at most the whole excess is taken in a cycle).
    """
    if not (math.isfinite(time_constant) and time_constant > 0.0):
        raise ParameterError("command_follow_time", time_constant, "a finite number > 0 [s]")
    innovation = np.asarray(innovation, dtype=float)
    nu = innovation[0] + innovation[1] / omega
    moved = min(1.0, period / time_constant) * dcm_excess(innovation, omega, band)
    share = np.divide(moved, nu, out=np.zeros(2), where=np.abs(nu) > 0.0)
    return np.array([share * innovation[0], share * innovation[1], np.zeros(2)])


def support_heading(support: str, left_yaw: float, right_yaw: float) -> float:
    """The stance foot's heading [rad] (``support`` ``left`` or ``right``), else the feet's mean."""
    if support == "left":
        return float(left_yaw)
    if support == "right":
        return float(right_yaw)
    return math.atan2(math.sin(left_yaw) + math.sin(right_yaw), math.cos(left_yaw) + math.cos(right_yaw))
