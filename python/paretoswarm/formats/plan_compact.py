"""A plan file read into compact arrays, one robot at a time: what ``validate`` and the
size check of ``view`` read, so that a plan of the largest size allowed (`MAX_PLAN_CELLS`
cells) costs the file's text and 12 bytes per cell, not the 180 bytes per cell of Python
lists of lists (a 190 MB plan: 3.7 GB that way, under 0.7 GB this way).

The top-level object is walked key by key; every value but ``robots`` is parsed as it is
(JSON, strict: UTF-8, no NaN, nesting bounded); each robot is parsed alone, checked, and its
schedule kept as an (steps, 3) ``int32`` array before the next one is read. Limits are
checked as the robots come (`MAX_ROBOTS`, `MAX_STEPS`, `MAX_PLAN_CELLS`), before more memory
is spent. The fields other than the robots are read by `paretoswarm.plan`'s own reader, so
that both readings agree; a robot's fields are read by the same rules (names by
`paretoswarm.names`).
"""

from __future__ import annotations

import itertools
import json
import os
import re
import stat
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import FormatError
from ..jsonfast import collector_paused, loads_exact
from ..limits import MAX_JSON_DEPTH, MAX_PLAN_BYTES, MAX_PLAN_CELLS, MAX_ROBOTS, MAX_STEPS
from ..names import name_problem, terminal_text
from ..plan import PLAN_FORMAT, READABLE_FORMATS, InvalidPlanError, Plan, refuse_unusable
from ._text import read_at_most

#: Cell coordinates are 32-bit integers (the plan reader's rule).
_CELL_RANGE = 1 << 31
_SPACE = re.compile(r"[ \t\n\r]*")


@dataclass(frozen=True)
class CompactRobot:
    """One robot of a plan; cells are (n, 3) ``int32`` arrays of grid indices."""

    name: str
    start: tuple[int, int, int]
    goal: tuple[int, int, int]
    path: np.ndarray | None
    path_index: int | None
    schedule: np.ndarray
    arrival: int


@dataclass(frozen=True)
class CompactPlan:
    """A plan read by `read_compact_plan`: its format string, every field but the robots (a
    `Plan` whose ``robots`` is empty: ``header``), and the robots."""

    format: str
    header: Plan
    robots: list[CompactRobot]

    @property
    def cells(self) -> int:
        return sum(len(r.schedule) for r in self.robots)


class _Text:
    """The plan's text and a position in it, with messages that name the line."""

    def __init__(self, text: str, source: str):
        self.text, self.source, self.at = text, source, 0
        self.constants: list[str] = []

        def constant(name: str) -> float:
            self.constants.append(name)
            return float(name)

        self.decoder = json.JSONDecoder(parse_constant=constant)

    def line(self, at: int | None = None) -> int:
        return self.text.count("\n", 0, self.at if at is None else at) + 1

    def syntax(self, problem: str, at: int | None = None):
        raise FormatError(self.source, self.line(at), f"not valid JSON: {problem}")

    def skip(self) -> None:
        self.at = _SPACE.match(self.text, self.at).end()

    def expect(self, chars: str) -> str:
        self.skip()
        found = self.text[self.at : self.at + 1]
        if not found or found not in chars:
            self.syntax(f"expected {' or '.join(repr(c) for c in chars)}")
        self.at += 1
        return found

    def peek(self) -> str:
        self.skip()
        return self.text[self.at : self.at + 1]

    def value(self):
        self.skip()
        try:
            value, self.at = self.decoder.raw_decode(self.text, self.at)
        except json.JSONDecodeError as e:
            self.syntax(e.msg, e.pos)
        except ValueError as e:  # an integer too long to convert
            self.syntax(str(e))
        except RecursionError:
            raise FormatError(self.source, self.line(), f"JSON nested more than {MAX_JSON_DEPTH} levels deep") from None
        return value


def _depth(value) -> int:
    """Nesting depth of a parsed value (iterative)."""
    deepest, stack = 0, [(value, 1)]
    while stack:
        item, depth = stack.pop()
        if isinstance(item, dict | list):
            deepest = max(deepest, depth)
            if deepest > MAX_JSON_DEPTH:
                return deepest
            stack.extend((v, depth + 1) for v in (item.values() if isinstance(item, dict) else item))
    return deepest


def stream_plan(text: str, source: str, on_robot: Callable[[int, object], None]) -> dict:
    """Walk a plan's JSON ``text``: the fields other than ``robots`` are returned (``robots``
    is there as the number of robots), and ``on_robot(k, value)`` is called with each robot
    as soon as it is parsed. Raises `FormatError` for invalid JSON (with its line)."""
    reader = _Text(text, source)
    header: dict = {}
    reader.skip()
    if reader.peek() != "{":
        raise FormatError(source, reader.line(), "not a paretoswarm plan: a plan is a JSON object")
    reader.expect("{")
    if reader.peek() != "}":
        while True:
            reader.skip()
            if reader.peek() != '"':
                reader.syntax("expected a field name in double quotes")
            key = reader.value()
            reader.expect(":")
            if key in header:
                raise InvalidPlanError(source, reader.line(), f"the field {terminal_text(key, 40)!r} comes twice")
            if key == "robots":
                header[key] = _robots(reader, on_robot)
            else:
                header[key] = reader.value()
                if _depth(header[key]) + 1 > MAX_JSON_DEPTH:
                    raise FormatError(source, reader.line(), f"JSON nested more than {MAX_JSON_DEPTH} levels deep")
            if reader.expect(",}") == "}":
                break
    else:
        reader.at += 1
    reader.skip()
    if reader.at != len(text):
        reader.syntax("extra data after the plan")
    if reader.constants:
        header["__constants__"] = reader.constants
    return header


def _robots(reader: _Text, on_robot) -> int:
    if reader.peek() != "[":
        return reader.value()  # not a list: the plan reader says so
    reader.at += 1
    if reader.peek() == "]":
        reader.at += 1
        return 0
    k = 0
    while True:
        if k >= MAX_ROBOTS:
            raise InvalidPlanError(
                reader.source, reader.line(), f"the plan has more than the limit of {MAX_ROBOTS} robots"
            )
        on_robot(k, reader.value())
        k += 1
        if reader.expect(",]") == "]":
            return k


class _RobotReader:
    """A robot's fields by the plan reader's rules, cells as compact arrays."""

    def __init__(self, source: str):
        self.source = source
        self.total = 0
        self.names: set[str] = set()

    def fail(self, problem: str):
        raise InvalidPlanError(self.source, None, problem)

    def get(self, r: dict, key: str, where: str):
        if key not in r:
            self.fail(f"{where}missing field {key!r}")
        return r[key]

    def integer(self, value, what: str) -> int:
        if type(value) is not int:
            self.fail(f"{what} must be an integer, got {_shown(value)}")
        if value < 0:
            self.fail(f"{what} must be at least 0, got {value}")
        if value >= 1 << 62:
            self.fail(f"{what} {value:.3g} is beyond any plan")
        return value

    def cell(self, value, what: str) -> tuple[int, int, int]:
        if type(value) is list and len(value) == 3 and all(type(v) is int for v in value):
            if not all(-_CELL_RANGE <= v < _CELL_RANGE for v in value):
                self.fail(f"{what} {_shown(value)} is beyond any map (coordinates are 32-bit integers)")
            return (value[0], value[1], value[2])
        self.fail(f"{what} must be a cell [x, y, z] of 3 integers, got {_shown(value)}")

    def cells(self, value, what: str) -> np.ndarray:
        if not isinstance(value, list) or not value:
            self.fail(f"{what} must be a non-empty list of cells, got {_shown(value)}")
        if len(value) > MAX_STEPS:
            self.fail(f"{what} has {len(value)} cells, more than the limit of {MAX_STEPS}")
        array = _plain_cells(value)
        if array is None:
            for k, c in enumerate(value):  # the first bad cell, by the exact rule
                self.cell(c, f"{what}[{k}]")
            self.fail(f"{what} must be a list of cells [x, y, z] of 3 integers")
        if array.size and (array.min() < -_CELL_RANGE or array.max() >= _CELL_RANGE):
            k = int(np.flatnonzero((array < -_CELL_RANGE).any(axis=1) | (array >= _CELL_RANGE).any(axis=1))[0])
            self.fail(f"{what}[{k}] {_shown(value[k])} is beyond any map (coordinates are 32-bit integers)")
        return array.astype(np.int32)

    def robot(self, k: int, r) -> CompactRobot:
        if not isinstance(r, dict):
            self.fail(f"robots[{k}] must be an object, got {_shown(r)}")
        name = self.get(r, "name", f"robots[{k}]: ")
        problem = name_problem(name)
        if problem is not None:
            shown = f'"{terminal_text(name, 40)}"' if isinstance(name, str) else _shown(name)
            self.fail(f"robots[{k}].name {shown} {problem}")
        if name in self.names:
            self.fail(f"the robot name {terminal_text(name, 60)!r} is used twice")
        self.names.add(name)
        who = f"robot {terminal_text(name, 60)!r}"
        path, index = r.get("path"), r.get("path_index")
        if (path is None) != (index is None):
            self.fail(f"{who}: path and path_index come together")
        schedule = self.get(r, "schedule", f"{who}: ")
        if isinstance(schedule, list):
            self.total += len(schedule)
            if self.total > MAX_PLAN_CELLS:
                self.fail(f"the schedules hold more than the limit of {MAX_PLAN_CELLS:,} cells")
        return CompactRobot(
            name,
            self.cell(self.get(r, "start", f"{who}: "), f"{who}: start"),
            self.cell(self.get(r, "goal", f"{who}: "), f"{who}: goal"),
            None if path is None else self.cells(path, f"{who}: path"),
            None if index is None else self.integer(index, f"{who}: path_index"),
            self.cells(schedule, f"{who}: schedule"),
            self.integer(self.get(r, "arrival", f"{who}: "), f"{who}: arrival"),
        )


#: A plan file up to this size may be parsed whole (`read_compact_plan`'s ``whole``): its
#: Python objects take about 17 bytes of memory per byte of the file, so at most about 550 MB.
WHOLE_BYTES = 32 << 20


#: What a list of cells is, for msgspec's strict check (a boolean or a float is no integer).
_CELLS = list[tuple[int, int, int]]


def _plain_cells(value: list) -> np.ndarray | None:
    """``value`` as an (n, 3) ``int64`` array when every item is a list of 3 integers (not
    booleans, which numpy would take for 0 and 1) within 64 bits, else None. msgspec checks
    the types in C and the array is filled from one flat iterator: a plan of a million cells
    is read in a fraction of a second, where numpy's own discovery of the shape took longer
    than the parser."""
    import msgspec

    try:
        cells = msgspec.convert(value, _CELLS)
        return np.fromiter(itertools.chain.from_iterable(cells), dtype=np.int64, count=3 * len(cells)).reshape(-1, 3)
    except (msgspec.ValidationError, OverflowError):
        return None


def read_compact_plan(path: str | Path, whole: bool = False) -> CompactPlan:
    """The plan file at ``path`` as a `CompactPlan`. Raises `FormatError` for a file that is
    not valid JSON or not readable, `InvalidPlanError` (a `FormatError`) for one that is not
    a plan, naming the first bad field.

    ``whole``: a file of at most `WHOLE_BYTES` is parsed at once (msgspec, `paretoswarm.jsonfast`),
    then its robots are read one by one as in the streaming reading; what the two readings
    accept and refuse is the same but for a field given twice, which the streaming reading
    refuses and a whole one, like every reader of a plan but the validator's, reads as its
    last value. A bigger file, or one the fast parser does not read, is streamed."""
    path = Path(path)
    source = str(path)
    data = _read_plan_bytes(path)
    if whole and len(data) <= WHOLE_BYTES:
        document = loads_exact(data)
        if isinstance(document, dict):
            return compact_plan_of(document, path)
        del document  # NOT_READ, or not an object: the streaming reading names the problem
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise FormatError(source, None, f"not a UTF-8 text file ({e.reason} at byte {e.start})") from None
    del data
    robots: list[CompactRobot] = []
    reader = _RobotReader(source)
    with collector_paused():  # each robot's cells are lists without cycles until they are arrays
        header = stream_plan(text, source, lambda k, r: robots.append(reader.robot(k, r)))
    del text
    return _compact(header, source, path, robots)


def compact_plan_of(document: dict, path: str | Path) -> CompactPlan:
    """The `CompactPlan` of the parsed plan file ``document`` (read from ``path``): its
    robots are read one by one as in the streaming reading, each one's lists dropped once it
    is arrays (the document is changed)."""
    path = Path(path)
    source = str(path)
    robots: list[CompactRobot] = []
    return _compact(_whole_plan(document, source, _RobotReader(source), robots), source, path, robots)


def read_usable_plan(path: str | Path) -> CompactPlan:
    """The plan file at ``path`` for a command that shows or uses it: read whole when it is
    small enough (`read_compact_plan`), and refused as every reader of a plan refuses it."""
    compact = read_compact_plan(path, whole=True)
    refuse_usable(compact, path)
    return compact


def refuse_usable(compact: CompactPlan, path: str | Path) -> None:
    """Refuse ``compact`` as every reader of a plan refuses one (no robots, a deleted digest:
    `paretoswarm.plan.refuse_unusable`; a schedule not of makespan + 1 steps)."""
    refuse_unusable(compact.header, len(compact.robots), compact.format, str(path))
    horizon = compact.header.makespan + 1
    for r in compact.robots:
        if len(r.schedule) != horizon:  # as the plan reader refuses it
            raise InvalidPlanError(
                str(path),
                None,
                f"robot {r.name[:60]!r}: schedule has {len(r.schedule)} steps, expected makespan + 1 = {horizon}",
            )


def _whole_plan(document: dict, source: str, reader: _RobotReader, robots: list[CompactRobot]) -> dict:
    """The header of a parsed plan (its robots appended to ``robots``, each list dropped
    once read)."""
    header = {k: v for k, v in document.items() if k != "robots"}
    if _depth(header) > MAX_JSON_DEPTH:
        raise FormatError(source, None, f"JSON nested more than {MAX_JSON_DEPTH} levels deep")
    if "robots" not in document:
        return header
    listed = document.pop("robots")
    if not isinstance(listed, list):
        header["robots"] = listed
        return header
    with collector_paused():
        for k in range(len(listed)):
            if k >= MAX_ROBOTS:
                raise InvalidPlanError(source, None, f"the plan has more than the limit of {MAX_ROBOTS} robots")
            robots.append(reader.robot(k, listed[k]))
            listed[k] = None  # its cells are arrays now
    header["robots"] = len(listed)
    return header


def _compact(header: dict, source: str, path: Path, robots: list[CompactRobot]) -> CompactPlan:
    """The `CompactPlan` of a walked plan: the header's fields by the plan reader's rules."""
    constants = header.pop("__constants__", [])
    found = header.get("format")
    if found not in READABLE_FORMATS:
        shown = str(found)[:40]
        raise FormatError(source, None, f"not a paretoswarm plan: format field is {shown!r}, expected {PLAN_FORMAT}")
    if "robots" not in header:
        raise InvalidPlanError(source, None, "missing field 'robots'")
    count = header.pop("robots")
    if not isinstance(count, int) or isinstance(count, bool):
        raise InvalidPlanError(source, None, f"robots must be a list, got {_shown(count)}")
    plan = Plan.from_json({**header, "robots": []}, source, path.parent, header_only=True)  # its own checks
    if constants:
        raise InvalidPlanError(source, None, f"the file holds {constants[0]}, which is not a number JSON allows")
    return CompactPlan(str(found), plan, robots)


def _read_plan_bytes(path: Path) -> bytes:
    """The bytes of a plan file, by the plan reader's rules (a regular file of at most
    `MAX_PLAN_BYTES`, not blank in its first MB) with a buffer of the file's size."""
    limit = f"the plan is larger than the limit of {MAX_PLAN_BYTES >> 20} MB"
    try:
        with open(path, "rb") as f:
            info = os.fstat(f.fileno())
            if not stat.S_ISREG(info.st_mode):
                raise FormatError(path, None, "cannot read the plan: not a regular file")
            if info.st_size > MAX_PLAN_BYTES:
                raise FormatError(path, None, limit)
            head = f.read(1 << 20)
            if len(head) == 1 << 20 and not head.strip():
                raise FormatError(path, None, "not a plan: its first MB is blank (it is a JSON object)")
            data = read_at_most(f, info.st_size, MAX_PLAN_BYTES, head)
    except IsADirectoryError:
        raise FormatError(path, None, "cannot read the plan: it is a folder") from None
    except OSError as e:
        raise FormatError(path, None, f"cannot read the plan ({e.strerror or e})") from None
    if len(data) > MAX_PLAN_BYTES:
        raise FormatError(path, None, limit)
    return data


def _shown(value) -> str:
    try:
        text = json.dumps(value) if not isinstance(value, float) else repr(value)
    except (TypeError, ValueError):
        text = repr(value)
    return terminal_text(text if len(text) <= 40 else text[:37] + "...", None)
