"""mpcwalk: humanoid walking pattern generation by preview control and constrained QP.

The pipeline, each stage a plain value::

    footstep commands -> FootstepPlan -> SupportSchedule -> ZmpReference
        -> PreviewController | QpWalkingMpc -> WalkTrajectory -> whole body (placo, pinocchio)
"""

from .body.arm_swing import WalkMode
from .body.fitted_walk import robot_feasibility_limits, robot_walking_parameters
from .body.leg_ik import LegGeometry, LegPoseUnreachable, leg_inverse_kinematics
from .body.multibody import multibody_zmp
from .body.reach import LegReachError, check_leg_kinematics
from .body.robots import RobotDescription, available_robots, load_model, robot_description
from .body.two_stage import two_stage_correction
from .body.walk_table import RobotWalkSettings
from .body.wholebody import JointTrajectory, WholeBodyGenerator, WholeBodyParameters
from .com.cart_table import CartTable, rollout
from .com.gains_file import load_gains, save_gains
from .com.mpc import QpWalkingMpc, compare_generators, zmp_margin
from .com.online import OnlineWalker
from .com.preview import PreviewController, PreviewGains, PreviewState, compute_gains
from .com.qp.params import QpParameters
from .com.velocity import (
    KinematicRegion,
    VelocityCommand,
    VelocityCycleRecord,
    VelocityQpParameters,
    VelocitySchedule,
    VelocityWalker,
    walk_velocity,
)
from .com.viability import capture_interval, recoverable_velocity_errors
from .errors import (
    CommandError,
    FootstepError,
    FrameNotFound,
    GainsFileError,
    MissingDependency,
    MpcwalkError,
    NoSolutionFound,
    ParameterError,
    ReferenceMismatch,
    RobotNotFound,
    VelocityClampedWarning,
    VelocityCommandError,
)
from .params import GRAVITY, FeasibilityLimits, PreviewWeights, WalkingParameters
from .sim import (
    CommandFollow,
    ControlParameters,
    Disturbances,
    Push,
    SimulationParameters,
    SimulationResult,
    StabilizerParameters,
    simulate,
)
from .steps.arcs import arc, arc_centered
from .steps.commands import CommandSession, parse_command, parse_script, run_script
from .steps.footsteps import (
    Footstep,
    FootstepPlan,
    Side,
    absolute_plan,
    check_feasibility,
    last_support,
    standing_feet,
    stepseq,
)
from .steps.reference import ZmpReference, zmp_reference
from .steps.schedule import PhaseKind, SupportPhase, SupportSchedule, build_schedule
from .trajectory import CSV_COLUMNS, WalkTrajectory, read_csv

__version__ = "0.1.0"

__all__ = [
    "CommandFollow",
    "ControlParameters",
    "Disturbances",
    "Push",
    "SimulationParameters",
    "SimulationResult",
    "StabilizerParameters",
    "simulate",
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
    "JointTrajectory",
    "KinematicRegion",
    "LegGeometry",
    "LegReachError",
    "LegPoseUnreachable",
    "MissingDependency",
    "MpcwalkError",
    "NoSolutionFound",
    "OnlineWalker",
    "ParameterError",
    "ReferenceMismatch",
    "RobotWalkSettings",
    "PhaseKind",
    "PreviewController",
    "PreviewGains",
    "PreviewState",
    "PreviewWeights",
    "QpParameters",
    "QpWalkingMpc",
    "RobotDescription",
    "RobotNotFound",
    "Side",
    "SupportPhase",
    "SupportSchedule",
    "VelocityClampedWarning",
    "VelocityCommand",
    "VelocityCommandError",
    "VelocityCycleRecord",
    "VelocityQpParameters",
    "VelocitySchedule",
    "VelocityWalker",
    "WalkMode",
    "WalkTrajectory",
    "WalkingParameters",
    "WholeBodyGenerator",
    "WholeBodyParameters",
    "ZmpReference",
    "absolute_plan",
    "arc",
    "arc_centered",
    "available_robots",
    "build_schedule",
    "capture_interval",
    "check_feasibility",
    "check_leg_kinematics",
    "compare_generators",
    "compute_gains",
    "last_support",
    "leg_inverse_kinematics",
    "load_gains",
    "recoverable_velocity_errors",
    "load_model",
    "multibody_zmp",
    "parse_command",
    "parse_script",
    "read_csv",
    "robot_description",
    "robot_feasibility_limits",
    "robot_walking_parameters",
    "rollout",
    "run_script",
    "save_gains",
    "standing_feet",
    "stepseq",
    "two_stage_correction",
    "walk_velocity",
    "zmp_margin",
    "zmp_reference",
    "__version__",
]
