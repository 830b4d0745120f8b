"""Candidate paths per robot (seed §3.1–3.2): A* and alternatives under the reuse penalty,
all robots in parallel in the core with the GIL released."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from .._core import candidate_paths as core_candidate_paths
from ..budget import Deadline
from ..errors import InvalidInputError, LimitReachedError, NoSolutionError
from ..output import atomic_write
from ..scenario import Scenario
from ..world import Cell

PATHS_FORMAT = "paretoswarm.paths/1"
#: The classes the core names for a query it could not answer.
_ERRORS = {e.__name__: e for e in (InvalidInputError, LimitReachedError, NoSolutionError)}


@dataclass(frozen=True)
class CandidatePaths:
    """Candidate paths per robot (robot order of the scenario), each a list of grid cells,
    the first one a shortest path. Lengths are in steps (cells - 1)."""

    scenario: Scenario
    paths: dict[str, list[list[Cell]]]
    k: int
    penalty: float
    heuristic: str

    def to_json(self) -> dict:
        world = self.scenario.world
        return {
            "format": PATHS_FORMAT,
            "map": world.source,
            "cell_size": list(world.cell_size),
            "origin": list(world.origin),
            "k": self.k,
            "penalty": self.penalty,
            "heuristic": self.heuristic,
            "robots": [
                {
                    "name": r.name,
                    "start": list(r.start),
                    "goal": list(r.goal),
                    "paths": [[list(c) for c in p] for p in self.paths[r.name]],
                }
                for r in self.scenario.robots
            ],
        }

    def save(self, path: str | Path) -> Path:
        """Write the paths atomically (the old file survives any failure)."""
        return atomic_write(path, json.dumps(self.to_json(), indent=1, allow_nan=False) + "\n")


def candidate_paths(
    scenario: Scenario,
    paths: int | None = None,
    penalty: float | None = None,
    heuristic: str | None = None,
    threads: int | None = None,
    deadline: Deadline | None = None,
) -> CandidatePaths:
    """Up to ``paths`` distinct candidate paths per robot (default: the scenario's request),
    searched in parallel on ``threads`` threads (default: all cores), within ``deadline``."""
    request = scenario.request
    k = request.paths if paths is None else paths
    p = request.penalty if penalty is None else penalty
    h = request.heuristic if heuristic is None else heuristic
    queries = [(r.start, r.goal) for r in scenario.robots]
    stop = deadline.stop if deadline is not None else None
    results = core_candidate_paths(
        scenario.world.grid, queries, k=k, penalty=p, heuristic=h, threads=threads, stop=stop
    )
    found: dict[str, list[list[Cell]]] = {}
    for robot, result in zip(scenario.robots, results, strict=True):
        if isinstance(result, tuple):
            cls, message = result
            raise _ERRORS[cls](f"robot {robot.name!r}: {message}")
        found[robot.name] = [[tuple(c) for c in path] for path in result]
    return CandidatePaths(scenario, found, k, p, h)
