"""Pareto fronts of arrival vectors, choosing a point of a front, and retiming a plan to a
Pareto-optimal coordination of its paths.

Each robot's cost is its arrival time; a coordination dominates another when no robot
arrives later and one arrives earlier (Ghrist, O'Kane & LaValle, IJRR 2005). The front is
the set of arrival vectors nothing dominates, each with one complete plan reaching it and
its passing orders (which robot was first at each shared cell). The core computes it
(``paretoswarm_core::pareto``) under the scenario's fleet (its collision model, the
envelope grown by its margin); every point's plan passes the independent validator before
it is returned or written.
"""

from __future__ import annotations

import dataclasses
import itertools

from .._core import min_sum_at_makespan
from .._core import pareto_front as core_pareto_front
from ..budget import Deadline, interruptible
from ..errors import InvalidInputError, NoSolutionError
from ..front import Front, FrontPoint
from ..plan import Plan
from ..scenario import Scenario
from .document import plan_document, require_valid
from .paths import candidate_paths

OBJECTIVES = ("makespan", "sum", "sum_of_costs", "lexicographic")
DEFAULT_MAX_POINTS = 1000
#: share of a front's time kept for building and validating the points' plans
VALIDATION_SHARE = 0.15


def front_of_plan(
    scenario: Scenario,
    planned: Plan,
    deadline: Deadline,
    *,
    max_points: int = DEFAULT_MAX_POINTS,
    over_combinations: bool = False,
    backing_up: bool = True,
    plan_s: float = 0.0,
) -> Front:
    """The Pareto front of arrival vectors of ``scenario`` under its fleet and request, on
    the paths of ``planned`` (a plan of this scenario; ``plan_s`` the seconds it took).
    Without ``over_combinations`` the front is that of those paths (for a plan that searched
    the whole grid, its routes: the schedules without their waits); with it, the front of
    the union over every combination of the request's candidate paths, the plan's
    combination searched first. An approximate front includes the plan's own coordination
    when nothing found weakly dominates it. ``backing_up`` lets robots back up along their
    paths, as the planners do. At the deadline, or at ``max_points``, the front is the
    points found so far and says it is approximate. Raises `InvalidInputError` for bad
    arguments, `NoSolutionError` when no coordination exists."""
    started = deadline.elapsed() - plan_s
    raw = _search_front(scenario, planned, deadline, max_points, over_combinations, backing_up)
    names = scenario.names
    approximations = list(raw.stats["approximations"])
    points = []
    for i, q in enumerate(raw.points):
        if points and deadline.expired():  # the points' plans, validated, within the limit too
            approximations.append("time_limit" if not deadline.cancelled else "cancelled")
            break
        plan = _point_plan(scenario, raw, i, planned)
        points.append(FrontPoint(i, dict(zip(names, q.arrivals, strict=True)), plan, q.named(names)))
    if not points and raw.exact:
        raise NoSolutionError("no coordination of the robots' paths exists")
    return Front(
        robots=names,
        collision=scenario.fleet.collision,
        points=points,
        exact=raw.exact and len(points) == len(raw.points),
        approximations=sorted(set(approximations)),
        over_combinations=over_combinations,
        backing_up=backing_up,
        map=planned.map,
        stats={
            "time_s": round(deadline.elapsed() - started, 6),
            "plan_time_s": round(plan_s, 6),
            "work": raw.stats["work"],
            "combinations_searched": raw.stats["combinations_searched"],
            "combinations_skipped": raw.stats["combinations_skipped"],
            "paths": "all candidate combinations" if over_combinations else "the plan's",
            "max_points": max_points,
            "time_limit": deadline.seconds,
        },
    )


def chosen_point(scenario: Scenario, planned: Plan, deadline: Deadline) -> Plan:
    """``planned`` moved to the point of its paths' front that the scenario's request asks
    for (objective, priority or weights), as a validated plan; only that point's plan is
    built. The plan's ``planner.choice`` records the choice, ``solver.pareto_optimal`` is
    "true" when the front was exact."""
    request = scenario.request
    raw = _search_front(scenario, planned, deadline, DEFAULT_MAX_POINTS, False, True)
    if not raw.points:
        raise NoSolutionError("no coordination of the robots' paths exists")
    arrivals = [dict(zip(scenario.names, q.arrivals, strict=True)) for q in raw.points]
    k = choose_index(arrivals, scenario.names, request.objective, request.priority, request.weight_map)
    chosen = _point_plan(scenario, raw, k, planned)
    note = {
        "objective": request.objective,
        "priority": list(request.priority),
        "weights": request.weight_map,
        "point": k,
        "front_points": len(raw.points),
        "front_exact": raw.exact,
    }
    solver = {**planned.solver, "pareto_optimal": "true" if raw.exact else "unknown", "point": k}
    return dataclasses.replace(
        chosen,
        solver=solver,
        planner={**planned.planner, "choice": note},
        objective=planned.objective,
        lower_bound=planned.lower_bound,
    )


@dataclasses.dataclass(frozen=True)
class _RawPoint:
    arrivals: list[int]
    choice: list[int]  #: candidate index per robot
    schedules: list[list[int]]  #: path indices per step, per robot
    orders: list  #: (cell, first robot index, second robot index)

    def named(self, names: list[str]) -> list:
        return [(c, names[a], names[b]) for c, a, b in self.orders]


@dataclasses.dataclass(frozen=True)
class _RawFront:
    candidates: dict  #: robot name -> {candidate index: path}
    points: list[_RawPoint]
    exact: bool
    stats: dict


def _search_front(scenario, planned: Plan, deadline: Deadline, max_points, over_combinations, backing_up) -> _RawFront:
    """The core's front of ``planned``'s paths (or of all combinations), the plan's own
    coordination added when the front is approximate and nothing found dominates it."""
    if max_points < 1:
        raise InvalidInputError(f"max_points must be at least 1 (got {max_points})")
    _check_same_robots(scenario, planned)
    names = scenario.names
    seed = None
    if over_combinations:
        found = candidate_paths(scenario, deadline=deadline).paths
        candidates = {n: dict(enumerate(found[n])) for n in names}
        fixed = [r.path_index is not None and r.path_index < len(found[r.name]) for r in planned.robots]
        if all(fixed) and all(found[r.name][r.path_index] == r.path for r in planned.robots):
            seed = [r.path_index for r in planned.robots]
    else:
        candidates = {r.name: {_index(r): r.route} for r in planned.robots}
    search = deadline.keeping(VALIDATION_SHARE * deadline.left()) if deadline.limited else deadline
    # the core returns the points found so far, flagged cancelled, on an interrupt
    raw = interruptible(
        lambda: core_pareto_front(
            tuple(scenario.world.dims),
            [list(candidates[n].values()) for n in names],
            model=scenario.fleet.collision,
            envelope=scenario.fleet.core_envelope(scenario.world.cell_size),
            backing_up=backing_up,
            max_points=max_points,
            stop=search.stop,
            over_combinations=over_combinations,
            seed_choice=seed,
        ),
        search.stop,
        "paretoswarm-front",
    )
    points = [
        _RawPoint(
            p["arrivals"],
            [list(candidates[n])[c] for n, c in zip(names, p["choice"], strict=True)],
            p["schedules"],
            [(tuple(c), a, b) for c, a, b in p["orders"]],
        )
        for p in raw["points"]
    ]
    if not raw["exact"] and (backing_up or not any(r.backs for r in planned.robots)):
        points = _with_own_point(points, planned)
    stats = {k: raw[k] for k in ("work", "combinations_searched", "combinations_skipped", "approximations")}
    return _RawFront(candidates, points, raw["exact"], stats)


def _index(robot) -> int:
    """The candidate index of a robot's path (0 for a route derived from its schedule)."""
    return robot.path_index if robot.path_index is not None else 0


def _check_same_robots(scenario: Scenario, planned: Plan) -> None:
    if [r.name for r in planned.robots] != scenario.names:
        raise InvalidInputError("the plan's robots are not the scenario's, in its order")
    if planned.collision != scenario.fleet.collision:
        raise InvalidInputError(
            f"the plan keeps the {planned.collision} model, the scenario asks for {scenario.fleet.collision}"
        )


def _with_own_point(found_points: list, planned: Plan) -> list:
    """An approximate front may miss the plan's own coordination: it is a point too,
    unless a point found weakly dominates it (then the points it dominates go)."""
    mine = [r.arrival for r in planned.robots]
    if any(all(x <= y for x, y in zip(q.arrivals, mine, strict=True)) for q in found_points):
        return found_points
    kept = [q for q in found_points if not all(x <= y for x, y in zip(mine, q.arrivals, strict=True))]
    schedules = [r.indices for r in planned.robots]
    kept.append(_RawPoint(mine, [_index(r) for r in planned.robots], schedules, _orders(planned)))
    kept.sort(key=lambda q: (sum(q.arrivals), q.arrivals))
    return kept


def _point_plan(scenario: Scenario, raw: _RawFront, k: int, planned: Plan) -> Plan:
    """The validated plan of the front's point ``k``."""
    q = raw.points[k]
    paths = {n: raw.candidates[n][c] for n, c in zip(scenario.names, q.choice, strict=True)}
    solver = {"name": "pareto", "point": k, "exact_front": raw.exact}
    return _coordination_plan(scenario, paths, q.choice, q.schedules, q.arrivals, solver, planned)


def _coordination_plan(scenario: Scenario, paths: dict, choice, schedules, arrivals, solver, planned: Plan) -> Plan:
    """A complete, validated plan from path indices per step; fixed-path plans keep their
    candidate paths, a plan of routes stays without (its schedules say it all)."""
    robots = []
    fixed = all(r.path is not None for r in planned.robots)
    for r, c, indices, arrival in zip(scenario.robots, choice, schedules, arrivals, strict=True):
        path = paths[r.name]
        robots.append((r, path if fixed else None, c if fixed else None, [path[i] for i in indices], arrival))
    plan = plan_document(
        scenario,
        robots,
        makespan=max(arrivals, default=0),
        sum_of_costs=sum(arrivals),
        lower_bound=max((len(p) - 1 for p in paths.values()), default=0),
        solver=solver,
        planner=dict(planned.planner),
        bounds=(planned.lower_bound_sum, planned.lower_bound_makespan),
    )
    require_valid(plan, scenario, "a point of the front")
    return plan


def _orders(plan: Plan) -> list[tuple[tuple[int, int, int], int, int]]:
    """Which robot (by position) was first at each cell two robots' paths share."""
    first_visit = []
    for r in plan.robots:
        seen: dict = {}
        for t, c in enumerate(r.schedule):
            seen.setdefault(tuple(c), t)
        first_visit.append(seen)
    out = []
    for a, b in itertools.combinations(range(len(plan.robots)), 2):
        for cell in sorted(set(first_visit[a]) & set(first_visit[b])):
            first, second = (a, b) if first_visit[a][cell] <= first_visit[b][cell] else (b, a)
            out.append((cell, first, second))
    return sorted(out)


def choose_point(
    front: Front,
    objective: str = "makespan",
    priority: list[str] | tuple[str, ...] | None = None,
    weights: dict[str, float] | None = None,
) -> FrontPoint:
    """The point of ``front`` best for the choice (see `choose_index`)."""
    k = choose_index([p.arrivals for p in front.points], front.robots, objective, priority, weights)
    return front.points[k]


def choose_index(
    arrivals: list[dict[str, int]],
    robots: list[str],
    objective: str = "makespan",
    priority: list[str] | tuple[str, ...] | None = None,
    weights: dict[str, float] | None = None,
) -> int:
    """The point of ``front`` that is best for the choice; ties go to the smaller sum of
    arrivals, then the smaller makespan, then the earlier point.

    - ``weights`` (robot name → weight ≥ 0, missing robots weigh 0): the smallest weighted
      sum of arrivals; it overrides ``objective`` and ``priority``.
    - ``priority`` (robot names, most important first): the point best for the first robot,
      among those the best for the second, and so on (lexicographic in that order); it
      overrides ``objective``.
    - ``objective``: ``makespan`` (the smallest last arrival), ``sum`` or ``sum_of_costs``
      (the smallest sum of arrivals) or ``lexicographic`` (in the front's robot order).

    Raises `InvalidInputError` for an unknown objective or robot name, a negative weight,
    or an empty front. The caller records the choice in the plan (the point's index)."""
    if not arrivals:
        raise InvalidInputError("the front has no point to choose from")
    known = set(robots)
    for name in list(priority or []) + list(weights or {}):
        if name not in known:
            raise InvalidInputError(f"unknown robot {name!r} (robots: {', '.join(robots)})")
    if weights:
        if any(w < 0 for w in weights.values()):
            raise InvalidInputError("weights must not be negative")

        def key(a: dict):
            return (sum(weights.get(n, 0.0) * t for n, t in a.items()),)

    elif priority:

        def key(a: dict):
            return tuple(a[n] for n in priority)

    elif objective == "makespan":

        def key(a: dict):
            return (max(a.values(), default=0),)

    elif objective in ("sum", "sum_of_costs"):

        def key(a: dict):
            return (sum(a.values()),)

    elif objective == "lexicographic":

        def key(a: dict):
            return tuple(a[n] for n in robots)

    else:
        raise InvalidInputError(f"unknown objective {objective!r} (expected {', '.join(OBJECTIVES)})")
    return min(
        range(len(arrivals)),
        key=lambda k: (*key(arrivals[k]), sum(arrivals[k].values()), max(arrivals[k].values(), default=0), k),
    )


def pareto_optimal_retime(scenario: Scenario, plan: Plan, deadline: Deadline | None = None) -> Plan:
    """``plan`` retimed, on its own paths, to a coordination of minimal sum of arrivals
    among those with makespan ≤ ``plan.makespan``, under the scenario's fleet. Nothing
    dominates that coordination among the coordinations of these paths (one that did would
    have makespan ≤ M and a smaller sum), whatever M is; when M is the minimal makespan of
    these paths (the ``exact`` solver), it is moreover a point of minimal makespan.

    The returned plan's ``solver`` dict holds ``pareto_optimal``: "true" when the search was
    exact, backing up included, or when every robot arrives after its path length (nothing
    can be earlier); "unknown" otherwise (the joint space was too large for the exact search
    with backing up, or the deadline came first; the plan is kept as it is when the search
    found nothing better). Also ``retimed_sum_of_costs_from`` (the input's sum). Raises
    `InvalidInputError` for a plan whose paths or model do not fit the scenario. The
    returned plan passed the validator."""
    _check_same_robots(scenario, plan)
    deadline = deadline or Deadline(scenario.request.time_limit)
    paths = [r.route for r in plan.robots]
    raw = min_sum_at_makespan(
        tuple(scenario.world.dims),
        paths,
        plan.makespan,
        model=scenario.fleet.collision,
        envelope=scenario.fleet.core_envelope(scenario.world.cell_size),
        backing_up=True,
        stop=deadline.stop,
    )
    point = raw["point"]
    lower = [len(p) - 1 for p in paths]
    solver = dict(plan.solver)
    solver["retimed_sum_of_costs_from"] = plan.sum_of_costs
    if point is None or (not raw["proven"] and sum(point["arrivals"]) >= plan.sum_of_costs):
        solver["pareto_optimal"] = "true" if [r.arrival for r in plan.robots] == lower else "unknown"
        return dataclasses.replace(plan, solver=solver)
    solver["pareto_optimal"] = "true" if raw["proven"] or point["arrivals"] == lower else "unknown"
    choice = [_index(r) for r in plan.robots]
    routes = {r.name: r.route for r in plan.robots}
    retimed = _coordination_plan(scenario, routes, choice, point["schedules"], point["arrivals"], solver, plan)
    return dataclasses.replace(
        retimed,
        map=plan.map,
        objective=plan.objective,
        lower_bound=plan.lower_bound,
        planner=plan.planner,
        request=plan.request,
    )
