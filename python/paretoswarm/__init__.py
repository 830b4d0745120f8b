"""paretoswarm: Pareto-optimal coordination of robot fleets in 3D grid worlds.

The data flow: a scenario (world, robots, fleet model, request) -> planning (candidate
paths and coordination, or the MAPF planner; the Pareto point asked for) -> a plan that
carries its fleet and request -> validate / check / simulate / export / view. See the
README and docs/ for the formats and the command line.

The names below are imported when first used (PEP 562), so that ``import paretoswarm``
and the command line start fast: numpy, pydantic and the plotting libraries load only
with the modules that need them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

# The submodule ``paretoswarm.plan`` (light: no numpy) is imported first, so that binding
# the name ``plan`` to the planning function below is not undone later, when the import
# system sets the submodule as an attribute of the package.
from . import plan as _plan_module  # noqa: F401
from ._lazy import lazy_attributes

_WHERE = {
    "__version__": "._core",
    "CandidatePaths": ".planning",
    "candidate_paths": ".planning",
    "Deadline": ".budget",
    "Fleet": ".fleet",
    "Request": ".request",
    "pareto_front": ".planning",
    "FormatError": ".errors",
    "InvalidInputError": ".errors",
    "LimitReachedError": ".errors",
    "NoSolutionError": ".errors",
    "OutputError": ".errors",
    "ParetoswarmError": ".errors",
    "load_map": ".formats",
    "load_scenario": ".formats",
    "scenario_from_movingai": ".formats",
    "Plan": ".plan",
    "RobotPlan": ".plan",
    "Robot": ".scenario",
    "Scenario": ".scenario",
    "World": ".world",
}

__all__ = [
    "CandidatePaths",
    "Deadline",
    "Fleet",
    "Request",
    "FormatError",
    "InvalidInputError",
    "LimitReachedError",
    "NoSolutionError",
    "OutputError",
    "ParetoswarmError",
    "Plan",
    "Robot",
    "RobotPlan",
    "Scenario",
    "World",
    "__version__",
    "candidate_paths",
    "load_map",
    "load_scenario",
    "pareto_front",
    "plan",
    "scenario_from_movingai",
]


def plan(scenario, *args, **kwargs):
    """Plan ``scenario``: see `paretoswarm.planning.planner.plan`."""
    from .planning import plan as run

    return run(scenario, *args, **kwargs)


__getattr__, __dir__ = lazy_attributes(__name__, _WHERE, globals())


if TYPE_CHECKING:
    from ._core import __version__
    from .budget import Deadline
    from .errors import (
        FormatError,
        InvalidInputError,
        LimitReachedError,
        NoSolutionError,
        OutputError,
        ParetoswarmError,
    )
    from .fleet import Fleet
    from .formats import load_map, load_scenario, scenario_from_movingai
    from .plan import Plan, RobotPlan
    from .planning import CandidatePaths, candidate_paths, pareto_front
    from .request import Request
    from .scenario import Robot, Scenario
    from .world import World
