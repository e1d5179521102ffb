"""ZMP reference and foot trajectories sampled every period (seed section 2.7.2).

Sample ``k`` is at time ``t_k = k T``. Within a phase of ``n`` samples the progress of sample
``i`` is ``s = (i + 1) / n``, so the last sample of a phase reaches the phase's end values.

- ZMP shifts (double support) follow the quintic ``\\sigma(s) = 10 s^3 - 15 s^4 + 6 s^5``, which
  has zero velocity and acceleration at both ends.
- The swing foot moves in x, y and yaw along the same quintic, rises as
  ``z(s) = h\\, 64 s^3 (1 - s)^3`` (apex ``h`` at mid-swing, zero velocity and acceleration at
  lift-off and touch-down), and pitches by the landing angle ``\\omega``: ``+\\omega`` (toe down)
  after take-off and ``-\\omega`` (toe up) before landing, through the same bump, flat at both
  ends. Supporting feet are flat and still.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..params import WalkingParameters
from .footsteps import Footstep, FootstepPlan, Side
from .schedule import PhaseKind, SupportPhase, SupportSchedule, build_schedule

#: Column names of a foot pose row.
FOOT_POSE_COLUMNS = ("x", "y", "z", "roll", "pitch", "yaw")


def quintic(s: np.ndarray) -> np.ndarray:
    """Rest-to-rest quintic ``10 s^3 - 15 s^4 + 6 s^5`` on ``[0, 1]``."""
    return s**3 * (10.0 - 15.0 * s + 6.0 * s * s)


def bump(s: np.ndarray) -> np.ndarray:
    """``64 s^3 (1-s)^3``: 0 at both ends with zero velocity and acceleration, 1 at ``s = 1/2``."""
    return 64.0 * s**3 * (1.0 - s) ** 3


@dataclass(frozen=True)
class ZmpReference:
    """The ZMP stack of the seed: everything the controller needs every sampling period.

    Attributes:
        schedule: The support phases it was sampled from.
        time: ``(K,)`` sample times [s].
        zmp: ``(K, 2)`` ZMP reference [m], world frame.
        phase_index: ``(K,)`` index into ``schedule.phases`` of every sample.
        left_foot: ``(K, 6)`` left sole pose ``x, y, z, roll, pitch, yaw`` [m, rad], world frame.
        right_foot: ``(K, 6)`` right sole pose, same layout.
        first_sample: Index in the walk of the first row (0 for a whole walk; an online walker
            keeps only a window of the walk, from the phase under way: its rows are the samples
            ``first_sample .. first_sample + K - 1``, ``time`` holds their times in the walk,
            and ``schedule.phases`` the window's phases, with their start samples in the walk).
    """

    schedule: SupportSchedule
    time: np.ndarray
    zmp: np.ndarray
    phase_index: np.ndarray
    left_foot: np.ndarray
    right_foot: np.ndarray
    first_sample: int = 0

    @property
    def params(self) -> WalkingParameters:
        """The walking parameters."""
        return self.schedule.params

    @property
    def sample_count(self) -> int:
        """Number of samples ``K``."""
        return len(self.time)

    @property
    def support(self) -> np.ndarray:
        """``(K,)`` labels ``'double'``, ``'left'`` or ``'right'`` (single support on that foot)."""
        labels = np.array([phase.support_label for phase in self.schedule.phases])
        return labels[self.phase_index]

    @property
    def end_sample(self) -> int:
        """Index in the walk one past the last row."""
        return self.first_sample + len(self.time)

    def polygon(self, sample: int) -> np.ndarray:
        """Support polygon ``(M, 2)`` of row ``sample`` [m], world frame."""
        return self.schedule.phases[self.phase_index[sample]].polygon

    def padded_zmp(self, extra: int) -> np.ndarray:
        """``(K + extra, 2)`` ZMP reference, held at its last value past the end."""
        return np.vstack([self.zmp, np.repeat(self.zmp[-1:], extra, axis=0)])


def _pose(step: Footstep) -> np.ndarray:
    return np.array([step.x, step.y, 0.0, 0.0, 0.0, step.yaw])


def _swing(start: Footstep, end: Footstep, s: np.ndarray, params: WalkingParameters) -> np.ndarray:
    sigma = quintic(s)[:, None]
    poses = np.empty((len(s), 6))
    poses[:, :2] = start.position + sigma * (end.position - start.position)
    poses[:, 2] = params.step_height * bump(s)
    poses[:, 3] = 0.0
    first_half = s < 0.5
    poses[:, 4] = np.where(first_half, bump(np.clip(2 * s, 0, 1)), -bump(np.clip(2 * s - 1, 0, 1)))
    poses[:, 4] *= params.landing_angle
    dyaw = np.remainder(end.yaw - start.yaw + np.pi, 2 * np.pi) - np.pi
    poses[:, 5] = start.yaw + sigma[:, 0] * dyaw
    return poses


def phase_samples(phase: SupportPhase,
                  params: WalkingParameters) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """ZMP ``(n, 2)``, left and right foot poses ``(n, 6)`` of the ``n`` samples of one phase."""
    s = (np.arange(phase.sample_count) + 1.0) / phase.sample_count
    if phase.kind is PhaseKind.DOUBLE:
        zmp = phase.zmp_start + quintic(s)[:, None] * (phase.zmp_end - phase.zmp_start)
    else:
        zmp = np.repeat(phase.zmp_end[None, :], phase.sample_count, axis=0)
    feet = {}
    for side, foot in ((Side.LEFT, phase.left_foot), (Side.RIGHT, phase.right_foot)):
        if phase.kind is PhaseKind.SINGLE and side is not phase.support_side:
            feet[side] = _swing(foot, phase.swing_target, s, params)
        else:
            feet[side] = np.repeat(_pose(foot)[None, :], phase.sample_count, axis=0)
    return zmp, feet[Side.LEFT], feet[Side.RIGHT]


def zmp_reference(
    plan: FootstepPlan | SupportSchedule, params: WalkingParameters | None = None
) -> ZmpReference:
    """Sample the ZMP reference and the foot trajectories of a plan every sampling period.

    Args:
        plan: A footstep plan (timed with ``params``) or an already built schedule.
        params: Walking parameters (ignored when a schedule is given).

    Returns:
        The sampled reference.
    """
    schedule = plan if isinstance(plan, SupportSchedule) else build_schedule(plan, params)
    pieces = [phase_samples(phase, schedule.params) for phase in schedule.phases]
    zmp = np.vstack([p[0] for p in pieces])
    left = np.vstack([p[1] for p in pieces])
    right = np.vstack([p[2] for p in pieces])
    time = np.arange(len(zmp)) * schedule.params.sampling_period
    return ZmpReference(schedule, time, zmp, schedule.phase_indices(), left, right)
