"""The request: what a user asked the planner for — the planner and its options, the
objective or the trade-off among robots, the seed and the time limit. Made once where a
command starts (the scenario's ``planner:`` section, then the flags), checked there,
written into the plan file, and read from it by every later command (``pareto`` plans with
the plan's request, ``sweep`` records it). A later step never falls back to defaults.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace

from ._core import planners
from .errors import InvalidInputError
from .limits import MAX_TIME_LIMIT

#: Every planner name, the default first (the core keeps the one list).
SOLVERS = tuple(name for name, _family, _summary in planners())
#: The planners of the seed's method (fixed candidate paths, timing in the coordination space).
COORDINATION_SOLVERS = tuple(name for name, family, _summary in planners() if family == "coordination")
OBJECTIVES = ("makespan", "sum_of_costs", "lexicographic")
HEURISTICS = ("l1", "l2")
#: The largest seed the MAPF planner takes (its random generator is seeded with 64 bits).
MAX_SEED = (1 << 64) - 1


@dataclass(frozen=True)
class Request:
    """What was asked. ``time_limit`` is seconds for the whole command, or None for none
    (``inf`` reads as None); ``priority`` names robots, most important first; ``weights``
    maps robot names to weights of their arrival times."""

    solver: str = "auto"
    paths: int = 4
    penalty: float = 2.0
    heuristic: str = "l1"
    objective: str = "makespan"
    priority: tuple[str, ...] = ()
    weights: tuple[tuple[str, float], ...] = ()
    seed: int = 0
    time_limit: float | None = 60.0
    #: the names of the fields a user set (scenario or flag), in the order they came
    given: tuple[str, ...] = field(default=(), compare=False)

    def __post_init__(self) -> None:
        _check(self)

    def with_options(self, **options) -> Request:
        """A copy with the options that are not None; each one is remembered as given."""
        chosen = {k: v for k, v in options.items() if v is not None}
        unknown = set(chosen) - {f.name for f in fields(self)}
        if unknown:
            raise InvalidInputError(f"unknown request option {sorted(unknown)[0]!r}")
        if "objective" in chosen:
            chosen["objective"] = objective_name(chosen["objective"])
        if "priority" in chosen:
            chosen["priority"] = tuple(chosen["priority"])
        if "weights" in chosen:
            weights = chosen["weights"]
            chosen["weights"] = tuple(weights.items() if isinstance(weights, dict) else weights)
        if "time_limit" in chosen and chosen["time_limit"] == math.inf:
            chosen["time_limit"] = None
        given = tuple(dict.fromkeys(self.given + tuple(chosen)))
        return replace(self, **chosen, given=given)

    @property
    def weight_map(self) -> dict[str, float]:
        return dict(self.weights)

    @property
    def chooses_a_point(self) -> bool:
        """True when a Pareto point other than the default one was asked for."""
        return self.objective != "makespan" or bool(self.priority) or bool(self.weights)

    def to_json(self) -> dict:
        return {
            "solver": self.solver,
            "paths": self.paths,
            "penalty": self.penalty,
            "heuristic": self.heuristic,
            "objective": self.objective,
            "priority": list(self.priority),
            "weights": dict(self.weights),
            "seed": self.seed,
            "time_limit": self.time_limit,
            "given": list(self.given),
        }


def objective_name(name: str) -> str:
    """``sum`` is accepted for ``sum_of_costs``."""
    return "sum_of_costs" if name == "sum" else name


def _check(r: Request) -> None:
    if r.solver not in SOLVERS:
        raise InvalidInputError(f"unknown solver {r.solver!r} (expected one of {', '.join(SOLVERS)})")
    if r.objective not in OBJECTIVES:
        raise InvalidInputError(f"unknown objective {r.objective!r} (expected makespan, sum or lexicographic)")
    if r.heuristic not in HEURISTICS:
        raise InvalidInputError(f"unknown heuristic {r.heuristic!r} (expected l1 or l2)")
    if type(r.paths) is not int or not 1 <= r.paths <= 64:
        raise InvalidInputError(f"paths per robot must be an integer from 1 to 64, got {r.paths!r}")
    if type(r.penalty) not in (int, float) or not (math.isfinite(r.penalty) and r.penalty >= 0):
        raise InvalidInputError(f"the reuse penalty must be a finite number >= 0, got {r.penalty!r}")
    if type(r.seed) is not int or not 0 <= r.seed <= MAX_SEED:
        raise InvalidInputError(f"the seed must be an integer from 0 to 2^64 - 1, got {r.seed!r}"[:160])
    limit = r.time_limit
    if limit is not None and (type(limit) not in (int, float) or not 0 < limit <= MAX_TIME_LIMIT):
        raise InvalidInputError(
            f"the time limit must be a number of seconds above 0 and at most {MAX_TIME_LIMIT:g}, or inf, got {limit}"
        )
    for name in r.priority:
        if not isinstance(name, str) or not name:
            raise InvalidInputError(f"priority names robots, got {name!r}"[:120])
    if len(set(r.priority)) != len(r.priority):
        raise InvalidInputError("priority names a robot twice")
    for name, weight in r.weights:
        if not isinstance(name, str) or type(weight) not in (int, float) or not (math.isfinite(weight) and weight >= 0):
            raise InvalidInputError(f"weights are robot names with finite weights >= 0, got {name!r}={weight!r}"[:160])


def request_from_json(data, fail) -> Request:
    """The request of a plan file's ``request`` object (``fail(problem)`` raises)."""
    if not isinstance(data, dict):
        fail("request must be an object")
    known = {f.name for f in fields(Request)}
    extra = sorted(set(data) - known)
    if extra:
        fail(f"request has an unknown field {extra[0]!r}"[:120])
    values = dict(data)
    try:
        if "priority" in values:
            values["priority"] = tuple(values["priority"]) if isinstance(values["priority"], list) else None
        if "weights" in values:
            w = values["weights"]
            values["weights"] = tuple(w.items()) if isinstance(w, dict) else None
        if "given" in values:
            values["given"] = tuple(values["given"]) if isinstance(values["given"], list) else None
        return Request(**values)
    except (InvalidInputError, TypeError) as e:
        fail(f"request: {e}"[:200])


def check_robot_names(request: Request, names) -> None:
    """Refuse a priority or weights that name a robot the fleet does not have."""
    known = set(names)
    for name in list(request.priority) + [n for n, _ in request.weights]:
        if name not in known:
            shown = ", ".join(list(names)[:8]) + (", ..." if len(known) > 8 else "")
            raise InvalidInputError(f"unknown robot {name!r} (robots: {shown})"[:200])
