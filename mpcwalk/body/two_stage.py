"""Two-stage ZMP correction with the multibody model (seed 2.3.4, 2.7.5).

**First stage.** The cart-table CoM :math:`c(k)` (a preview controller's output, ZMP
:math:`p_{ct}(k) = c - z_c \\ddot c / g`) is turned into joint motion :math:`q(k)` by the
whole-body IK; its multibody ZMP :math:`p_{mb}(k)` (pinocchio, velocities and accelerations by
central differences at the sampling period) differs from :math:`p_{ct}` by

.. math::

    e(k) = p_{mb}(k) - p_{ct}(k).

**Second stage.** A preview controller with the same gains, started at rest at 0, makes a
cart-table ZMP follow :math:`-e`: its CoM :math:`\\Delta c(k)` (with velocity and acceleration) is
added to the first stage's CoM and the IK runs again. The cart-table model is linear, so the
new cart-table ZMP is :math:`p_{ct} + \\Delta p \\approx p_{ct} - e`, and if the multibody error
changes little with the small correction, the new multibody ZMP is

.. math::

    p_{mb}' \\approx p_{ct} - e + e = p_{ct}.

The seed buffers the error for the preview time :math:`T N_L` so the controller sees the
*future* error; offline the whole error signal is known, which is the same.

**Fade-in.** The walk itself starts with an initial phase of one preview time during which the
ZMP reference is constant, so its preview controller starts smoothly. The error :math:`e` has no
such phase: it is non-zero as soon as the CoM moves, and a preview controller at rest facing a
non-zero future reference first moves its ZMP *away* from it (the cart-table is non-minimum
phase), by up to a few millimetres here. The error is therefore multiplied by the rest-to-rest
quintic :math:`\\sigma(k / N_f)` over the first :math:`N_f` samples (one preview time by
default), which trades that start transient for the (small) uncorrected error of the first
preview time.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..com.preview import PreviewController, PreviewGains, compute_gains
from ..errors import MpcwalkError, ParameterError
from ..steps.reference import quintic
from ..trajectory import WalkTrajectory
from .multibody import centroidal_momentum, finite_difference_motion, multibody_zmp
from .wholebody import JointTrajectory, WholeBodyGenerator


@dataclass(frozen=True)
class MultibodyAnalysis:
    """Dynamics of a joint trajectory, sample by sample.

    Attributes:
        zmp: ``(K, 2)`` multibody ZMP [m], world frame, ground ``z = 0``.
        momentum: ``(K, 6)`` centroidal momentum: linear [kg m/s] then angular about the CoM
            [kg m^2/s], world axes.
        com: ``(K, 3)`` CoM position of the multibody model [m].
        cycle_time: ``(K,)`` wall time of one multibody ZMP evaluation [s] (finite differences
            excluded).
    """

    zmp: np.ndarray
    momentum: np.ndarray
    com: np.ndarray
    cycle_time: np.ndarray = field(compare=False)

    @property
    def angular_momentum_z_peak(self) -> float:
        """Largest :math:`|L_z|` [kg m^2/s] over the walk."""
        return float(np.abs(self.momentum[:, 5]).max())


def analyse_motion(model: Any, joints: JointTrajectory, gravity: float) -> MultibodyAnalysis:
    """Multibody ZMP and centroidal momentum of a joint trajectory.

    Args:
        model: Pinocchio model with the free-flyer root (:func:`mpcwalk.body.robots.load_model`).
        joints: The joint trajectory.
        gravity: Gravity acceleration [m/s^2].

    Raises:
        MpcwalkError: If the ZMP is undefined at some sample (non-positive vertical force).
    """
    v, a = finite_difference_motion(model, joints.q, joints.sampling_period)
    data = model.createData()
    count = joints.sample_count
    zmp, momentum, com, cycle = (np.empty((count, 2)), np.empty((count, 6)),
                                 np.empty((count, 3)), np.empty(count))
    for k in range(count):
        start = time.perf_counter()
        try:
            zmp[k] = multibody_zmp(model, data, joints.q[k], v[k], a[k], gravity)
        except ParameterError as error:
            raise MpcwalkError(
                f"no multibody ZMP at sample {k} (t = {joints.time[k]:.3f} s) of the "
                f"{joints.robot} walk: {error.value:.1f} N of vertical contact force, the joint "
                "motion jumps there (a joint limit reached?); try a lower --step-height or "
                "shorter steps") from error
        cycle[k] = time.perf_counter() - start
        com[k] = data.com[0]
        momentum[k] = centroidal_momentum(model, data, joints.q[k], v[k])
    return MultibodyAnalysis(zmp, momentum, com, cycle)


def com_correction(gains: PreviewGains, zmp_error: np.ndarray,
                   fade_in_samples: int = 0) -> np.ndarray:
    """Cart-table states whose ZMP follows ``-zmp_error``, from rest at the origin.

    Args:
        gains: Preview gains (those of the first stage).
        zmp_error: ``(K, 2)`` error :math:`e = p_{mb} - p_{ct}` [m]; held at its last value
            beyond the end for the preview.
        fade_in_samples: :math:`N_f` of the module docstring (0: no fade-in).

    Returns:
        ``(K, 3, 2)`` states :math:`[\\Delta c, \\Delta \\dot c, \\Delta \\ddot c]` of the x and y
        axes.
    """
    controller = PreviewController(gains)
    window = controller.preview_samples
    reference = -np.asarray(zmp_error, dtype=float)
    if fade_in_samples > 0:
        reference = reference.copy()
        head = min(fade_in_samples, len(reference))
        reference[:head] *= quintic(np.arange(head) / fade_in_samples)[:, None]
    padded = np.vstack([reference, np.repeat(reference[-1:], window + 1, axis=0)])
    state = controller.initial_state(np.zeros(2))
    states = np.empty((len(reference), 3, 2))
    for k in range(len(reference)):
        states[k] = state.com_state
        state, _ = controller.step(state, padded[k:k + window + 1])
    return states


def corrected_trajectory(trajectory: WalkTrajectory, correction: np.ndarray) -> WalkTrajectory:
    """The walk with a CoM correction ``(K, 3, 2)`` added (its cart-table ZMP recomputed)."""
    zeros = np.zeros((trajectory.sample_count, 1))
    position = trajectory.com_position + np.hstack([correction[:, 0], zeros])
    acceleration = trajectory.com_acceleration + np.hstack([correction[:, 2], zeros])
    ratio = trajectory.params.zmp_to_com_ratio
    return replace(
        trajectory, com_position=position,
        com_velocity=trajectory.com_velocity + np.hstack([correction[:, 1], zeros]),
        com_acceleration=acceleration, zmp=position[:, :2] - ratio * acceleration[:, :2],
        generator=f"{trajectory.generator}+multibody",
    )


@dataclass(frozen=True)
class StageResult:
    """One pass through the IK and the multibody model.

    Attributes:
        trajectory: The CoM and feet given to the IK.
        joints: The IK's joint trajectory.
        analysis: Its multibody ZMP and momentum.
    """

    trajectory: WalkTrajectory
    joints: JointTrajectory
    analysis: MultibodyAnalysis


@dataclass(frozen=True)
class TwoStageResult:
    """Both stages of the correction.

    Attributes:
        first: IK of the cart-table walk.
        second: IK of the corrected walk.
        com_correction: ``(K, 3, 2)`` correction states added to the CoM.
    """

    first: StageResult
    second: StageResult
    com_correction: np.ndarray

    @property
    def zmp_cart_table(self) -> np.ndarray:
        """``(K, 2)`` cart-table ZMP of the first stage [m]: what the multibody ZMP should match."""
        return self.first.trajectory.zmp

    def zmp_error(self, stage: int) -> np.ndarray:
        """``(K, 2)`` multibody ZMP minus the first stage's cart-table ZMP [m], stage 1 or 2."""
        result = self.first if stage == 1 else self.second
        return result.analysis.zmp - self.zmp_cart_table

    def zmp_error_max(self, stage: int) -> np.ndarray:
        """``(2,)`` largest absolute error per axis [m]."""
        return np.abs(self.zmp_error(stage)).max(axis=0)


def two_stage_correction(
    generator: WholeBodyGenerator,
    trajectory: WalkTrajectory,
    gains: PreviewGains | None = None,
    progress: bool | str = False,
    first: StageResult | None = None,
    fade_in_time: float | None = None,
) -> TwoStageResult:
    """Run the seed's two-stage scheme (module docstring).

    Args:
        generator: Whole-body IK of the robot.
        trajectory: The cart-table walk (first stage).
        gains: Preview gains of the correction; those of the walk's parameters if None.
        progress: Show progress bars; a string labels the second stage's bar.
        first: An already computed first stage for this trajectory (skips its IK).
        fade_in_time: Fade-in of the error [s] (module docstring); the preview time if None.

    Returns:
        Both stages and the correction.
    """
    params = trajectory.params
    if gains is None:
        gains = compute_gains(params.com_height, params.sampling_period, params.preview_time,
                              params.gravity)
    if first is None:
        first = run_stage(generator, trajectory, progress)
    fade = params.preview_time if fade_in_time is None else fade_in_time
    states = com_correction(gains, first.analysis.zmp - trajectory.zmp,
                            int(round(fade / params.sampling_period)))
    second = run_stage(generator, corrected_trajectory(trajectory, states), progress)
    return TwoStageResult(first, second, states)


def run_stage(generator: WholeBodyGenerator, trajectory: WalkTrajectory,
              progress: bool | str = False) -> StageResult:
    """IK of a walk, then its multibody ZMP."""
    joints = generator.solve(trajectory, progress=progress)
    analysis = analyse_motion(generator.model, joints, trajectory.params.gravity)
    return StageResult(trajectory, joints, analysis)
