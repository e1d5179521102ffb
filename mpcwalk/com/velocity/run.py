"""A whole velocity walk from a schedule of commands: the library side of ``mpcwalk walk --velocity``."""

from __future__ import annotations

from collections.abc import Sequence

from ...params import WalkingParameters
from ...steps.footsteps import FootstepPlan
from ...trajectory import WalkTrajectory
from .command import VelocitySchedule
from .params import KinematicRegion, VelocityCommand, VelocityQpParameters
from .walker import VelocityWalker


def walk_velocity(schedule: VelocitySchedule | VelocityCommand | Sequence[float], duration: float,
                  params: WalkingParameters | None = None, qp: VelocityQpParameters | None = None,
                  region: KinematicRegion | None = None) -> tuple[WalkTrajectory, FootstepPlan]:
    """Walk ``duration`` seconds after ``schedule`` (or one constant command).

    Each cycle takes the command in force at its start time.

    Returns:
        The trajectory and the footstep plan the QP chose.
    """
    if not isinstance(schedule, VelocitySchedule):
        schedule = VelocitySchedule.constant(schedule)
    walker = VelocityWalker(params, qp, region)
    target = duration / walker.params.sampling_period
    while walker.sample < target - 1e-9:
        command = schedule.at(walker.time)
        if command != walker.command:
            walker.set_velocity(command.vx, command.vy, command.wz)
        walker.advance()
    return walker.trajectory(), walker.plan
