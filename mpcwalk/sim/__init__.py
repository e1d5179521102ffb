"""Simulation stage: the walk in MuJoCo, closed loop (replanning, stabilizer, tracking), pushes, the study.

Needs the ``sim`` extra (``pip install 'mpcwalk[sim]'``: MuJoCo) and the ``wholebody`` one.
"""

from .command_follow import CommandFollow
from .loop import simulate
from .params import ControlParameters, Disturbances, Push, SimulationParameters
from .result import SUMMARY_KEYS, SimulationResult
from .setup import robot_walking_parameters, simulation_reference, standing_plan
from .stabilizer import StabilizerParameters

__all__ = [
    "SUMMARY_KEYS",
    "CommandFollow",
    "ControlParameters",
    "Disturbances",
    "Push",
    "SimulationParameters",
    "SimulationResult",
    "StabilizerParameters",
    "robot_walking_parameters",
    "simulate",
    "simulation_reference",
    "standing_plan",
]
