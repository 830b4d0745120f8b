"""The plan: what the planner returns and every export reads (format ``paretoswarm.plan/3``;
``paretoswarm.plan/1`` and ``/2`` files are still read).

The truth of a plan is its ``schedule``: per robot one grid cell (of the map file) per time
step t = 0..makespan. Fixed-path plans also carry the chosen candidate ``path`` and its
``path_index``; plans of planners that search the whole grid have neither. Times are in
steps, cells in grid indices.

On disk the map is named relative to the plan's folder (so a plan and its map move
together) with the SHA-256 of the map file, which ``validate`` checks; reading a plan
resolves the map against the plan's folder, never the current directory.

Version 2 adds to version 1: optional ``path``/``path_index``, ``lower_bound_sum`` and
``lower_bound_makespan`` (sum and maximum of single-robot shortest distances), ``map_sha256``,
``planner`` (what was asked and what ran) and ``interrupted`` (the search was stopped by
the user and this is the best plan found until then).

Version 3 adds the ``fleet`` (`paretoswarm.fleet`: collision model, body, margin and its
sources, dynamics) and the ``request`` (`paretoswarm.request`: planner, options, objective,
seed, time limit) the plan was made for; every later command reads them from here. Its
``collision`` and ``envelope`` are the fleet's, no longer fields of their own. A version 1
or 2 plan gets the fleet its fields describe (its ``envelope`` is the body grown by
``solver.margin``: a per-robot margin of half that) and no request.

A version 3 plan of a drone fleet may carry its ``flight``: the refined, certified smooth
trajectories (a ``paretoswarm.flight/1`` document, `paretoswarm.refine`, docs/flight.md)
that every later command flies instead of the synchronized steps; kept here as read, and
read field by field by `paretoswarm.refine.flight_of`.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import stat
from dataclasses import dataclass, field, fields
from pathlib import Path

from .errors import FormatError
from .fleet import Body, Fleet, Margin, cell_fleet, fleet_from_json
from .limits import MAX_JSON_DEPTH, MAX_PLAN_BYTES, MAX_PLAN_CELLS, MAX_ROBOTS, MAX_STEPS

PLAN_FORMAT = "paretoswarm.plan/3"
READABLE_FORMATS = ("paretoswarm.plan/1", "paretoswarm.plan/2", PLAN_FORMAT)
#: Formats that record the map's digest whenever they name a map.
DIGEST_FORMATS = ("paretoswarm.plan/2", PLAN_FORMAT)
COLLISION_MODELS = ("cell", "strict", "envelope")
OBJECTIVES = ("makespan", "sum_of_costs")

Cell = tuple[int, int, int]
#: Cell coordinates of a plan are 32-bit integers (no map is anywhere near as large).
_CELL_RANGE = 1 << 31


class InvalidPlanError(FormatError):
    """A plan file that parses but does not describe a plan (bad or missing field)."""


@dataclass(frozen=True)
class RobotPlan:
    name: str
    start: Cell
    goal: Cell
    #: the chosen candidate path of a fixed-path plan, else None
    path: list[Cell] | None
    #: its index among the robot's candidate paths, else None
    path_index: int | None
    schedule: list[Cell]
    arrival: int

    @property
    def route(self) -> list[Cell]:
        """The cells the robot passes in order: its fixed path, or (a plan that searched the
        whole grid) its schedule without its waits — every plan has paths."""
        if self.path is not None:
            return self.path
        route = [self.schedule[0]]
        for c in self.schedule[1:]:
            if c != route[-1]:
                route.append(c)
        return route

    @property
    def indices(self) -> list[int]:
        """The schedule as indices along `route` (a wait repeats an index, a step back
        along a fixed path lowers it)."""
        route, out, k = self.route, [], 0
        for c in self.schedule:
            if c != route[k]:
                if k + 1 < len(route) and route[k + 1] == c:
                    k += 1
                elif k > 0 and route[k - 1] == c:
                    k -= 1
                else:
                    raise ValueError(f"robot {self.name!r} leaves its route at {c}")
            out.append(k)
        return out

    @property
    def waits(self) -> int:
        """Steps before arrival in which the robot stays where it is."""
        before = self.schedule[: self.arrival]
        return sum(1 for a, b in zip(before, self.schedule[1 : self.arrival + 1], strict=True) if a == b)

    @property
    def backs(self) -> int | None:
        """Steps in which the robot backs up along its path (None without a path)."""
        if self.path is None:
            return None
        index = {c: i for i, c in enumerate(self.path)}
        return sum(1 for a, b in zip(self.schedule, self.schedule[1:], strict=False) if index[b] < index[a])

    @property
    def length(self) -> int:
        """Steps of its path, or (without one) moves of its schedule."""
        if self.path is not None:
            return len(self.path) - 1
        return sum(1 for a, b in zip(self.schedule, self.schedule[1:], strict=False) if a != b)


@dataclass(frozen=True)
class Plan:
    """A coordinated plan. ``lower_bound`` is the seed's: the max over robots of their chosen
    path's length; ``lower_bound_sum`` / ``lower_bound_makespan`` are the sum and the max of
    the robots' shortest distances. ``solver`` holds the statistics of the search."""

    map: str | None
    cell_size: tuple[float, float, float]
    origin: tuple[float, float, float]
    #: the fleet model (a collision model's name is read as that model's default fleet)
    fleet: Fleet
    makespan: int
    sum_of_costs: int
    lower_bound: int
    robots: list[RobotPlan]
    solver: dict = field(default_factory=dict)
    objective: str = "makespan"
    lower_bound_sum: int | None = None
    lower_bound_makespan: int | None = None
    #: SHA-256 (hex) of the map file the plan was made on
    map_sha256: str | None = None
    #: what was asked (``asked``) and what ran (``ran``), e.g. solver names
    planner: dict = field(default_factory=dict)
    #: True when the user stopped the search: this is the best plan found until then
    interrupted: bool = False
    #: what was asked (`paretoswarm.request.Request`), None for plans of format 1 and 2
    request: object = None
    #: the refined flight (a ``paretoswarm.flight/1`` document), or None
    flight: dict | None = None

    def __post_init__(self) -> None:
        if isinstance(self.fleet, str):
            object.__setattr__(self, "fleet", cell_fleet(self.fleet, self.cell_size))

    @property
    def collision(self) -> str:
        """The collision model the plan keeps (the fleet's)."""
        return self.fleet.collision

    @property
    def envelope(self) -> tuple[float, float] | None:
        """(radius_xy, radius_z), metres, of the body grown by the margin under the envelope
        model, else None."""
        return self.fleet.envelope

    @property
    def margin(self) -> float:
        return self.fleet.margin.total

    def robot(self, name: str) -> RobotPlan:
        for r in self.robots:
            if r.name == name:
                return r
        raise KeyError(name)

    def to_json(self, folder: str | Path | None = None, robots: bool = True) -> dict:
        """The JSON document; with ``folder`` (where it will be written) the map is named
        relative to it and its digest is added; without ``robots``, all but the robots."""
        # Field by field, not dataclasses.asdict: that deep-copies every cell of every robot.
        data = {"format": PLAN_FORMAT}
        for f in fields(self):
            if f.name not in ("robots", "fleet", "request", "flight"):
                value = getattr(self, f.name)
                data[f.name] = dict(value) if isinstance(value, dict) else value
        data["fleet"] = self.fleet.to_json()
        if self.request is not None:
            data["request"] = self.request.to_json()
        for key in ("lower_bound_sum", "lower_bound_makespan", "map_sha256"):
            if data[key] is None:
                del data[key]
        if folder is not None and self.map is not None:
            data["map"] = _relative(self.map, folder)
            if self.map_sha256 is None and Path(self.map).is_file():
                data["map_sha256"] = map_digest(self.map)
        if robots:
            data["robots"] = [_robot_json(r) for r in self.robots]
        if self.flight is not None:
            data["flight"] = self.flight
        return data

    def dumps(self, folder: str | Path | None = None) -> str:
        """The plan as JSON text: one robot per line, so big plans stay compact. The robots'
        lines are the standard library's compact text, their cells encoded by msgspec (a
        plan of 10,000 robots x 485 steps: 0.6 s instead of 2.1 s, see `_robot_line`)."""
        data = self.to_json(folder, robots=False)
        flight = data.pop("flight", None)
        head = json.dumps(data, indent=1, allow_nan=False)
        lines = ",\n".join("  " + _robot_line(r) for r in self.robots)
        tail = "" if flight is None else ',\n "flight": ' + json.dumps(flight, separators=(",", ":"), allow_nan=False)
        return head[:-2] + ',\n "robots": [\n' + lines + "\n ]" + tail + "\n}\n"

    def save(self, path: str | Path) -> Path:
        """Write the plan atomically (the old file survives any failure)."""
        from .output import atomic_write

        path = Path(path)
        return atomic_write(path, self.dumps(path.parent))

    @staticmethod
    def from_json(data, source: str = "<plan>", folder: str | Path | None = None, header_only: bool = False) -> Plan:
        """The plan of a parsed JSON document; a relative map is resolved against ``folder``
        (the plan file's folder). Raises `FormatError` naming the first bad field.

        A plan without robots, or a plan/2 or /3 that names a map but whose ``map_sha256``
        was deleted, is refused: every command would fly, export or check nothing, or a map
        never checked to be the plan's (``header_only``: the fields but the robots, which the
        file validator reads itself and reports on)."""
        found = data.get("format") if isinstance(data, dict) else None
        if found not in READABLE_FORMATS:
            raise FormatError(
                source, None, f"not a paretoswarm plan: format field is {str(found)[:40]!r}, expected {PLAN_FORMAT}"
            )
        plan = _Reader(source).plan(data, folder)
        if not header_only:
            refuse_unusable(plan, len(plan.robots), found, source)
        return plan

    @staticmethod
    def loads(text: str | bytes, source: str = "<plan>", folder: str | Path | None = None) -> Plan:
        return read_document(text, source, lambda data: Plan.from_json(data, source, folder), InvalidPlanError)

    @staticmethod
    def load(path: str | Path) -> Plan:
        """Read a plan file (at most `MAX_PLAN_BYTES`, UTF-8 JSON)."""
        path = Path(path)
        return Plan.loads(read_plan_bytes(path), str(path), path.parent)


def refuse_unusable(plan: Plan, robots: int, found: str, source: str) -> None:
    """Raise `InvalidPlanError` for a plan (of format ``found``, with ``robots`` robots)
    that no command uses: one without robots, or a plan/2 or /3 that names a map but whose
    ``map_sha256`` was deleted."""
    if not robots:
        raise InvalidPlanError(source, None, "the plan has no robots: there is nothing to fly or check")
    if plan.map is not None and plan.map_sha256 is None and found in DIGEST_FORMATS:
        raise InvalidPlanError(
            source,
            None,
            f"map_sha256 is missing: a {found} plan that names a map records its SHA-256 "
            "(this one was edited, or not written by paretoswarm)",
        )


def _all_cells(value: list) -> bool:
    """Whether every item is a list of 3 ints (not bools) within the cell range: the check
    of `_Reader.cell` made by C loops (a plan of 2,000 robots holds a million cells, and a
    call and a label for each took seconds)."""
    import itertools

    if set(map(type, value)) != {list} or set(map(len, value)) != {3}:
        return False
    flat = list(itertools.chain.from_iterable(value))
    return set(map(type, flat)) == {int} and min(flat) >= -_CELL_RANGE and max(flat) < _CELL_RANGE


def read_document(text: str | bytes, source: str, read, error: type[FormatError] = FormatError):
    """``read(data)`` of the parsed JSON ``text``. NaN or Infinity is refused after ``read``
    ran, so that a field it checks is the one named; one it never looked at (e.g. a plan's
    ``solver``) still fails, with ``error``."""
    from .jsonfast import collector_paused

    constants: list[str] = []
    with collector_paused():  # a million cells are a million lists: no cycle among them
        data = parse_json(text, source, constants)
        result = read(data)
    if constants:
        raise error(source, None, f"the file holds {constants[0]}, which is not a number JSON allows")
    return result


def resolve_map(map_name: str | None, folder: str | Path | None) -> str | None:
    """A map named in a file, relative to that file's ``folder`` (never the current
    directory), as an absolute path; an absolute name, or no folder, is kept."""
    if map_name is None or folder is None or Path(map_name).is_absolute():
        return map_name
    return str((Path(folder) / map_name).resolve())


def read_plan_bytes(path: Path, what: str = "plan") -> bytes:
    """The bytes of a plan file (or another JSON file of at most `MAX_PLAN_BYTES`, named
    ``what`` in the messages), refusing non-regular and oversized files before reading."""
    limit = f"the {what} is larger than the limit of {MAX_PLAN_BYTES >> 20} MB"
    try:
        with open(path, "rb") as f:
            info = os.fstat(f.fileno())
            if not stat.S_ISREG(info.st_mode):
                raise FormatError(path, None, f"cannot read the {what}: not a regular file")
            if info.st_size > MAX_PLAN_BYTES:
                raise FormatError(path, None, limit)
            head = f.read(1 << 20)
            if len(head) == 1 << 20 and not head.strip():
                raise FormatError(path, None, f"not a {what}: its first MB is blank (it is a JSON object)")
            data = head + f.read(MAX_PLAN_BYTES + 1 - len(head))
    except IsADirectoryError:
        raise FormatError(path, None, f"cannot read the {what}: it is a folder") from None
    except OSError as e:
        raise FormatError(path, None, f"cannot read the {what} ({e.strerror or e})") from None
    if len(data) > MAX_PLAN_BYTES:
        raise FormatError(path, None, limit)
    return data


def parse_json(text: str | bytes, source: str = "<plan>", constants: list[str] | None = None):
    """Strict JSON: UTF-8 only, nesting at most `MAX_JSON_DEPTH`. NaN and Infinity (not
    JSON, but Python writes them) are refused, or, with ``constants``, read as floats and
    listed there, so that the reader can name the field that holds one."""

    def constant(name: str) -> float:
        if constants is None:
            raise ValueError(f"{name} is not a number JSON allows")
        constants.append(name)
        return float(name)

    if isinstance(text, bytes):
        from .jsonfast import NOT_READ, loads_exact

        data = loads_exact(text)  # the same document in half the time, or NOT_READ
        if data is not NOT_READ:
            return _checked_depth(data, source)
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError as e:
            raise FormatError(source, None, f"not a UTF-8 text file ({e.reason} at byte {e.start})") from None
    try:
        data = json.loads(text, parse_constant=constant)
    except json.JSONDecodeError as e:
        raise FormatError(source, e.lineno, f"not valid JSON: {e.msg}") from None
    except ValueError as e:  # NaN, Infinity, or an integer too long to convert
        raise FormatError(source, None, f"not valid JSON: {e}") from None
    except RecursionError:
        raise FormatError(source, None, f"JSON nested more than {MAX_JSON_DEPTH} levels deep") from None
    return _checked_depth(data, source)


def _checked_depth(data, source: str):
    depth = _max_depth(data)
    if depth > MAX_JSON_DEPTH:
        raise FormatError(source, None, f"JSON nested {depth} levels deep, more than the limit of {MAX_JSON_DEPTH}")
    return data


def _max_depth(data) -> int:
    """Deepest nesting of the parsed document (iterative: no recursion). A plan's ``robots``
    are left to the field-by-field reader, which takes nothing but names, cells and
    integers from them, so half a million cells cost no walk here."""
    deepest = 0
    stack = [(data, 1, True)]
    while stack:
        value, depth, top = stack.pop()
        if isinstance(value, dict):
            items = [v for k, v in value.items() if not (top and k == "robots")]
        elif isinstance(value, list):
            items = value
        else:
            continue
        deepest = max(deepest, depth)
        if deepest > MAX_JSON_DEPTH:
            return deepest
        stack.extend((item, depth + 1, False) for item in items if isinstance(item, (list, dict)))
    return deepest


def map_digest(path: str | Path) -> str:
    """SHA-256 (hex) of a map file, read in blocks."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        if not stat.S_ISREG(os.fstat(f.fileno()).st_mode):
            raise FormatError(path, None, "cannot read the map: not a regular file")
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _relative(map_path: str, folder: str | Path) -> str:
    """``map_path`` relative to ``folder`` when they share a folder below the file system's
    root (a project folder moved as a whole keeps working), else absolute."""
    target, base = Path(map_path).resolve(), Path(folder).resolve()
    try:
        common = Path(os.path.commonpath([target, base]))
    except ValueError:  # different drives (Windows)
        return str(target)
    if common == Path(common.anchor):
        return str(target)
    return Path(os.path.relpath(target, base)).as_posix()


def _robot_line(r: RobotPlan) -> str:
    """``json.dumps(_robot_json(r), separators=(",", ":"), allow_nan=False)``, the same
    text, made faster: the name and the numbers by the standard library (its escapes, its
    refusal of NaN), the cells by msgspec, which writes nested lists and tuples of integers
    exactly as the standard library writes them compactly, in C and without a list per cell
    first."""
    parts = ['{"name":', json.dumps(r.name), ',"start":', _cell_text(r.start), ',"goal":', _cell_text(r.goal)]
    if r.path is not None:
        parts += [',"path":', _cells_text(r.path), ',"path_index":', json.dumps(r.path_index, allow_nan=False)]
    parts += [',"schedule":', _cells_text(r.schedule), ',"arrival":', json.dumps(r.arrival, allow_nan=False), "}"]
    return "".join(parts)


#: The bytes of msgspec's text of nested lists of integers (no float, boolean or null).
_INTEGER_LISTS = b"0123456789-,[]"


def _fast_text(value, prefix: bytes) -> str | None:
    """msgspec's JSON text of ``value`` when it is nested lists (or tuples) of integers
    starting with ``prefix``, else None (the bytes tell: any other value writes a letter,
    a dot or a quote)."""
    import msgspec

    try:
        text = msgspec.json.encode(value)
    except (TypeError, OverflowError):  # numpy integers, objects
        return None
    if not text.startswith(prefix) or text.translate(None, _INTEGER_LISTS):
        return None
    return text.decode()


def _cell_text(cell) -> str:
    """``json.dumps(list(cell))``, compact."""
    text = _fast_text(cell, b"[") if isinstance(cell, list | tuple) else None
    return (
        text
        if text is not None and not text.startswith("[[")
        else json.dumps(list(cell), separators=(",", ":"), allow_nan=False)
    )


def _cells_text(cells) -> str:
    """``json.dumps([list(c) for c in cells])``, compact."""
    text = _fast_text(cells, b"[[") if isinstance(cells, list | tuple) else None
    if text is not None or (isinstance(cells, list | tuple) and not cells):
        return text or "[]"
    return json.dumps([list(c) for c in cells], separators=(",", ":"), allow_nan=False)


def _robot_json(r: RobotPlan) -> dict:
    data = {"name": r.name, "start": list(r.start), "goal": list(r.goal)}
    if r.path is not None:
        data["path"] = [list(c) for c in r.path]
        data["path_index"] = r.path_index
    data["schedule"] = [list(c) for c in r.schedule]
    data["arrival"] = r.arrival
    return data


class _Reader:
    """Field-by-field reading of a plan document with one clear message per bad field."""

    error: type[FormatError] = InvalidPlanError

    def __init__(self, source: str):
        self.source = source

    def fail(self, problem: str):
        raise self.error(self.source, None, problem)

    def get(self, data: dict, key: str, where: str = ""):
        if key not in data:
            self.fail(f"{where}missing field {key!r}")
        return data[key]

    def integer(self, value, what: str, low: int = 0) -> int:
        if type(value) is not int:
            self.fail(f"{what} must be an integer, got {_shown(value)}")
        if value < low:
            self.fail(f"{what} must be at least {low}, got {value}")
        if value >= 1 << 62:
            self.fail(f"{what} {value:.3g} is beyond any plan")
        return value

    def number(self, value, what: str, positive: bool = False) -> float:
        if type(value) not in (int, float) or not math.isfinite(value):
            self.fail(f"{what} must be a finite number, got {_shown(value)}")
        if positive and value <= 0:
            self.fail(f"{what} must be positive, got {value}")
        return float(value)

    def numbers(self, value, n: int, what: str, positive: bool = False) -> tuple:
        if not isinstance(value, list) or len(value) != n:
            self.fail(f"{what} must be a list of {n} numbers, got {_shown(value)}")
        return tuple(self.number(v, f"{what}[{k}]", positive) for k, v in enumerate(value))

    def cell(self, value, what: str) -> Cell:
        # Unpacked, not a generator over the values: plans hold hundreds of thousands of cells.
        if type(value) is list and len(value) == 3:
            x, y, z = value
            if type(x) is int and type(y) is int and type(z) is int:
                if not (
                    -_CELL_RANGE <= x < _CELL_RANGE
                    and -_CELL_RANGE <= y < _CELL_RANGE
                    and -_CELL_RANGE <= z < _CELL_RANGE
                ):
                    self.fail(f"{what} {_shown(value)} is beyond any map (coordinates are 32-bit integers)")
                return (x, y, z)
        self.fail(f"{what} must be a cell [x, y, z] of 3 integers, got {_shown(value)}")

    def cells(self, value, what: str) -> list[Cell]:
        if not isinstance(value, list) or not value:
            self.fail(f"{what} must be a non-empty list of cells, got {_shown(value)}")
        if len(value) > MAX_STEPS:
            self.fail(f"{what} has {len(value)} cells, more than the limit of {MAX_STEPS}")
        if _all_cells(value):
            return list(map(tuple, value))
        for k, c in enumerate(value):  # the first bad cell, named
            self.cell(c, f"{what}[{k}]")
        raise AssertionError("unreachable: _all_cells and cell disagree")  # pragma: no cover

    def choice(self, value, allowed: tuple, what: str) -> str:
        if value not in allowed:
            self.fail(f"unknown {what} {_shown(value)} (expected one of {', '.join(allowed)})")
        return value

    def robot(self, r, k: int) -> RobotPlan:
        if not isinstance(r, dict):
            self.fail(f"robots[{k}] must be an object, got {_shown(r)}")
        name = self.get(r, "name", f"robots[{k}]: ")
        from .names import name_problem, terminal_text

        problem = name_problem(name)  # the one rule of names.py, the scenario reader's too
        if problem is not None:
            shown = f'"{terminal_text(name, 40)}"' if isinstance(name, str) else _shown(name)
            self.fail(f"robots[{k}].name {shown} {problem}")
        who = f"robot {name[:60]!r}"
        path = r.get("path")
        index = r.get("path_index")
        if (path is None) != (index is None):
            self.fail(f"{who}: path and path_index come together")
        return RobotPlan(
            name,
            self.cell(self.get(r, "start", f"{who}: "), f"{who}: start"),
            self.cell(self.get(r, "goal", f"{who}: "), f"{who}: goal"),
            None if path is None else self.cells(path, f"{who}: path"),
            None if index is None else self.integer(index, f"{who}: path_index"),
            self.cells(self.get(r, "schedule", f"{who}: "), f"{who}: schedule"),
            self.integer(self.get(r, "arrival", f"{who}: "), f"{who}: arrival"),
        )

    def plan(self, data: dict, folder) -> Plan:
        robots_data = self.get(data, "robots")
        if not isinstance(robots_data, list):
            self.fail(f"robots must be a list, got {_shown(robots_data)}")
        if len(robots_data) > MAX_ROBOTS:
            self.fail(f"the plan has {len(robots_data)} robots, more than the limit of {MAX_ROBOTS}")
        total = sum(
            len(r["schedule"]) for r in robots_data if isinstance(r, dict) and isinstance(r.get("schedule"), list)
        )
        if total > MAX_PLAN_CELLS:
            self.fail(f"the schedules hold {total:,} cells, more than the limit of {MAX_PLAN_CELLS:,}")
        robots = [self.robot(r, k) for k, r in enumerate(robots_data)]
        names = [r.name for r in robots]
        if len(set(names)) != len(names):
            twice = next(n for n in names if names.count(n) > 1)
            self.fail(f"the robot name {twice[:60]!r} is used twice")
        cell_size = self.numbers(self.get(data, "cell_size"), 3, "cell_size", positive=True)
        fleet = self.fleet(data, cell_size)
        request = self.request(data)
        map_name = data.get("map")
        if map_name is not None and not isinstance(map_name, str):
            self.fail(f"map must be a file name, got {_shown(map_name)}")
        map_name = resolve_map(map_name, folder)
        digest = data.get("map_sha256")
        if digest is not None and (not isinstance(digest, str) or len(digest) != 64):
            self.fail(f"map_sha256 must be 64 hex digits, got {_shown(digest)}")
        solver, planner = data.get("solver", {}), data.get("planner", {})
        if not isinstance(solver, dict) or not isinstance(planner, dict):
            self.fail("solver and planner must be objects")
        optional = {k: data.get(k) for k in ("lower_bound_sum", "lower_bound_makespan")}
        interrupted = data.get("interrupted", False)
        if not isinstance(interrupted, bool):
            self.fail(f"interrupted must be true or false, got {_shown(interrupted)}")
        flight = data.get("flight")
        if flight is not None and not isinstance(flight, dict):
            self.fail(f"flight must be an object, got {_shown(flight)}")
        makespan = self.integer(self.get(data, "makespan"), "makespan")
        self.same_horizon(robots, makespan)
        return Plan(
            map_name,
            cell_size,
            self.numbers(self.get(data, "origin"), 3, "origin"),
            fleet,
            makespan,
            self.integer(self.get(data, "sum_of_costs"), "sum_of_costs"),
            self.integer(self.get(data, "lower_bound"), "lower_bound"),
            robots,
            solver,
            self.choice(data.get("objective", "makespan"), OBJECTIVES, "objective"),
            *(None if v is None else self.integer(v, k) for k, v in optional.items()),
            digest,
            planner,
            interrupted,
            request,
            flight,
        )

    def same_horizon(self, robots: list[RobotPlan], makespan: int) -> None:
        """Every schedule has makespan + 1 steps (the validator's rule, checked here too: a
        flight, a check or an export of schedules of different lengths has no meaning)."""
        for r in robots:
            steps = len(r.schedule)
            if steps != makespan + 1:
                self.fail(f"robot {r.name[:60]!r}: schedule has {steps} steps, expected makespan + 1 = {makespan + 1}")

    def fleet(self, data: dict, cell_size) -> Fleet:
        """The plan's fleet; a plan of format 1 or 2 gets the one its fields describe."""
        if data.get("format") == PLAN_FORMAT:
            return fleet_from_json(self.get(data, "fleet"), self.fail)
        collision = self.choice(data.get("collision", "cell"), COLLISION_MODELS, "collision model")
        envelope = data.get("envelope")
        if collision != "envelope":
            return cell_fleet(collision, cell_size, why="read from a plan of an earlier format")
        if envelope is None:
            self.fail("an envelope plan needs its envelope [radius_xy, radius_z]")
        rxy, rz = self.numbers(envelope, 2, "envelope", positive=True)
        solver = data.get("solver") if isinstance(data.get("solver"), dict) else {}
        margin = solver.get("margin", 0.0)
        if type(margin) not in (int, float) or not (0 <= margin < min(rxy, rz)):
            margin = 0.0
        # Earlier plans grew the envelope by their margin once; the fleet grows the body by
        # twice its per-robot margin, so half of it keeps the plan's own envelope.
        body = Body("custom", rxy - margin, rz - margin)
        why = "read from a plan of an earlier format"
        return Fleet("envelope", body, Margin(given=float(margin) / 2), drones=True, why=why)

    def request(self, data: dict):
        """The plan's request (None for a plan of format 1 or 2)."""
        if data.get("format") != PLAN_FORMAT or "request" not in data:
            return None
        from .request import request_from_json

        return request_from_json(data["request"], self.fail)


def _shown(value) -> str:
    text = json.dumps(value) if not isinstance(value, float) else repr(value)
    return text if len(text) <= 40 else text[:37] + "..."
