"""The public Python API. The CLI is a thin layer over these functions."""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from . import _core, errors
from .execution.margin import check_walls
from .output import atomic_write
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

    def save(self, path: str | Path) -> Path:
        """Write the paths atomically (the old file survives any failure)."""
        return atomic_write(path, json.dumps(self.to_json(), indent=1, allow_nan=False) + "\n")


def candidate_paths(
    scenario: Scenario,
    paths: int | None = None,
    penalty: float | None = None,
    heuristic: str | None = None,
    threads: int | None = None,
    stop: _core.Stop | None = None,
) -> CandidatePaths:
    """Up to ``paths`` distinct candidate paths per robot (default: the scenario's planner
    options), searched in parallel on ``threads`` threads (default: all cores), within
    ``stop`` (default: no limit; `LimitReachedError` when it stops the search)."""
    opts = scenario.planner
    k = opts.paths if paths is None else paths
    p = opts.penalty if penalty is None else penalty
    h = opts.heuristic if heuristic is None else heuristic
    queries = [(r.start, r.goal) for r in scenario.robots]
    results = _core.candidate_paths(
        scenario.world.grid, queries, k=k, penalty=p, heuristic=h, threads=threads, stop=stop
    )
    found: dict[str, list[list[Cell]]] = {}
    for robot, result in zip(scenario.robots, results, strict=True):
        if isinstance(result, tuple):
            cls, message = result
            raise getattr(errors, cls)(f"robot {robot.name!r}: {message}")
        found[robot.name] = [[tuple(c) for c in path] for path in result]
    return CandidatePaths(scenario, found, k, p, h)


#: Every planner name, the default first (the core keeps the one list).
SOLVERS = tuple(name for name, _family, _summary in _core.planners())
#: The planners of the seed's method (fixed candidate paths, timing in the coordination space).
COORDINATION_SOLVERS = tuple(name for name, family, _summary in _core.planners() if family == "coordination")
#: ``auto`` uses the fixed-path coordination for fleets up to this size (README, "Which planner"):
#: there it is exact for its paths and takes milliseconds; beyond, the joint state space of the
#: interacting groups outgrows it while the MAPF planner's first plan stays fast.
AUTO_COORDINATION_MAX_ROBOTS = 16
#: Share of the time limit ``auto`` gives the fixed-path coordination before it turns to the
#: MAPF planner with the rest.
AUTO_COORDINATION_SHARE = 0.5

#: progress(phase, evaluated, best_makespan_or_None, elapsed_s) -> stop?
ProgressFn = Callable[[str, int, int | None, float], bool]


class _Clock:
    """The time limit of one ``plan`` call, measured from its start: every phase asks it."""

    def __init__(self, limit: float, started: float | None = None) -> None:
        if not (limit > 0 and math.isfinite(limit)):
            raise errors.InvalidInputError(f"the time limit must be a positive number of seconds, got {limit}")
        self.started = time.perf_counter() if started is None else started
        self.limit = limit

    def elapsed(self) -> float:
        return time.perf_counter() - self.started

    def left(self, share: float = 1.0) -> float:
        """Seconds left, times ``share``; at least a millisecond so a phase can say why it stopped."""
        return max(1e-3, (self.limit - self.elapsed()) * share)


def plan(
    scenario: Scenario,
    solver: str | None = None,
    paths: int | None = None,
    penalty: float | None = None,
    heuristic: str | None = None,
    strict: bool | None = None,
    time_limit: float | None = None,
    progress: ProgressFn | None = None,
    objective: str | None = None,
    seed: int = 0,
    started: float | None = None,
    priority: list[str] | None = None,
    weights: dict[str, float] | None = None,
) -> Plan:
    """Plan ``scenario`` with ``solver`` and return a plan that passed the independent validator.

    Solvers (``SOLVERS``): ``auto`` (the default) picks the fixed-path coordination for fleets
    of at most ``AUTO_COORDINATION_MAX_ROBOTS`` robots and the MAPF planner beyond them, or
    wherever the fixed paths admit no coordination in ``AUTO_COORDINATION_SHARE`` of the time;
    ``exact``, ``lg``, ``lg2``, ``pp`` are the seed's coordination solvers (candidate paths per
    robot, the best combination by branch and bound); ``mapf`` is LaCAM* with PIBT on the whole
    grid. The plan's ``planner`` field says what was asked, what ran and why.

    ``time_limit`` (seconds) holds for the whole call, candidate paths included, counted from
    ``started`` (a ``time.perf_counter()`` reading, e.g. when a command began reading its
    input; default: now); at the limit the best plan so far is returned, or
    ``LimitReachedError`` raised when there is none.
    ``objective``: ``makespan`` (the default), ``sum`` (``sum_of_costs``) or
    ``lexicographic``; ``priority`` (robot names, most important first) and ``weights``
    (name → weight) choose among the trade-offs instead. For a fixed-path plan the choice is
    a point of the Pareto front of its paths' coordinations (`paretoswarm.pareto`); with
    ``makespan`` that is the coordination of least sum of arrivals among those of minimal
    makespan, so no coordination of these paths dominates it (``solver.pareto_optimal``:
    true, or "unknown" where the exact search did not finish). For the MAPF planner the
    objective is what its improvement minimises (``makespan`` or ``sum``).
    ``seed`` seeds the MAPF planner: same input and seed, same plan.

    ``progress(phase, evaluated, best_makespan_or_None, elapsed_s)`` is called when the first
    plan is found and about every 0.1 s during a long search; returning True stops it with
    the best plan so far."""
    opts = scenario.planner
    solver = solver or opts.solver
    if solver not in SOLVERS:
        raise errors.InvalidInputError(f"unknown solver {solver!r} (expected one of {', '.join(SOLVERS)})")
    objective = {"sum": "sum_of_costs"}.get(objective or "makespan", objective or "makespan")
    if objective not in OBJECTIVES:
        raise errors.InvalidInputError(f"unknown objective {objective!r} (expected makespan, sum or lexicographic)")
    clock = _Clock(opts.time_limit if time_limit is None else time_limit, started)
    model = "strict" if strict else scenario.collision.model
    options = _PlanOptions(model, paths, penalty, heuristic, objective, seed, progress)
    n = len(scenario.robots)
    if solver == "mapf":
        result = _plan_mapf(scenario, options, clock, "asked for")
    elif solver in COORDINATION_SOLVERS:
        result = _plan_coordination(scenario, solver, options, clock, clock.left(), "asked for")
    elif n > AUTO_COORDINATION_MAX_ROBOTS:
        why = f"{n} robots: more than {AUTO_COORDINATION_MAX_ROBOTS}, the MAPF planner's size"
        result = _plan_mapf(scenario, options, clock, why)
    else:
        why = f"{n} robots: at most {AUTO_COORDINATION_MAX_ROBOTS}, the fixed-path coordination's size"
        try:
            result = _plan_coordination(scenario, "auto", options, clock, clock.left(AUTO_COORDINATION_SHARE), why)
        except (errors.NoSolutionError, errors.LimitReachedError) as failed:
            why = f"the fixed paths gave no plan ({failed}); the MAPF planner searches the whole grid"
            try:
                result = _plan_mapf(scenario, options, clock, why)
            except errors.NoSolutionError as none:
                raise errors.NoSolutionError(f"{failed}; and over the whole grid: {none}") from None
    if all(r.path is not None for r in result.robots):
        result = _pareto_choice(scenario, result, objective, priority, weights, clock)
    else:
        result = dataclasses.replace(result, solver={**result.solver, "pareto_optimal": "unknown"})
    margin = scenario.collision.grown_margin
    if margin > 0:
        check_walls(result, scenario.world.blocked, margin)
    problems = validate_plan(result, scenario.world.blocked)
    if problems:
        raise RuntimeError(f"internal error: the planner produced an invalid plan: {problems[0]}")
    return result


#: Objectives a plan can be asked for (``sum`` is accepted for ``sum_of_costs``).
OBJECTIVES = ("makespan", "sum_of_costs", "lexicographic")
#: Share of the time left that the Pareto step after a fixed-path plan may take, and at
#: most this many seconds: it refines a plan already found, it must not dominate the run.
PARETO_SHARE = 0.2
PARETO_MAX_S = 1.0


def _pareto_choice(scenario: Scenario, result: Plan, objective, priority, weights, clock: _Clock) -> Plan:
    """The fixed-path plan retimed to the Pareto point asked for (see `plan`)."""
    from . import pareto

    if objective == "makespan" and not priority and not weights:
        seconds = min(clock.left(PARETO_SHARE), PARETO_MAX_S)
        retimed = pareto.pareto_optimal_retime(scenario, result, time_limit=seconds)
        return dataclasses.replace(
            retimed,
            solver={**retimed.solver, "pareto_optimal": _tri(retimed.solver.get("pareto_optimal"))},
            planner=result.planner,
            objective=result.objective,
            lower_bound_sum=result.lower_bound_sum,
            lower_bound_makespan=result.lower_bound_makespan,
        )
    front = pareto.pareto_front(scenario, time_limit=clock.left())
    point = pareto.choose_point(front, "sum" if objective == "sum_of_costs" else objective, priority, weights)
    chosen = point.plan
    note = {
        "objective": objective,
        "priority": list(priority or []),
        "weights": dict(weights or {}),
        "point": point.index,
        "front_points": len(front.points),
        "front_exact": front.exact,
    }
    solver = {**chosen.solver, "pareto_optimal": "true" if front.exact else "unknown"}
    return dataclasses.replace(
        chosen,
        solver=solver,
        planner={**result.planner, "choice": note},
        objective=result.objective,
        lower_bound_sum=result.lower_bound_sum,
        lower_bound_makespan=result.lower_bound_makespan,
    )


def _tri(value) -> str:
    """``pareto_optimal`` as one of "true", "false", "unknown" (one type in every plan, so
    tables of many plans keep one column type)."""
    return {True: "true", False: "false"}.get(value, "unknown") if isinstance(value, bool) else "unknown"


@dataclass(frozen=True)
class _PlanOptions:
    collision: str
    paths: int | None
    penalty: float | None
    heuristic: str | None
    objective: str
    seed: int
    progress: ProgressFn | None


def _envelope_arg(scenario: Scenario, collision: str):
    """(radii pair, core envelope argument) of the envelope model, else (None, None)."""
    if collision != "envelope":
        return None, None
    c = scenario.collision
    margin = c.grown_margin  # the envelope grown by the expected tracking error
    radii = (c.radius_xy + margin, c.radius_z + margin)
    return radii, (scenario.world.cell_size, (radii[0], radii[0], radii[1]))


def _plan_coordination(
    scenario: Scenario, solver: str, o: _PlanOptions, clock: _Clock, seconds: float, why: str
) -> Plan:
    """The seed's method: candidate paths, then the best combination's coordination, within
    ``seconds`` from now."""
    stop = _core.Stop(seconds)
    found = candidate_paths(scenario, paths=o.paths, penalty=o.penalty, heuristic=o.heuristic, stop=stop)
    names = scenario.names
    radii, envelope = _envelope_arg(scenario, o.collision)
    started = time.perf_counter()
    out = _core.coordinate(
        scenario.world.grid,
        [found.paths[n] for n in names],
        names,
        solver=solver,
        collision=o.collision,
        envelope=envelope,
        stop=stop,
        progress=o.progress,
    )
    elapsed = time.perf_counter() - started
    robots = []
    for r, choice, indices, arrival in zip(
        scenario.robots, out.pop("choice"), out.pop("schedules"), out.pop("arrivals"), strict=True
    ):
        path = found.paths[r.name][choice]
        robots.append(RobotPlan(r.name, r.start, r.goal, path, choice, [path[i] for i in indices], arrival))
    shortest = [len(found.paths[r.name][0]) - 1 for r in scenario.robots]
    ran = "+".join(out.get("solvers_used", [])) or out.get("solver")
    return _plan_of(
        scenario,
        o,
        robots,
        makespan=out.pop("makespan"),
        sum_of_costs=out.pop("sum_of_costs"),
        lower_bound=max(len(r.path) - 1 for r in robots),
        shortest=shortest,
        radii=radii,
        solver={
            "name": solver,
            **out,
            "paths_per_robot": found.k,
            "penalty": found.penalty,
            "heuristic": found.heuristic,
            "time_s": round(elapsed, 6),
            "total_time_s": round(clock.elapsed(), 6),
            "margin": scenario.collision.grown_margin,
        },
        planner={"asked": solver, "ran": f"coordination ({ran})", "why": why},
    )


def _finishing_reserve(robots: int, limit: float) -> float:
    """Seconds kept back from the MAPF search for what follows it within the time limit:
    turning the plan into Python data, the independent validator and writing the file
    (measured: about 1 s for 1,000 robots on a 450-step plan); at most a quarter of the limit."""
    return min(0.15 + 0.001 * robots, 0.25 * limit)


def _plan_mapf(scenario: Scenario, o: _PlanOptions, clock: _Clock, why: str) -> Plan:
    """Paths and timing together on the whole grid: LaCAM* with PIBT, then refinement."""
    radii, envelope = _envelope_arg(scenario, o.collision)
    progress = o.progress

    def show(phase: str, elapsed: float, nodes: int, makespan: int | None, _soc: int | None) -> bool:
        return bool(progress(f"mapf: {phase}", nodes, makespan, clock.elapsed()))

    started = time.perf_counter()
    out = _core.solve_mapf(
        scenario.world.grid,
        [r.start for r in scenario.robots],
        [r.goal for r in scenario.robots],
        collision=o.collision,
        envelope=envelope,
        stop=_core.Stop(max(1e-3, clock.left() - _finishing_reserve(len(scenario.robots), clock.limit))),
        seed=o.seed,
        objective="soc" if o.objective == "sum_of_costs" else "makespan",
        progress=show if progress is not None else None,
    )
    elapsed = time.perf_counter() - started
    robots = [
        RobotPlan(r.name, r.start, r.goal, None, None, [tuple(c) for c in cells], arrival)
        for r, cells, arrival in zip(scenario.robots, out["cells"], out["arrivals"], strict=True)
    ]
    stats = dict(out["stats"])
    return _plan_of(
        scenario,
        o,
        robots,
        makespan=out["makespan"],
        sum_of_costs=out["sum_of_costs"],
        lower_bound=out["lower_bound_max"],
        shortest=None,
        bounds=(out["lower_bound_sum"], out["lower_bound_max"]),
        radii=radii,
        solver={
            "name": "mapf",
            **stats,
            "first_plan_s": stats.get("first_solution_s"),
            "proven_optimal": bool(stats.get("makespan_optimal")),
            "seed": o.seed,
            "time_s": round(elapsed, 6),
            "total_time_s": round(clock.elapsed(), 6),
        },
        planner={"asked": "mapf" if why == "asked for" else "auto", "ran": "mapf (LaCAM* + PIBT)", "why": why},
    )


def _plan_of(
    scenario: Scenario,
    o: _PlanOptions,
    robots: list[RobotPlan],
    *,
    makespan: int,
    sum_of_costs: int,
    lower_bound: int,
    shortest: list[int] | None,
    radii,
    solver: dict,
    planner: dict,
    bounds: tuple[int, int] | None = None,
) -> Plan:
    """The plan document of a planner's result."""
    if bounds is None:
        bounds = (sum(shortest), max(shortest, default=0))
    if planner.get("why") == "asked for":
        planner = {**planner, "asked": solver["name"]}
    source = scenario.world.source
    return Plan(
        map=str(Path(source).resolve()) if source else None,
        cell_size=scenario.world.cell_size,
        origin=scenario.world.origin,
        collision=o.collision,
        makespan=makespan,
        sum_of_costs=sum_of_costs,
        lower_bound=lower_bound,
        robots=robots,
        solver=solver,
        objective="sum_of_costs" if o.objective == "sum_of_costs" else "makespan",
        envelope=radii,
        lower_bound_sum=bounds[0],
        lower_bound_makespan=bounds[1],
        planner=planner,
    )
