"""What the controller reads from the simulator every control cycle.

- **CoM** position and velocity of the whole robot (``subtree_com`` and ``subtree_linvel`` of the
  root body, after :func:`mujoco.mj_subtreeVel`): the simulated model's, errors included.
- **Centre of pressure** of the contact forces, per foot and in total: with :math:`f_i` the
  world-frame force of contact point :math:`p_i` (:func:`mujoco.mj_contactForce` rotated out of
  the contact frame), on the ground :math:`z = 0`,

  .. math::

      p_{cop} = \\frac{\\sum_i f_{z,i}\\, p_i}{\\sum_i f_{z,i}},

  which is the ZMP of the contact forces (the contacts are points with ``condim = 3``: no
  torsional moment).
- Optional Gaussian noise and a delay of whole control cycles (:class:`DelayedMeasurements`).
"""

from __future__ import annotations

import collections
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from .model import SimModel, mujoco_module

#: Vertical force [N] below which a foot is not in contact (its CoP is undefined: NaN).
CONTACT_FORCE_THRESHOLD = 5.0


@dataclass(frozen=True)
class Measurement:
    """One control cycle's readings.

    Attributes:
        time: Simulation time [s].
        com_in_world: ``(3,)`` CoM position [m].
        com_velocity_in_world: ``(3,)`` CoM velocity [m/s].
        cop_in_world: ``(2,)`` centre of pressure of all contacts [m] (NaN without contact).
        cop_left_in_world: ``(2,)`` CoP of the left sole's contacts [m] (NaN if unloaded).
        cop_right_in_world: ``(2,)`` CoP of the right sole's contacts [m].
        force_left_in_world: ``(3,)`` total contact force on the left sole [N].
        force_right_in_world: ``(3,)`` total contact force on the right sole [N].
        tilt: Angle between the root body's z axis and the vertical [rad].
    """

    time: float
    com_in_world: np.ndarray
    com_velocity_in_world: np.ndarray
    cop_in_world: np.ndarray
    cop_left_in_world: np.ndarray
    cop_right_in_world: np.ndarray
    force_left_in_world: np.ndarray
    force_right_in_world: np.ndarray
    tilt: float

    def in_contact(self, side: int) -> bool:
        """Whether the sole ``side`` (0 left, 1 right) carries weight."""
        force = self.force_left_in_world if side == 0 else self.force_right_in_world
        return bool(force[2] > CONTACT_FORCE_THRESHOLD)


def _cop(moment: np.ndarray, force_z: float) -> np.ndarray:
    return moment / force_z if force_z > CONTACT_FORCE_THRESHOLD else np.full(2, np.nan)


def measure(sim: SimModel, data: Any) -> Measurement:
    """Read the CoM, the contact forces and their centres of pressure from ``data``."""
    mujoco = mujoco_module()
    model = sim.model
    mujoco.mj_subtreeVel(model, data)
    root = sim.root_body
    forces = np.zeros((2, 3))
    moments = np.zeros((2, 2))  # sum of f_z * (x, y) per sole
    wrench = np.zeros(6)
    left, right = sim.sole_geoms
    for i in range(data.ncon):
        contact = data.contact[i]
        geoms = (contact.geom1, contact.geom2)
        side = 0 if left in geoms else 1 if right in geoms else -1
        if side < 0:
            continue
        mujoco.mj_contactForce(model, data, i, wrench)
        force = contact.frame.reshape(3, 3).T @ wrench[:3]  # contact frame -> world
        if contact.geom1 in sim.sole_geoms:  # the force acts on geom2: the sole is geom1
            force = -force
        forces[side] += force
        moments[side] += force[2] * contact.pos[:2]
    rotation = data.xmat[root].reshape(3, 3)
    tilt = float(np.arccos(np.clip(rotation[2, 2], -1.0, 1.0)))
    return Measurement(
        time=float(data.time),
        com_in_world=data.subtree_com[root].copy(),
        com_velocity_in_world=data.subtree_linvel[root].copy(),
        cop_in_world=_cop(moments.sum(axis=0), float(forces[:, 2].sum())),
        cop_left_in_world=_cop(moments[0], float(forces[0, 2])),
        cop_right_in_world=_cop(moments[1], float(forces[1, 2])),
        force_left_in_world=forces[0], force_right_in_world=forces[1],
        tilt=tilt,
    )


class DelayedMeasurements:
    """Noise and delay between the simulator and the controller.

    Args:
        delay: Delay in control cycles (0: the current reading).
        noise_com: Standard deviation of the CoM position noise [m].
        noise_velocity: Standard deviation of the CoM velocity noise [m/s].
        noise_cop: Standard deviation of the CoP noise [m].
        seed: Seed of the noise generator.
    """

    def __init__(self, delay: int = 0, noise_com: float = 0.0, noise_velocity: float = 0.0,
                 noise_cop: float = 0.0, seed: int = 0):
        self.delay = int(delay)
        self.noise = (noise_com, noise_velocity, noise_cop)
        self.rng = np.random.default_rng(seed)
        self.buffer: collections.deque[Measurement] = collections.deque(maxlen=self.delay + 1)

    def __call__(self, measurement: Measurement) -> Measurement:
        """The reading the controller sees now, given the simulator's current one."""
        com, velocity, cop = self.noise
        if com or velocity or cop:
            rng = self.rng
            measurement = replace(
                measurement,
                com_in_world=measurement.com_in_world + rng.normal(0.0, com, 3) * (com > 0),
                com_velocity_in_world=measurement.com_velocity_in_world
                + rng.normal(0.0, velocity, 3) * (velocity > 0),
                cop_in_world=measurement.cop_in_world + rng.normal(0.0, cop, 2) * (cop > 0))
        self.buffer.append(measurement)
        return self.buffer[0]
