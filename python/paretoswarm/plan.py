"""The plan: what the planner returns and every export reads (format ``paretoswarm.plan/1``).

A plan holds, per robot, the chosen path (grid cells of the map file) and its schedule:
one cell per time step t = 0..makespan. Times are in steps; cells in grid indices.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

from .errors import FormatError

PLAN_FORMAT = "paretoswarm.plan/1"

Cell = tuple[int, int, int]


@dataclass(frozen=True)
class RobotPlan:
    name: str
    start: Cell
    goal: Cell
    path: list[Cell]
    path_index: int
    schedule: list[Cell]
    arrival: int

    @property
    def waits(self) -> int:
        """Steps before arrival in which the robot stays where it is."""
        before = self.schedule[: self.arrival]
        return sum(1 for a, b in zip(before, self.schedule[1 : self.arrival + 1], strict=True) if a == b)

    @property
    def backs(self) -> int:
        """Steps in which the robot backs up along its path."""
        index = {c: i for i, c in enumerate(self.path)}
        return sum(1 for a, b in zip(self.schedule, self.schedule[1:], strict=False) if index[b] < index[a])


@dataclass(frozen=True)
class Plan:
    """A coordinated plan. ``lower_bound`` is max over robots of their chosen path's
    length; ``solver`` holds the statistics of the search."""

    map: str | None
    cell_size: tuple[float, float, float]
    origin: tuple[float, float, float]
    collision: str
    makespan: int
    sum_of_costs: int
    lower_bound: int
    robots: list[RobotPlan]
    solver: dict = field(default_factory=dict)
    objective: str = "makespan"
    #: (radius_xy, radius_z) in metres when ``collision`` is ``envelope``
    envelope: tuple[float, float] | None = None

    def robot(self, name: str) -> RobotPlan:
        for r in self.robots:
            if r.name == name:
                return r
        raise KeyError(name)

    def to_json(self) -> dict:
        data = {"format": PLAN_FORMAT, **asdict(self)}
        if self.envelope is None:
            del data["envelope"]
        data["robots"] = [
            {
                **asdict(r),
                "start": list(r.start),
                "goal": list(r.goal),
                "path": [list(c) for c in r.path],
                "schedule": [list(c) for c in r.schedule],
            }
            for r in self.robots
        ]
        return data

    def save(self, path: str | Path) -> None:
        Path(path).write_text(json.dumps(self.to_json(), indent=1) + "\n", encoding="utf-8")

    @staticmethod
    def from_json(data: dict, source: str = "<plan>") -> Plan:
        found = data.get("format") if isinstance(data, dict) else None
        if found != PLAN_FORMAT:
            raise FormatError(source, None, f"not a {PLAN_FORMAT} file (format field is {found!r})")
        try:
            robots = [
                RobotPlan(
                    r["name"],
                    tuple(r["start"]),
                    tuple(r["goal"]),
                    [tuple(c) for c in r["path"]],
                    int(r["path_index"]),
                    [tuple(c) for c in r["schedule"]],
                    int(r["arrival"]),
                )
                for r in data["robots"]
            ]
            return Plan(
                data.get("map"),
                tuple(data["cell_size"]),
                tuple(data["origin"]),
                data.get("collision", "cell"),
                int(data["makespan"]),
                int(data["sum_of_costs"]),
                int(data["lower_bound"]),
                robots,
                dict(data.get("solver", {})),
                data.get("objective", "makespan"),
                tuple(map(float, data["envelope"])) if data.get("envelope") is not None else None,
            )
        except (KeyError, TypeError, ValueError) as e:
            raise FormatError(source, None, f"malformed plan: missing or bad field {e}") from None

    @staticmethod
    def load(path: str | Path) -> Plan:
        try:
            data = json.loads(Path(path).read_text(encoding="utf-8"))
        except OSError as e:
            raise FormatError(path, None, f"cannot read the plan ({e.strerror})") from None
        except json.JSONDecodeError as e:
            raise FormatError(path, e.lineno, f"not valid JSON: {e.msg}") from None
        return Plan.from_json(data, str(path))
