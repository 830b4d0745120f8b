"""Pareto fronts of arrival vectors (format ``paretoswarm.front/1``), choosing a point of
a front, and retiming a plan to a Pareto-optimal coordination of its paths.

Each robot's cost is its arrival time; a coordination dominates another when no robot
arrives later and one arrives earlier (Ghrist, O'Kane & LaValle, IJRR 2005). The front is
the set of arrival vectors nothing dominates, each with one complete plan reaching it and
its passing orders (which robot was first at each shared cell). The core computes it
(``paretoswarm_core::pareto``); every point's plan passes the independent validator before
it is returned or written.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from . import errors
from .errors import FormatError
from .execution.safety import Envelope, intrusions
from .execution.trajectory import time_parametrize
from .plan import (
    COLLISION_MODELS,
    PLAN_FORMAT,
    READABLE_FORMATS,
    Plan,
    RobotPlan,
    _Reader,
    _relative,
    _shown,
    map_digest,
    read_document,
    read_plan_bytes,
    resolve_map,
)
from .scenario import Scenario
from .validate import validate_plan

FRONT_FORMAT = "paretoswarm.front/1"
OBJECTIVES = ("makespan", "sum", "sum_of_costs", "lexicographic")
DEFAULT_MAX_POINTS = 1000
#: share of a front's time limit the planner may use to choose the paths
PLAN_SHARE = 0.3
#: share of a front's time limit kept for building and validating the points' plans
VALIDATION_SHARE = 0.15


@dataclass(frozen=True)
class FrontPoint:
    """One point: arrivals per robot name, the validated plan reaching them, and the
    passing orders as (cell, first robot, second robot)."""

    index: int
    arrivals: dict[str, int]
    plan: Plan
    orders: list[tuple[tuple[int, int, int], str, str]]

    @property
    def makespan(self) -> int:
        return max(self.arrivals.values(), default=0)

    @property
    def sum_of_costs(self) -> int:
        return sum(self.arrivals.values())

    def to_json(self, folder: str | Path | None = None, digest: str | None = None) -> dict:
        """The point; with ``folder`` its plan names the map relative to it, with ``digest``
        (the map's, computed once for the whole front)."""
        plan = self.plan.to_json()
        if folder is not None and self.plan.map is not None:
            plan["map"] = _relative(self.plan.map, folder)
            if digest is not None and "map_sha256" not in plan:
                plan["map_sha256"] = digest
        return {
            "index": self.index,
            "arrivals": self.arrivals,
            "makespan": self.makespan,
            "sum_of_costs": self.sum_of_costs,
            "orders": [{"cell": list(c), "first": a, "second": b} for c, a, b in self.orders],
            "plan": plan,
        }


@dataclass(frozen=True)
class Front:
    """A front: points sorted by sum of arrivals, none dominating another. ``exact`` is
    False when points may be missing; ``approximations`` then says why (``max_points``,
    ``time_limit``, ``cancelled``, ``node_limit``, ``backing_up_not_searched``)."""

    robots: list[str]
    collision: str
    points: list[FrontPoint]
    exact: bool
    approximations: list[str]
    over_combinations: bool
    backing_up: bool
    map: str | None = None
    stats: dict = field(default_factory=dict)

    def to_json(self, folder: str | Path | None = None) -> dict:
        """The JSON document; with ``folder`` (where it will be written) the maps are named
        relative to it and the plans carry the map's digest, so that a front moved together
        with its map still finds it, and a changed map is noticed."""
        digest = map_digest(self.map) if folder is not None and self.map and Path(self.map).is_file() else None
        return {
            "format": FRONT_FORMAT,
            "map": _relative(self.map, folder) if folder is not None and self.map else self.map,
            "robots": self.robots,
            "collision": self.collision,
            "exact": self.exact,
            "approximations": self.approximations,
            "over_combinations": self.over_combinations,
            "backing_up": self.backing_up,
            "stats": self.stats,
            "points": [p.to_json(folder, digest) for p in self.points],
        }

    def save(self, path: str | Path) -> Path:
        """Write the front as JSON atomically (a temporary file in the same folder, then a
        rename), so a reader never sees half a file."""
        from .output import atomic_write

        return atomic_write(path, json.dumps(self.to_json(Path(path).parent), indent=1) + "\n")

    @staticmethod
    def from_json(data, source: str = "<front>", folder: str | Path | None = None) -> Front:
        """The front of a parsed JSON document; relative maps (the front's and its plans')
        are resolved against ``folder``, the front file's folder. Raises `FormatError`
        naming the first bad field."""
        found = data.get("format") if isinstance(data, dict) else None
        if found != FRONT_FORMAT:
            raise InvalidFrontError(
                source, None, f"not a paretoswarm front: format field is {str(found)[:40]!r}, expected {FRONT_FORMAT}"
            )
        return _FrontReader(source).front(data, folder)

    @staticmethod
    def loads(text: str | bytes, source: str = "<front>", folder: str | Path | None = None) -> Front:
        return read_document(text, source, lambda data: Front.from_json(data, source, folder), InvalidFrontError)

    @staticmethod
    def load(path: str | Path) -> Front:
        """Read a front file (UTF-8 JSON, at most `MAX_PLAN_BYTES` like a plan)."""
        path = Path(path)
        return Front.loads(read_plan_bytes(path, "front"), str(path), path.parent)

    def grid_disagreement(self) -> str | None:
        """Why the points' plans do not share one world (the front's map, one cell size,
        one origin), or None when they do."""
        if not self.points:
            return None
        first = self.points[0]
        for p in self.points:
            if p.plan.map != self.map:
                return f"point {p.index}'s plan is on map {p.plan.map}, the front's is {self.map}"
            for what in ("cell_size", "origin"):
                if getattr(p.plan, what) != getattr(first.plan, what):
                    return (
                        f"point {p.index}'s plan has {what} {list(getattr(p.plan, what))}, "
                        f"point {first.index}'s {list(getattr(first.plan, what))}"
                    )
        return None


class InvalidFrontError(FormatError):
    """A front file that parses but does not describe a front (bad or missing field)."""


def load_plan_or_front(path: str | Path) -> Plan | Front:
    """The plan or the front in a JSON file, told apart by its ``format`` field."""
    path = Path(path)
    source = str(path)

    def read(data):
        found = data.get("format") if isinstance(data, dict) else None
        if found == FRONT_FORMAT:
            return Front.from_json(data, source, path.parent)
        if found in READABLE_FORMATS:
            return Plan.from_json(data, source, path.parent)
        raise FormatError(
            source,
            None,
            f"neither a plan nor a front: format field is {str(found)[:40]!r}, "
            f"expected {PLAN_FORMAT} or {FRONT_FORMAT}",
        )

    return read_document(read_plan_bytes(path, "plan or front"), source, read)


class _FrontReader(_Reader):
    """Field-by-field reading of a front document; each point's plan goes through the plan
    reader, its problems named with the point."""

    error = InvalidFrontError

    def flag(self, data: dict, key: str) -> bool:
        value = self.get(data, key)
        if not isinstance(value, bool):
            self.fail(f"{key} must be true or false, got {_shown(value)}")
        return value

    def names(self, value) -> list[str]:
        if not isinstance(value, list) or not value or not all(isinstance(n, str) and n for n in value):
            self.fail(f"robots must be a non-empty list of names, got {_shown(value)}")
        if len(set(value)) != len(value):
            self.fail(f"the robot name {next(n for n in value if value.count(n) > 1)[:60]!r} is used twice")
        return value

    def plan(self, data, k: int, folder) -> Plan:
        try:
            return Plan.from_json(data, self.source, folder)
        except FormatError as e:
            self.fail(f"points[{k}].plan: {e.problem}")

    def orders(self, value, robots: list[str], where: str) -> list:
        if not isinstance(value, list):
            self.fail(f"{where}.orders must be a list, got {_shown(value)}")
        out = []
        for j, o in enumerate(value):
            if not isinstance(o, dict):
                self.fail(f"{where}.orders[{j}] must be an object, got {_shown(o)}")
            cell = self.cell(self.get(o, "cell", f"{where}.orders[{j}]: "), f"{where}.orders[{j}].cell")
            first, second = (self.get(o, key, f"{where}.orders[{j}]: ") for key in ("first", "second"))
            if first not in robots or second not in robots:
                self.fail(f"{where}.orders[{j}] names a robot that is not the front's: {_shown([first, second])}")
            out.append((cell, first, second))
        return out

    def point(self, p, k: int, robots: list[str], folder) -> FrontPoint:
        where = f"points[{k}]"
        if not isinstance(p, dict):
            self.fail(f"{where} must be an object, got {_shown(p)}")
        if self.integer(self.get(p, "index", f"{where}: "), f"{where}.index") != k:
            self.fail(f"{where}.index must be {k} (points are numbered in order), got {p['index']}")
        arrivals = self.get(p, "arrivals", f"{where}: ")
        if not isinstance(arrivals, dict) or list(arrivals) != robots:
            self.fail(f"{where}.arrivals must name each of the front's robots, in its order, got {_shown(arrivals)}")
        arrivals = {n: self.integer(a, f"{where}.arrivals[{n[:60]!r}]") for n, a in arrivals.items()}
        plan = self.plan(self.get(p, "plan", f"{where}: "), k, folder)
        if [r.name for r in plan.robots] != robots:
            self.fail(f"{where}.plan's robots are not the front's robots, in their order")
        if any(r.arrival != arrivals[r.name] for r in plan.robots):
            self.fail(f"{where}.plan's arrivals are not the point's")
        point = FrontPoint(k, arrivals, plan, self.orders(self.get(p, "orders", f"{where}: "), robots, where))
        for key, value in (("makespan", point.makespan), ("sum_of_costs", point.sum_of_costs)):
            if p.get(key, value) != value:
                self.fail(f"{where}.{key} is {_shown(p[key])}, but its arrivals give {value}")
        return point

    def front(self, data: dict, folder) -> Front:
        robots = self.names(self.get(data, "robots"))
        map_name = data.get("map")
        if map_name is not None and not isinstance(map_name, str):
            self.fail(f"map must be a file name, got {_shown(map_name)}")
        approximations = self.get(data, "approximations")
        if not isinstance(approximations, list) or not all(isinstance(a, str) for a in approximations):
            self.fail(f"approximations must be a list of reasons, got {_shown(approximations)}")
        stats = data.get("stats", {})
        if not isinstance(stats, dict):
            self.fail(f"stats must be an object, got {_shown(stats)}")
        points = self.get(data, "points")
        if not isinstance(points, list):
            self.fail(f"points must be a list, got {_shown(points)}")
        front = Front(
            robots=robots,
            collision=self.choice(self.get(data, "collision"), COLLISION_MODELS, "collision model"),
            points=[self.point(p, k, robots, folder) for k, p in enumerate(points)],
            exact=self.flag(data, "exact"),
            approximations=approximations,
            over_combinations=self.flag(data, "over_combinations"),
            backing_up=self.flag(data, "backing_up"),
            map=resolve_map(map_name, folder),
            stats=stats,
        )
        problem = front.grid_disagreement()
        if problem:
            self.fail(f"the points do not share one grid: {problem}")
        return front


def _collision(scenario: Scenario, strict: bool | None):
    """(model name, envelope radii or None, core envelope argument or None)."""
    model = "strict" if strict else scenario.collision.model
    if model != "envelope":
        return model, None, None
    c = scenario.collision
    radii = (c.radius_xy, c.radius_z)
    return model, radii, (tuple(scenario.world.cell_size), (c.radius_xy, c.radius_xy, c.radius_z))


def _plan_of(scenario, paths, choice, schedules, arrivals, model, radii, solver: dict) -> Plan:
    """A complete plan from path indices per step, checked by the independent validator
    (and, under the envelope model, by the envelope check)."""
    robots = []
    for r, c, indices, arrival in zip(scenario.robots, choice, schedules, arrivals, strict=True):
        path = paths[r.name][c]
        robots.append(RobotPlan(r.name, r.start, r.goal, path, c, [path[i] for i in indices], arrival))
    source = scenario.world.source
    plan = Plan(
        map=str(Path(source).resolve()) if source else None,
        cell_size=scenario.world.cell_size,
        origin=scenario.world.origin,
        collision=model,
        makespan=max(arrivals, default=0),
        sum_of_costs=sum(arrivals),
        lower_bound=max((len(r.path) - 1 for r in robots), default=0),
        robots=robots,
        solver=solver,
        envelope=radii,
    )
    problems = validate_plan(plan, scenario.world.blocked)
    if radii is not None and not problems:
        problems = [
            f"{c.a} and {c.b} come inside the envelope at t = {c.time:.2f} s"
            for c in intrusions(time_parametrize(plan), Envelope(*radii))
        ]
    if problems:
        raise RuntimeError(f"internal error: a point of the front is not a valid plan: {problems[0]}")
    return plan


def pareto_front(
    scenario: Scenario,
    *,
    time_limit: float | None = None,
    max_points: int = DEFAULT_MAX_POINTS,
    over_combinations: bool = False,
    backing_up: bool = True,
    paths: int | None = None,
    strict: bool | None = None,
) -> Front:
    """The Pareto front of arrival vectors of ``scenario``.

    The planner runs first (with at most ``PLAN_SHARE`` of the time limit). Without
    ``over_combinations`` the robots keep to the paths it chose; with it, the front of the
    union over every combination of ``paths`` candidate paths per robot (default: the
    scenario's), the planner's combination searched first. An approximate front includes
    the plan's own coordination when nothing found weakly dominates it. ``backing_up`` lets robots back up
    along their paths, as the planners do. ``time_limit`` (seconds) covers the whole call;
    at it, or at ``max_points``, the front is the points found so far and says it is
    approximate. Raises `InvalidInputError` for bad arguments, `NoSolutionError` when no
    coordination exists."""
    from . import _core
    from .api import candidate_paths
    from .api import plan as make_plan

    if max_points < 1:
        raise errors.InvalidInputError(f"max_points must be at least 1 (got {max_points})")
    if time_limit is not None and time_limit <= 0:
        raise errors.InvalidInputError(f"the time limit must be positive (got {time_limit})")
    started = time.perf_counter()
    names = scenario.names
    model, radii, envelope = _collision(scenario, strict)
    # The chosen paths are the planner's: its plan is one coordination of them, and over
    # combinations its paths are searched first. The planner gets at most PLAN_SHARE of
    # the time limit (its proof of minimality may not converge), the front the rest.
    budget = None if time_limit is None else PLAN_SHARE * time_limit
    planned = make_plan(scenario, paths=paths, strict=strict, time_limit=budget)
    plan_s = time.perf_counter() - started
    seed = None
    if over_combinations:
        found = candidate_paths(scenario, paths=paths).paths
        candidates = {n: dict(enumerate(found[n])) for n in names}
        on_candidates = [r.path_index is not None and r.path_index < len(found[r.name]) for r in planned.robots]
        if all(on_candidates) and all(found[r.name][r.path_index] == r.path for r in planned.robots):
            seed = [r.path_index for r in planned.robots]
    elif all(r.path is not None for r in planned.robots):
        candidates = {r.name: {r.path_index: r.path} for r in planned.robots}
    else:
        # The MAPF planner plans no fixed paths: the robots keep to their shortest ones.
        found = candidate_paths(scenario, paths=1).paths
        candidates = {n: {0: found[n][0]} for n in names}
    # Keep VALIDATION_SHARE of the limit for turning the points into validated plans.
    spent = time.perf_counter() - started
    left = None if time_limit is None else max(1e-3, (1 - VALIDATION_SHARE) * time_limit - spent)
    raw = _interruptible(
        _core.pareto_front,
        left,
        tuple(scenario.world.dims),
        [list(candidates[n].values()) for n in names],
        model=model,
        envelope=envelope,
        backing_up=backing_up,
        max_points=max_points,
        over_combinations=over_combinations,
        seed_choice=seed,
    )
    found_points = []
    for p in raw["points"]:
        choice = [list(candidates[n])[c] for n, c in zip(names, p["choice"], strict=True)]
        found_points.append((p["arrivals"], choice, p["schedules"], [(tuple(c), a, b) for c, a, b in p["orders"]]))
    if (
        planned is not None
        and not raw["exact"]
        and (backing_up or planned.robots and not any(r.backs for r in planned.robots))
    ):
        # An approximate front may miss the plan's own coordination: it is a point too.
        mine = [r.arrival for r in planned.robots]
        if not any(all(x <= y for x, y in zip(a, mine, strict=True)) for a, *_ in found_points):
            found_points = [q for q in found_points if not all(x <= y for x, y in zip(mine, q[0], strict=True))]
            schedules = [[r.path.index(c) for c in r.schedule] for r in planned.robots]
            found_points.append((mine, [r.path_index for r in planned.robots], schedules, _orders(planned)))
            found_points.sort(key=lambda q: (sum(q[0]), q[0]))
    points = []
    for i, (arrivals, choice, schedules, orders) in enumerate(found_points):
        solver = {"name": "pareto", "point": i, "exact_front": raw["exact"]}
        plan = _plan_of(scenario, candidates, choice, schedules, arrivals, model, radii, solver)
        named = [(c, names[a], names[b]) for c, a, b in orders]
        points.append(FrontPoint(i, dict(zip(names, arrivals, strict=True)), plan, named))
    if not points and raw["exact"]:
        raise errors.NoSolutionError("no coordination of the robots' paths exists")
    source = scenario.world.source
    return Front(
        robots=names,
        collision=model,
        points=points,
        exact=raw["exact"],
        approximations=list(raw["approximations"]),
        over_combinations=over_combinations,
        backing_up=backing_up,
        map=str(Path(source).resolve()) if source else None,
        stats={
            "time_s": round(time.perf_counter() - started, 6),
            "plan_time_s": round(plan_s, 6),
            "work": raw["work"],
            "combinations_searched": raw["combinations_searched"],
            "combinations_skipped": raw["combinations_skipped"],
            "paths": "all candidate combinations" if over_combinations else "the plan's",
            "max_points": max_points,
            "time_limit": time_limit,
        },
    )


def _interruptible(search, seconds: float | None, *args, **kwargs) -> dict:
    """Run the core's front search in a worker thread with a stop of ``seconds`` (None: no
    limit): an interrupt (Ctrl-C) cancels the stop and the search returns the points found
    so far, flagged ``cancelled``, so an interrupt keeps the best result so far."""
    from . import _core

    stop = _core.Stop(seconds)
    result: dict = {}
    done = threading.Event()  # not Thread.join: an interrupted join can leave it unusable

    def work():
        try:
            result["value"] = search(*args, stop=stop, **kwargs)
        except BaseException as e:  # re-raised in the caller's thread
            result["error"] = e
        finally:
            done.set()

    threading.Thread(target=work, name="paretoswarm-front", daemon=True).start()
    try:
        while not done.wait(0.1):
            pass
    except KeyboardInterrupt:
        stop.cancel()
        done.wait()
    if "error" in result:
        raise result["error"]
    return result["value"]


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
    priority: list[str] | None = None,
    weights: dict[str, float] | None = None,
) -> FrontPoint:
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
    or an empty front. The caller records the choice in the plan (``point.index``)."""
    if not front.points:
        raise errors.InvalidInputError("the front has no point to choose from")
    known = set(front.robots)
    for name in list(priority or []) + list(weights or {}):
        if name not in known:
            raise errors.InvalidInputError(f"unknown robot {name!r} (robots: {', '.join(front.robots)})")
    if weights is not None:
        if any(w < 0 for w in weights.values()):
            raise errors.InvalidInputError("weights must not be negative")

        def key(p: FrontPoint):
            return (sum(weights.get(n, 0.0) * a for n, a in p.arrivals.items()),)

    elif priority:

        def key(p: FrontPoint):
            return tuple(p.arrivals[n] for n in priority)

    elif objective == "makespan":

        def key(p: FrontPoint):
            return (p.makespan,)

    elif objective in ("sum", "sum_of_costs"):

        def key(p: FrontPoint):
            return (p.sum_of_costs,)

    elif objective == "lexicographic":

        def key(p: FrontPoint):
            return tuple(p.arrivals[n] for n in front.robots)

    else:
        raise errors.InvalidInputError(f"unknown objective {objective!r} (expected {', '.join(OBJECTIVES)})")
    return min(front.points, key=lambda p: (*key(p), p.sum_of_costs, p.makespan, p.index))


def pareto_optimal_retime(scenario: Scenario, plan: Plan, time_limit: float | None = None) -> Plan:
    """``plan`` retimed, on its own paths, to a coordination of minimal sum of arrivals
    among those with makespan ≤ ``plan.makespan``. Nothing dominates that coordination
    among the coordinations of these paths (one that did would have makespan ≤ M and a
    smaller sum), whatever M is; when M is the minimal makespan of these paths (the
    ``exact`` solver), it is moreover a point of minimal makespan.

    The returned plan's ``solver`` dict holds ``pareto_optimal``:

    - ``True`` when the search was exact, backing up included (the joint search ran), or
      when every robot arrives after its path length (nothing can be earlier);
    - ``"unknown"`` otherwise: the joint space was too large for the exact search with
      backing up (the plan is then of minimal sum among coordinations without backing up,
      which a backing-up one might dominate), or the time limit came first. The plan is
      kept as it is when the search found nothing better.

    ``False`` is never returned: a plan found dominated is retimed. Also
    ``retimed_sum_of_costs_from`` (the input's sum). Raises `InvalidInputError` for a plan
    whose paths do not fit the scenario. The returned plan passed the validator."""
    from . import _core

    model = plan.collision
    radii = plan.envelope
    envelope = None
    if model == "envelope":
        rxy, rz = radii or (scenario.collision.radius_xy, scenario.collision.radius_z)
        radii = (rxy, rz)
        envelope = (tuple(scenario.world.cell_size), (rxy, rxy, rz))
    by_name = {r.name: r for r in plan.robots}
    if sorted(by_name) != sorted(scenario.names):
        raise errors.InvalidInputError("the plan's robots are not the scenario's")
    paths = [by_name[n].path for n in scenario.names]
    raw = _core.min_sum_at_makespan(
        tuple(scenario.world.dims),
        paths,
        plan.makespan,
        model=model,
        envelope=envelope,
        backing_up=True,
        stop=_core.Stop(time_limit),
    )
    point = raw["point"]
    lower = [len(p) - 1 for p in paths]
    solver = dict(plan.solver)
    solver["retimed_sum_of_costs_from"] = plan.sum_of_costs
    if point is None or (not raw["proven"] and sum(point["arrivals"]) >= plan.sum_of_costs):
        solver["pareto_optimal"] = "true" if [r.arrival for r in plan.robots] == lower else "unknown"
        return dataclasses.replace(plan, solver=solver)
    proven = raw["proven"] or point["arrivals"] == lower
    solver["pareto_optimal"] = "true" if proven else "unknown"
    chosen = {n: (by_name[n].path, by_name[n].path_index) for n in scenario.names}
    retimed = _plan_of(
        scenario,
        {n: {chosen[n][1]: chosen[n][0]} for n in scenario.names},
        [chosen[n][1] for n in scenario.names],
        point["schedules"],
        point["arrivals"],
        model,
        radii,
        solver,
    )
    return dataclasses.replace(retimed, map=plan.map, objective=plan.objective)


def plot_front(front: Front, path: str | Path, highlight: int | None = None) -> Path:
    """Draw ``front`` into an image: for two robots the points in the plane of their
    arrivals (with the staircase of the region they dominate), for more a parallel-
    coordinates plot (one line per point across the robots' arrival axes). ``highlight``
    marks one point (by index)."""
    from .viz.backend import pyplot

    plt = pyplot()
    path = Path(path)
    fig, ax = plt.subplots(figsize=(6.4, 4.8), dpi=100)
    title = f"Pareto front: {len(front.points)} points" + ("" if front.exact else " (approximate)")
    names = front.robots
    if len(names) == 2:
        pts = sorted((p.arrivals[names[0]], p.arrivals[names[1]], p.index) for p in front.points)
        xs, ys = [p[0] for p in pts], [p[1] for p in pts]
        ax.step(xs, ys, where="post", color="0.6", linewidth=1)
        ax.scatter(xs, ys, color="tab:blue", zorder=3)
        for x, y, i in pts:
            ax.annotate(str(i), (x, y), textcoords="offset points", xytext=(4, 4), fontsize=8)
        if highlight is not None:
            h = front.points[highlight]
            ax.scatter([h.arrivals[names[0]]], [h.arrivals[names[1]]], s=120, facecolors="none", edgecolors="red")
        ax.set_xlabel(f"arrival of {names[0]} (steps)")
        ax.set_ylabel(f"arrival of {names[1]} (steps)")
    else:
        axis = list(range(len(names)))
        cmap = plt.get_cmap("viridis")
        sums = [p.sum_of_costs for p in front.points] or [0]
        lo, hi = min(sums), max(sums)
        for p in front.points:
            shade = 0.0 if hi == lo else (p.sum_of_costs - lo) / (hi - lo)
            red = highlight is not None and p.index == highlight
            ax.plot(
                axis,
                [p.arrivals[n] for n in names],
                color="red" if red else cmap(shade),
                alpha=1.0 if red else 0.6,
                linewidth=2.5 if red else 1,
            )
        ax.set_xticks(axis, names)
        ax.set_ylabel("arrival (steps)")
        ax.yaxis.get_major_locator().set_params(integer=True)
        ax.set_xlabel("robot (line colour: sum of arrivals, dark = small)")
        for x in axis:
            ax.axvline(x, color="0.85", linewidth=0.8, zorder=0)
    ax.set_title(title)
    fig.tight_layout()
    from .output import atomic_path

    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp)
    finally:
        plt.close(fig)
    return path
