"""Discrete cart-table model (seed section 2.3.3, Kajita et al. ICRA 2003, equation 2.15).

One horizontal axis of the CoM has the state ``x = [c, c', c'']`` (position [m], velocity [m/s],
acceleration [m/s^2]) and the jerk ``u`` [m/s^3] as input, held constant over a period ``T``:

.. math::

    x(k+1) = A x(k) + B u(k), \\qquad p(k) = C x(k)

    A = \\begin{bmatrix} 1 & T & T^2/2 \\\\ 0 & 1 & T \\\\ 0 & 0 & 1 \\end{bmatrix},\\quad
    B = \\begin{bmatrix} T^3/6 \\\\ T^2/2 \\\\ T \\end{bmatrix},\\quad
    C = \\begin{bmatrix} 1 & 0 & -z_c/g \\end{bmatrix}

where ``p`` is the ZMP of the cart-table, ``z_c`` the CoM height and ``g`` gravity. The same
matrices apply to the x and y axes; states of both axes are stacked as columns of a ``(3, 2)``
array throughout mpcwalk.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..params import GRAVITY


@dataclass(frozen=True)
class CartTable:
    """The matrices of the discrete cart-table model.

    Attributes:
        sampling_period: Period ``T`` over which the jerk is constant [s].
        com_height: CoM height ``z_c`` [m].
        gravity: Gravity ``g`` [m/s^2].
    """

    sampling_period: float
    com_height: float
    gravity: float = GRAVITY

    @property
    def state_matrix(self) -> np.ndarray:
        """``A`` (3x3)."""
        t = self.sampling_period
        return np.array([[1.0, t, t * t / 2.0], [0.0, 1.0, t], [0.0, 0.0, 1.0]])

    @property
    def input_matrix(self) -> np.ndarray:
        """``B`` (3,)."""
        t = self.sampling_period
        return np.array([t**3 / 6.0, t * t / 2.0, t])

    @property
    def output_matrix(self) -> np.ndarray:
        """``C`` (3,): maps the state to the cart-table ZMP."""
        return np.array([1.0, 0.0, -self.com_height / self.gravity])

    def step(self, state: np.ndarray, jerk: np.ndarray | float) -> np.ndarray:
        """One period of the model: ``A x + B u`` (state ``(3,)`` or ``(3, n)``)."""
        return self.state_matrix @ state + np.multiply.outer(self.input_matrix, jerk)

    def zmp(self, state: np.ndarray) -> np.ndarray:
        """Cart-table ZMP ``C x`` of a state ``(3,)``, ``(3, n)`` or states ``(K, 3, n)``."""
        return np.tensordot(self.output_matrix, np.asarray(state), axes=([0], [-2]))


def rollout(model: CartTable, initial_state: np.ndarray, jerks: np.ndarray) -> np.ndarray:
    """States obtained by applying ``jerks`` one period each from ``initial_state``.

    Args:
        model: The cart-table model.
        initial_state: ``(3,)`` or ``(3, n)`` state at sample 0.
        jerks: ``(K,)`` or ``(K, n)`` jerks [m/s^3], ``jerks[k]`` applied from sample k to k+1.

    Returns:
        ``(K + 1, 3)`` or ``(K + 1, 3, n)`` states, ``states[0] = initial_state``.
    """
    states = [np.asarray(initial_state, dtype=float)]
    a, b = model.state_matrix, model.input_matrix
    for jerk in np.asarray(jerks, dtype=float):
        states.append(a @ states[-1] + np.multiply.outer(b, jerk))
    return np.array(states)
