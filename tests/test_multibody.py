"""Multibody ZMP: centroidal and inverse-dynamics computations, static and cart-table cases."""

from __future__ import annotations

import numpy as np
import pinocchio as pin  # noqa: E402
import pytest

from mpcwalk.body import robots
from mpcwalk.body.multibody import (
    centroidal_momentum,
    finite_difference_motion,
    multibody_zmp,
    multibody_zmp_from_rnea,
    multibody_zmp_trajectory,
)
from mpcwalk.errors import ParameterError
from mpcwalk.params import GRAVITY


def test_two_computations_agree_on_random_motion(hrp2like):
    _, model, data = hrp2like
    rng = np.random.default_rng(1)
    for _ in range(50):
        q = pin.randomConfiguration(model)
        q[:3] = rng.uniform(-0.3, 0.3, 3) + [0.0, 0.0, 0.7]
        v = rng.normal(size=model.nv)
        a = rng.normal(size=model.nv)
        for gravity in (GRAVITY, 1.62):
            try:
                expected = multibody_zmp_from_rnea(model, data, q, v, a, gravity)
            except ParameterError:
                continue  # the robot falls faster than gravity: no ZMP
            np.testing.assert_allclose(multibody_zmp(model, data, q, v, a, gravity), expected,
                                       atol=1e-6)
    assert np.allclose(model.gravity.linear, [0.0, 0.0, -9.81])  # restored


def test_static_zmp_is_com_projection(hrp2like):
    description, model, data = hrp2like
    rng = np.random.default_rng(2)
    zero = np.zeros(model.nv)
    for k in range(10):
        q = robots.half_sitting_configuration(description, model) if k == 0 else \
            pin.randomConfiguration(model)
        q[:3] += rng.uniform(-0.2, 0.2, 3) * (k > 0)
        com = pin.centerOfMass(model, model.createData(), q)
        np.testing.assert_allclose(multibody_zmp(model, data, q, zero, zero), com[:2], atol=1e-12)
        np.testing.assert_allclose(multibody_zmp_from_rnea(model, data, q, zero, zero), com[:2],
                                   atol=1e-12)


def translation(t: np.ndarray):
    """Base position, velocity, acceleration of a horizontal sway [m, m/s, m/s^2]."""
    omega = np.array([2.0, 3.0])
    amplitude = np.array([0.05, 0.03])
    position = np.zeros((len(t), 3))
    velocity = np.zeros((len(t), 3))
    acceleration = np.zeros((len(t), 3))
    position[:, :2] = amplitude * np.sin(np.outer(t, omega))
    velocity[:, :2] = amplitude * omega * np.cos(np.outer(t, omega))
    acceleration[:, :2] = -amplitude * omega**2 * np.sin(np.outer(t, omega))
    return position, velocity, acceleration


def test_rigid_translation_gives_cart_table_zmp(hrp2like):
    description, model, data = hrp2like
    q0 = robots.half_sitting_configuration(description, model)
    t = np.linspace(0.0, 2.0, 41)
    position, velocity, acceleration = translation(t)
    for k in range(len(t)):
        q = q0.copy()
        q[:3] += position[k]
        v = np.zeros(model.nv)
        a = np.zeros(model.nv)
        v[:3] = velocity[k]  # identity base orientation: local = world axes
        a[:3] = acceleration[k]
        com = pin.centerOfMass(model, model.createData(), q)
        cart_table = com[:2] - com[2] / GRAVITY * acceleration[k, :2]
        np.testing.assert_allclose(multibody_zmp(model, data, q, v, a), cart_table, atol=1e-12)
        np.testing.assert_allclose(multibody_zmp_from_rnea(model, data, q, v, a), cart_table,
                                   atol=1e-12)
        momentum = centroidal_momentum(model, data, q, v)
        mass = sum(inertia.mass for inertia in model.inertias)
        np.testing.assert_allclose(momentum[:3], mass * velocity[k], atol=1e-12)
        np.testing.assert_allclose(momentum[3:], 0.0, atol=1e-12)


def test_trajectory_helper_matches_cart_table(hrp2like):
    description, model, _ = hrp2like
    q0 = robots.half_sitting_configuration(description, model)
    period = 0.005
    t = np.arange(0.0, 1.0, period)
    position, _, acceleration = translation(t)
    configurations = np.tile(q0, (len(t), 1))
    configurations[:, :3] += position
    zmp = multibody_zmp_trajectory(model, configurations, period)
    com = np.array([pin.centerOfMass(model, model.createData(), q) for q in configurations])
    cart_table = com[:, :2] - com[:, 2:3] / GRAVITY * acceleration[:, :2]
    assert zmp.shape == (len(t), 2)
    np.testing.assert_allclose(zmp[1:-1], cart_table[1:-1], atol=1e-6)


def test_finite_differences_on_a_rotating_base(hrp2like):
    # Base yawing at a varying rate while translating: exact local-frame velocity and
    # spatial acceleration against the central differences on SE(3).
    _, model, _ = hrp2like
    period = 0.002
    t = np.arange(0.0, 0.5, period)
    yaw, yaw_rate, yaw_acc = 0.8 * np.sin(2 * t), 1.6 * np.cos(2 * t), -3.2 * np.sin(2 * t)
    position, velocity, acceleration = translation(t)
    qs = np.tile(pin.neutral(model), (len(t), 1))
    v_exact = np.zeros((len(t), model.nv))
    a_exact = np.zeros((len(t), model.nv))
    joint = robots.joint_q_index(model, "left_knee")
    qs[:, joint] = 0.3 * t**2
    for k in range(len(t)):
        rotation = pin.rpy.rpyToMatrix(0.0, 0.0, yaw[k])
        qs[k, :3] = position[k]
        qs[k, 3:7] = pin.Quaternion(rotation).coeffs()
        omega = np.array([0.0, 0.0, yaw_rate[k]])
        linear = rotation.T @ velocity[k]
        v_exact[k, :3], v_exact[k, 5] = linear, yaw_rate[k]
        a_exact[k, :3] = rotation.T @ acceleration[k] - np.cross(omega, linear)
        a_exact[k, 5] = yaw_acc[k]
        v_exact[k, joint - 1] = 0.6 * t[k]
        a_exact[k, joint - 1] = 0.6
    v, a = finite_difference_motion(model, qs, period)
    np.testing.assert_allclose(v[1:-1], v_exact[1:-1], atol=1e-5)
    np.testing.assert_allclose(a[1:-1], a_exact[1:-1], atol=1e-4)
    np.testing.assert_allclose(v[[0, -1]], v_exact[[0, -1]], atol=1e-2)  # one-sided ends


def test_falling_robot_has_no_zmp(hrp2like):
    description, model, data = hrp2like
    q = robots.half_sitting_configuration(description, model)
    a = np.zeros(model.nv)
    a[2] = -2.0 * GRAVITY
    with pytest.raises(ParameterError, match="vertical contact force"):
        multibody_zmp(model, data, q, np.zeros(model.nv), a)
    with pytest.raises(ParameterError):
        multibody_zmp_from_rnea(model, data, q, np.zeros(model.nv), a)


def test_trajectory_input_checks(hrp2like):
    _, model, _ = hrp2like
    with pytest.raises(ParameterError):
        finite_difference_motion(model, np.zeros((2, model.nq)), 0.005)
    with pytest.raises(ParameterError):
        finite_difference_motion(model, np.tile(pin.neutral(model), (3, 1)), 0.0)


def test_rnea_zmp_with_fresh_data_follows_the_base(hrp2like):
    """Regression: rnea does not update data.oMi, so the base pose must come from q."""
    description, model, _ = hrp2like
    q = robots.half_sitting_configuration(description, model)
    q[:2] += [0.3, -0.1]
    zero = np.zeros(model.nv)
    com = pin.centerOfMass(model, model.createData(), q)
    zmp = multibody_zmp_from_rnea(model, model.createData(), q, zero, zero)
    np.testing.assert_allclose(zmp, com[:2], atol=1e-9)
