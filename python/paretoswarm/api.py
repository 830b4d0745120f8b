"""The public Python API. The CLI is a thin layer over these functions."""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from . import errors
from .execution.margin import check_walls
from .execution.safety import Envelope, intrusions
from .execution.trajectory import time_parametrize
from .plan import Plan, RobotPlan
from .scenario import Scenario
from .validate import validate_plan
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


SOLVERS = ("auto", "exact", "lg", "lg2", "pp")


def plan(
    scenario: Scenario,
    solver: str | None = None,
    paths: int | None = None,
    penalty: float | None = None,
    heuristic: str | None = None,
    strict: bool | None = None,
    time_limit: float | None = None,
    progress: Callable[[str, int, int | None, float], bool] | None = None,
) -> Plan:
    """Plan a coordination for ``scenario``: candidate paths per robot, then the best
    combination by branch and bound, each coordinated by ``solver`` (``auto``, ``exact``,
    ``lg``, ``lg2``, ``pp``). Options default to the scenario's. The returned plan has passed the
    independent validator. ``time_limit`` is in seconds.

    ``progress(phase, combinations_evaluated, best_makespan_or_None, elapsed_s)`` is called
    about every 0.1 s during a long search; returning True stops it with the best plan so
    far (as the time limit does)."""
    opts = scenario.planner
    solver = solver or opts.solver
    if solver not in SOLVERS:
        raise errors.InvalidInputError(f"unknown solver {solver!r} (expected one of {', '.join(SOLVERS)})")
    collision = scenario.collision
    model = "strict" if strict else collision.model
    margin = collision.grown_margin
    radii = (collision.radius_xy + margin, collision.radius_z + margin) if model == "envelope" else None
    found = candidate_paths(scenario, paths=paths, penalty=penalty, heuristic=heuristic)
    names = scenario.names
    started = time.perf_counter()
    out = scenario.world.grid.coordinate(
        [found.paths[n] for n in names],
        names,
        solver=solver,
        strict=model == "strict",
        time_limit=opts.time_limit if time_limit is None else time_limit,
        progress=progress,
        envelope=None if radii is None else (scenario.world.cell_size, (radii[0], radii[0], radii[1])),
    )
    elapsed = time.perf_counter() - started
    robots = []
    for r, choice, indices, arrival in zip(
        scenario.robots, out.pop("choice"), out.pop("schedules"), out.pop("arrivals"), strict=True
    ):
        path = found.paths[r.name][choice]
        robots.append(RobotPlan(r.name, r.start, r.goal, path, choice, [path[i] for i in indices], arrival))
    source = scenario.world.source
    result = Plan(
        map=str(Path(source).resolve()) if source else None,
        cell_size=scenario.world.cell_size,
        origin=scenario.world.origin,
        collision=model,
        makespan=out.pop("makespan"),
        sum_of_costs=out.pop("sum_of_costs"),
        lower_bound=max(len(r.path) - 1 for r in robots),
        robots=robots,
        solver={
            "name": solver,
            **out,
            "paths_per_robot": found.k,
            "penalty": found.penalty,
            "heuristic": found.heuristic,
            "time_s": round(elapsed, 6),
            "margin": margin,
        },
        envelope=radii,
    )
    if margin > 0:
        check_walls(result, scenario.world.blocked, margin)
    problems = validate_plan(result, scenario.world.blocked)
    if radii is not None:
        problems += [
            f"{c.a} and {c.b} come inside the envelope at t = {c.time:.2f} s"
            for c in intrusions(time_parametrize(result), Envelope(*radii))
        ]
    if problems:
        raise RuntimeError(f"internal error: the planner produced an invalid plan: {problems[0]}")
    return result
