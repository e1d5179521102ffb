r"""ZMP of the full multibody model (seed section 2.3.4), computed with pinocchio.

The robot's velocity ``v`` and acceleration ``a`` follow pinocchio's convention: for the
free-flyer the linear and angular parts are expressed in the base frame (``a`` is the derivative
of ``v``, the spatial acceleration). All results are in the world frame, the ground being the
plane ``z = 0`` and gravity :math:`-g e_z`.

**ZMP from the centroidal momentum.** With the mass :math:`m`, the CoM :math:`c` and the angular
momentum :math:`L` about the CoM, the contact wrench is :math:`f = m (\ddot c + g e_z)` and its
moment about the CoM :math:`\dot L`. The moment about a ground point :math:`p` is
:math:`n_p = \dot L + (c - p) \times f`; the ZMP is the point where its horizontal components
vanish:

.. math::

    p_x = c_x - \frac{c_z\, m \ddot c_x + \dot L_y}{m (\ddot c_z + g)}, \qquad
    p_y = c_y - \frac{c_z\, m \ddot c_y - \dot L_x}{m (\ddot c_z + g)}.

For a robot at rest :math:`p = (c_x, c_y)`; for a rigid translation at constant height it is the
cart-table ZMP :math:`p = c - c_z \ddot c / g`.

**ZMP from inverse dynamics (independent check).** The first six components of
:math:`\tau = \mathrm{RNEA}(q, v, a)` are the wrench the ground must exert on the robot,
expressed in the base frame at the base origin. Moved to the world origin, :math:`(f, n_O)`, the
moment about :math:`p` is :math:`n_O - p \times f`, whence

.. math::

    p_x = -\frac{n_{O,y}}{f_z}, \qquad p_y = \frac{n_{O,x}}{f_z},

the seed's equation (2.6) :math:`p_x = -\tau_y / (m g)`, :math:`p_y = \tau_x / (m g)`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import optional as _optional
from ..errors import ParameterError
from ..params import GRAVITY

#: Smallest vertical contact force [N] for which a ZMP is defined.
MIN_VERTICAL_FORCE = 1e-9




def _zmp_from_wrench_at_origin(force: np.ndarray, moment: np.ndarray) -> np.ndarray:
    if force[2] <= MIN_VERTICAL_FORCE:
        raise ParameterError("vertical contact force", float(force[2]),
                             "must be > 0 N for the ZMP to exist (the robot is not falling "
                             "faster than gravity)")
    return np.array([-moment[1] / force[2], moment[0] / force[2]])


def centroidal_momentum(model: Any, data: Any, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    r"""Centroidal momentum: linear momentum and angular momentum about the CoM.

    Args:
        model: Pinocchio model.
        data: Its data (updated: ``data.com[0]``, ``data.hg``).
        q: Configuration ``(nq,)``.
        v: Velocity ``(nv,)`` (pinocchio convention).

    Returns:
        ``(6,)``: :math:`m \dot c` [kg m/s] then :math:`L` [kg m^2/s], world axes.
    """
    pin = _optional.pinocchio()
    momentum = pin.computeCentroidalMomentum(model, data, np.asarray(q, float),
                                             np.asarray(v, float))
    return np.concatenate([momentum.linear, momentum.angular])


def multibody_zmp(
    model: Any, data: Any, q: np.ndarray, v: np.ndarray, a: np.ndarray, gravity: float = GRAVITY
) -> np.ndarray:
    """ZMP on the ground of the full model, from the rate of change of the centroidal momentum.

    Args:
        model: Pinocchio model with a free-flyer root (:func:`mpcwalk.body.robots.load_model`).
        data: Its data (updated).
        q: Configuration ``(nq,)``.
        v: Velocity ``(nv,)``.
        a: Acceleration ``(nv,)``.
        gravity: Gravity acceleration [m/s^2].

    Returns:
        ``(2,)`` ZMP in the world frame on ``z = 0`` [m].

    Raises:
        ParameterError: If the vertical contact force is not positive.
    """
    pin = _optional.pinocchio()
    rate = pin.computeCentroidalMomentumTimeVariation(
        model, data, np.asarray(q, float), np.asarray(v, float), np.asarray(a, float)
    )
    com = data.com[0]
    mass = data.mass[0]
    force = rate.linear + np.array([0.0, 0.0, mass * gravity])
    moment_at_origin = rate.angular + np.cross(com, force)
    return _zmp_from_wrench_at_origin(force, moment_at_origin)


def multibody_zmp_from_rnea(
    model: Any, data: Any, q: np.ndarray, v: np.ndarray, a: np.ndarray, gravity: float = GRAVITY
) -> np.ndarray:
    """ZMP from the floating-base wrench of the recursive Newton-Euler algorithm.

    An independent computation of :func:`multibody_zmp` (see the module docstring). The model's
    gravity is set to :math:`-g e_z` for the call and restored afterwards.

    Args:
        model: Pinocchio model with a free-flyer root.
        data: Its data (updated).
        q: Configuration ``(nq,)``.
        v: Velocity ``(nv,)``.
        a: Acceleration ``(nv,)``.
        gravity: Gravity acceleration [m/s^2].

    Returns:
        ``(2,)`` ZMP in the world frame on ``z = 0`` [m].
    """
    pin = _optional.pinocchio()
    if model.njoints < 2 or model.joints[1].nq != 7:
        raise ParameterError("model", model.name, "a model with a free-flyer root joint "
                             "(mpcwalk.body.robots.load_model)")
    saved = model.gravity.copy()
    try:
        model.gravity = pin.Motion(np.array([0.0, 0.0, -gravity]), np.zeros(3))
        tau = pin.rnea(model, data, np.asarray(q, float), np.asarray(v, float),
                       np.asarray(a, float))
    finally:
        model.gravity = saved
    wrench_in_base = pin.Force(tau[:6].copy())
    # Root joint placement from q itself (rnea does not update data.oMi).
    transform_base_to_world = model.jointPlacements[1] * pin.XYZQUATToSE3(np.asarray(q)[:7])
    wrench_in_world = transform_base_to_world.act(wrench_in_base)  # at the origin, world axes
    return _zmp_from_wrench_at_origin(wrench_in_world.linear, wrench_in_world.angular)


def finite_difference_motion(
    model: Any, configurations: np.ndarray, sampling_period: float
) -> tuple[np.ndarray, np.ndarray]:
    r"""Velocities and accelerations of a configuration trajectory, by central differences.

    With :math:`\delta^\pm_k = q_{k \pm 1} \ominus q_k` (``pin.difference(model, q_k,
    q_{k±1})``, in the tangent space at :math:`q_k`, so the free-flyer is handled on SE(3)):

    .. math::

        v_k = \frac{\delta^+_k - \delta^-_k}{2T}, \qquad
        a_k = \frac{\delta^+_k + \delta^-_k}{T^2},

    both second-order accurate. At the two ends, :math:`v` is the one-sided difference
    (first order) and :math:`a` is copied from the neighbouring sample.

    Args:
        model: Pinocchio model.
        configurations: ``(N, nq)`` configurations sampled every ``sampling_period``, ``N >= 3``.
        sampling_period: Time between samples [s].

    Returns:
        ``(v, a)``, each ``(N, nv)``.
    """
    pin = _optional.pinocchio()
    qs = np.asarray(configurations, dtype=float)
    if qs.ndim != 2 or qs.shape[1] != model.nq or qs.shape[0] < 3:
        raise ParameterError("configurations", qs.shape, f"an (N, {model.nq}) array, N >= 3")
    if not sampling_period > 0.0:
        raise ParameterError("sampling_period", sampling_period, "must be > 0 s")
    count = qs.shape[0]
    forward = np.array([pin.difference(model, qs[k], qs[k + 1]) for k in range(count - 1)])
    backward = np.array([pin.difference(model, qs[k], qs[k - 1]) for k in range(1, count)])
    v = np.empty((count, model.nv))
    a = np.empty((count, model.nv))
    v[1:-1] = (forward[1:] - backward[:-1]) / (2.0 * sampling_period)
    a[1:-1] = (forward[1:] + backward[:-1]) / sampling_period**2
    v[0] = forward[0] / sampling_period
    v[-1] = -backward[-1] / sampling_period
    a[0], a[-1] = a[1], a[-2]
    return v, a


def multibody_zmp_trajectory(
    model: Any,
    configurations: np.ndarray,
    sampling_period: float,
    gravity: float = GRAVITY,
    data: Any = None,
) -> np.ndarray:
    """Multibody ZMP along a configuration trajectory.

    Velocities and accelerations come from :func:`finite_difference_motion`; the ZMP of each
    sample from :func:`multibody_zmp`.

    Args:
        model: Pinocchio model with a free-flyer root.
        configurations: ``(N, nq)`` configurations sampled every ``sampling_period`` [s].
        sampling_period: Time between samples [s].
        gravity: Gravity acceleration [m/s^2].
        data: Pinocchio data to reuse, or None for a new one.

    Returns:
        ``(N, 2)`` ZMP in the world frame [m].
    """
    v, a = finite_difference_motion(model, configurations, sampling_period)
    data = model.createData() if data is None else data
    return np.array([multibody_zmp(model, data, q, vk, ak, gravity)
                     for q, vk, ak in zip(configurations, v, a, strict=True)])
