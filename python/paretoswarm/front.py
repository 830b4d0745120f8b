"""Pareto fronts on disk (format ``paretoswarm.front/1``): the points, each with the
validated plan that reaches it and its passing orders, read back field by field with one
clear line per bad field. Computing a front is `paretoswarm.planning.pareto`'s.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from .errors import FormatError
from .plan import (
    COLLISION_MODELS,
    PLAN_FORMAT,
    READABLE_FORMATS,
    Plan,
    _Reader,
    _relative,
    _shown,
    map_digest,
    read_document,
    read_plan_bytes,
    resolve_map,
)

FRONT_FORMAT = "paretoswarm.front/1"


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
