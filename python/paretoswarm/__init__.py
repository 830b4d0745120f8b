"""paretoswarm: Pareto-optimal coordination of robot fleets in 3D grid worlds.

The data flow: a scenario (world + robots) -> candidate paths per robot -> coordination ->
plan -> validate / render / export. See the README for the formats and the CLI.
"""

from ._core import __version__
from .api import CandidatePaths, candidate_paths, plan
from .errors import (
    FormatError,
    InvalidInputError,
    LimitReachedError,
    NoSolutionError,
    ParetoswarmError,
)
from .formats import load_map
from .plan import Plan, RobotPlan
from .scenario import Robot, Scenario, load_scenario, scenario_from_movingai
from .world import World

__all__ = [
    "CandidatePaths",
    "Plan",
    "RobotPlan",
    "FormatError",
    "InvalidInputError",
    "LimitReachedError",
    "NoSolutionError",
    "ParetoswarmError",
    "Robot",
    "Scenario",
    "World",
    "__version__",
    "candidate_paths",
    "load_map",
    "load_scenario",
    "plan",
    "scenario_from_movingai",
]
