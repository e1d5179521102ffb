"""Walking from a velocity command: the QP chooses the footsteps (Herdt et al. 2010).

- :mod:`~mpcwalk.com.velocity.params`: :class:`VelocityCommand`, :class:`KinematicRegion`,
  :class:`VelocityQpParameters`;
- :mod:`~mpcwalk.com.velocity.command`: allowed commands, schedules of commands in time;
- :mod:`~mpcwalk.com.velocity.horizon`: phases, polygons and centres over a cycle's horizon;
- :mod:`~mpcwalk.com.velocity.reference`: velocity and heading references, the walk's history;
- :mod:`~mpcwalk.com.velocity.problem`: the cycle's data and its condensed QP;
- :mod:`~mpcwalk.com.velocity.whitening`: the QP in whitened variables, for every back end;
- :mod:`~mpcwalk.com.velocity.solvers`: daqp, proxsuite and an independent casadi formulation;
- :mod:`~mpcwalk.com.velocity.fallback`: a cycle's attempts (finer key samples, a deferred stop);
- :mod:`~mpcwalk.com.velocity.bounded`: what a walker keeps (all, or the last seconds);
- :mod:`~mpcwalk.com.velocity.walker`: :class:`VelocityWalker`, cycle by cycle;
- :mod:`~mpcwalk.com.velocity.run`: :func:`walk_velocity` over a schedule.
"""

from .bounded import VelocityCycleRecord
from .command import VelocitySchedule, allowed_command, parse_velocity_schedule
from .params import KinematicRegion, VelocityCommand, VelocityQpParameters, velocity_walking_parameters
from .run import walk_velocity
from .walker import VelocityWalker

__all__ = [
    "KinematicRegion",
    "VelocityCommand",
    "VelocityCycleRecord",
    "VelocityQpParameters",
    "VelocitySchedule",
    "VelocityWalker",
    "allowed_command",
    "parse_velocity_schedule",
    "velocity_walking_parameters",
    "walk_velocity",
]
