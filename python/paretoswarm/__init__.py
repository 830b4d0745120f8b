"""paretoswarm: Pareto-optimal coordination of robot fleets in 3D grid worlds.

The data flow: a scenario (world + robots) -> candidate paths per robot -> coordination ->
plan -> validate / render / export. See the README for the formats and the CLI.

The names below are imported when first used (PEP 562), so that ``import paretoswarm``
and the command line start fast: numpy, pydantic and the plotting libraries load only
with the modules that need them.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

# The submodule ``paretoswarm.plan`` (light: no numpy) is imported first, so that binding
# the name ``plan`` to the planning function below is not undone later, when the import
# system sets the submodule as an attribute of the package.
from . import plan as _plan_module  # noqa: F401

_WHERE = {
    "__version__": "._core",
    "CandidatePaths": ".api",
    "candidate_paths": ".api",
    "FormatError": ".errors",
    "InvalidInputError": ".errors",
    "LimitReachedError": ".errors",
    "NoSolutionError": ".errors",
    "OutputError": ".errors",
    "ParetoswarmError": ".errors",
    "load_map": ".formats",
    "Plan": ".plan",
    "RobotPlan": ".plan",
    "Robot": ".scenario",
    "Scenario": ".scenario",
    "load_scenario": ".scenario",
    "scenario_from_movingai": ".scenario",
    "World": ".world",
}

__all__ = [
    "CandidatePaths",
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
    "plan",
    "scenario_from_movingai",
]


def plan(scenario, *args, **kwargs):
    """Plan a coordination for ``scenario``: see `paretoswarm.api.plan`."""
    from .api import plan as run

    return run(scenario, *args, **kwargs)


def __getattr__(name: str):
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module 'paretoswarm' has no attribute {name!r}")
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_WHERE))


if TYPE_CHECKING:
    from ._core import __version__
    from .api import CandidatePaths, candidate_paths
    from .errors import (
        FormatError,
        InvalidInputError,
        LimitReachedError,
        NoSolutionError,
        OutputError,
        ParetoswarmError,
    )
    from .formats import load_map
    from .plan import Plan, RobotPlan
    from .scenario import Robot, Scenario, load_scenario, scenario_from_movingai
    from .world import World
