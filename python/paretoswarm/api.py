"""The public Python API. The CLI is a thin layer over these functions."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from . import errors
from .scenario import Scenario
from .world import Cell

PATHS_FORMAT = "paretoswarm.paths/1"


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

    def save(self, path: str | Path) -> None:
        Path(path).write_text(json.dumps(self.to_json(), indent=1) + "\n", encoding="utf-8")


def candidate_paths(
    scenario: Scenario,
    paths: int | None = None,
    penalty: float | None = None,
    heuristic: str | None = None,
    threads: int | None = None,
) -> CandidatePaths:
    """Up to ``paths`` distinct candidate paths per robot (default: the scenario's planner
    options), searched in parallel on ``threads`` threads (default: all cores)."""
    opts = scenario.planner
    k = opts.paths if paths is None else paths
    p = opts.penalty if penalty is None else penalty
    h = opts.heuristic if heuristic is None else heuristic
    queries = [(r.start, r.goal) for r in scenario.robots]
    results = scenario.world.grid.paths(queries, k=k, penalty=p, heuristic=h, threads=threads)
    found: dict[str, list[list[Cell]]] = {}
    for robot, result in zip(scenario.robots, results, strict=True):
        if isinstance(result, tuple):
            cls, message = result
            raise getattr(errors, cls)(f"robot {robot.name!r}: {message}")
        found[robot.name] = [[tuple(c) for c in path] for path in result]
    return CandidatePaths(scenario, found, k, p, h)
