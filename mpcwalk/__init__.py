"""mpcwalk: humanoid walking pattern generation by preview control and constrained QP.

The pipeline, each stage a plain value::

    footstep commands -> FootstepPlan -> SupportSchedule -> ZmpReference
        -> PreviewController | QpWalkingMpc -> WalkTrajectory -> whole body (placo, pinocchio)
"""

from .arcs import arc, arc_centered
from .cart_table import CartTable, rollout
from .commands import CommandSession, parse_command, parse_script, run_script
from .errors import (
    CommandError,
    FootstepError,
    FrameNotFound,
    GainsFileError,
    MissingDependency,
    MpcwalkError,
    NoSolutionFound,
    ParameterError,
    RobotNotFound,
)
from .footsteps import (
    Footstep,
    FootstepPlan,
    Side,
    absolute_plan,
    check_feasibility,
    last_support,
    standing_feet,
    stepseq,
)
from .params import GRAVITY, FeasibilityLimits, PreviewWeights, WalkingParameters
from .preview import (
    PreviewController,
    PreviewGains,
    PreviewState,
    compute_gains,
    load_gains,
    save_gains,
)
from .reference import ZmpReference, zmp_reference
from .schedule import PhaseKind, SupportPhase, SupportSchedule, build_schedule
from .trajectory import CSV_COLUMNS, WalkTrajectory, read_csv

__version__ = "0.1.0"

__all__ = [
    "CSV_COLUMNS",
    "GRAVITY",
    "CartTable",
    "CommandError",
    "CommandSession",
    "FeasibilityLimits",
    "Footstep",
    "FootstepError",
    "FootstepPlan",
    "FrameNotFound",
    "GainsFileError",
    "MissingDependency",
    "MpcwalkError",
    "NoSolutionFound",
    "ParameterError",
    "PhaseKind",
    "PreviewController",
    "PreviewGains",
    "PreviewState",
    "PreviewWeights",
    "RobotNotFound",
    "Side",
    "SupportPhase",
    "SupportSchedule",
    "WalkTrajectory",
    "WalkingParameters",
    "ZmpReference",
    "__version__",
    "absolute_plan",
    "arc",
    "arc_centered",
    "build_schedule",
    "check_feasibility",
    "compute_gains",
    "last_support",
    "load_gains",
    "parse_command",
    "parse_script",
    "read_csv",
    "rollout",
    "run_script",
    "save_gains",
    "standing_feet",
    "stepseq",
    "zmp_reference",
]
