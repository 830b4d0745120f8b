"""MovingAI's 2D benchmark formats (Sturtevant, "Benchmarks for Grid-Based Pathfinding").

``.map``: a header ``type <name>`` / ``height H`` / ``width W`` / ``map``, then H rows of W
characters; ``.`` ``G`` ``S`` are passable, ``@`` ``O`` ``T`` ``W`` are not, and any other
character is an error. Row y is the y-th line after ``map``, x the column; z = 0. Only
square-grid maps (``type octile``, read 4-connected) are accepted: ``type hex`` and other
geometries are refused, since their cells have other neighbours.

``.scen``: ``version 1`` then one tab-separated row per query: bucket, map, map width, map
height, start x, start y, goal x, goal y, optimal length (8-connected, with diagonal cost
√2: not comparable with our 4-connected lengths). Every row names its map; a row naming
another map file than the one given is refused (the benchmark pairs a .scen with one map, and
a map of the same size but other obstacles would silently give another problem).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import FormatError
from ..limits import MAX_MAP_CELLS, MAX_SCENARIO_BYTES
from ..names import describe_token, terminal_text
from ..output import atomic_write
from ..world import World
from ._text import check_scenario_version, parse_float, parse_int, read_lines, stream_lines

PASSABLE = frozenset(".GS")
IMPASSABLE = frozenset("@OTW")
#: Map types on a square grid (MovingAI uses "octile" for all of them).
SQUARE_TYPES = frozenset(["octile"])


def read_movingai_map(path: str | Path) -> World:
    """Read a MovingAI 2D ``.map``; cells are 1 m with the centre of (0, 0) at the origin."""
    lines = read_lines(path, what="map")
    height, width, first_row = _parse_header(lines, path)
    rows = lines[first_row : first_row + height]
    if len(rows) < height:
        raise FormatError(path, len(lines), f"expected {height} map rows, the file ends after {len(rows)}")
    blocked = np.zeros((width, height, 1), dtype=bool)
    for y, row in enumerate(rows):
        line_no = first_row + y + 1
        row = row.rstrip("\r")
        if len(row) != width:
            raise FormatError(path, line_no, f"map row has {len(row)} characters, expected width {width}")
        for x, ch in enumerate(row):
            if ch in IMPASSABLE:
                blocked[x, y, 0] = True
            elif ch not in PASSABLE:
                raise FormatError(path, line_no, f"unknown terrain at x={x} (expected one of . G S @ O T W)")
    extra = [i for i, line in enumerate(lines[first_row + height :], start=first_row + height + 1) if line.strip()]
    if extra:
        raise FormatError(path, extra[0], f"unexpected text after the {height} map rows")
    return World(blocked, source=str(path), format="movingai")


def _parse_header(lines: list[str], path) -> tuple[int, int, int]:
    expected = ("type", "height", "width", "map")
    values: dict[str, str] = {}
    for index, key in enumerate(expected):
        if index >= len(lines):
            raise FormatError(path, index + 1, f"truncated header: expected a '{key}' line")
        parts = lines[index].split()
        if not parts or parts[0].lower() != key:
            # What the line holds is not shown: the file may be anything (a password file).
            raise FormatError(path, index + 1, f"expected a '{key}' header line, got {describe_token(lines[index])}")
        if key == "type" and len(parts) == 2 and parts[1].lower() not in SQUARE_TYPES:
            raise FormatError(path, 1, "the map type is not a square grid; paretoswarm reads 'type octile' maps")
        if key != "map":
            if len(parts) != 2:
                raise FormatError(path, index + 1, f"'{key}' needs exactly one value")
            values[key] = parts[1]
    height = parse_int(path, 2, values["height"], "height")
    width = parse_int(path, 3, values["width"], "width")
    if height <= 0 or width <= 0:
        raise FormatError(path, 2 if height <= 0 else 3, f"height and width must be positive, got {height}x{width}")
    if height * width > MAX_MAP_CELLS:
        raise FormatError(path, 2, f"a {width}x{height} map has more than the limit of {MAX_MAP_CELLS:,} cells")
    if height > len(lines) - 4:
        raise FormatError(path, len(lines), f"expected {height} map rows, the file ends after {max(0, len(lines) - 4)}")
    return height, width, 4


def write_movingai_map(world: World, path: str | Path) -> None:
    """Write a one-plane world as a MovingAI ``.map`` (``.`` free, ``@`` blocked)."""
    if not world.is_2d:
        raise FormatError(path, None, f"a MovingAI 2D map has one plane; this world has {world.dims[2]}")
    nx, ny, _ = world.dims
    rows = ["".join("@" if world.blocked[x, y, 0] else "." for x in range(nx)) for y in range(ny)]
    text = f"type octile\nheight {ny}\nwidth {nx}\nmap\n" + "\n".join(rows) + "\n"
    atomic_write(path, text)


@dataclass(frozen=True)
class ScenRow:
    """One query of a MovingAI scenario; cells are ``(x, y, z)`` grid indices."""

    line: int
    bucket: int
    map_name: str
    start: tuple[int, int, int]
    goal: tuple[int, int, int]
    optimal: float


def read_movingai_scen(path: str | Path, world: World | None = None, queries: int | None = None) -> list[ScenRow]:
    """Read a MovingAI 2D ``.scen``; with ``world``, check the map size and the cells; with
    ``queries``, stop after that many (the rest of the file is not read)."""
    lines = stream_lines(path, MAX_SCENARIO_BYTES, "scenario")
    check_scenario_version(path, next(lines, (1, None))[1])
    rows = []
    for line_no, raw in lines:
        if queries is not None and len(rows) >= queries:
            break
        if raw.strip():
            rows.append(_scen_row(path, line_no, raw, world))
    lines.close()
    return rows


def _scen_row(path, line_no: int, raw: str, world: World | None) -> ScenRow:
    parts = raw.split("\t") if "\t" in raw else raw.split()
    parts = [p.strip() for p in parts]
    if len(parts) != 9:
        raise FormatError(path, line_no, f"expected 9 tab-separated fields, got {len(parts)}")
    bucket, name = parse_int(path, line_no, parts[0], "bucket"), parts[1]
    width, height, sx, sy, gx, gy = (
        parse_int(path, line_no, v, w)
        for v, w in zip(parts[2:8], ("map width", "map height", "start x", "start y", "goal x", "goal y"), strict=True)
    )
    optimal = parse_float(path, line_no, parts[8], "optimal length")
    if world is not None:
        _check_against_world(path, line_no, world, width, height, (sx, sy), (gx, gy))
        _check_map_name(path, line_no, name, world)
    return ScenRow(line_no, bucket, name, (sx, sy, 0), (gx, gy, 0), optimal)


def _check_map_name(path, line_no, name: str, world: World) -> None:
    """Refuse a query written for another map file (compared by file name)."""
    if world.source is not None and Path(name).name != Path(world.source).name:
        raise FormatError(
            path,
            line_no,
            f"the scenario is for map '{terminal_text(Path(name).name, 60)}', "
            f"not '{terminal_text(Path(world.source).name, 60)}'",
        )


def _check_against_world(path, line_no, world: World, width, height, start, goal) -> None:
    if (width, height) != world.dims[:2]:
        raise FormatError(
            path,
            line_no,
            f"scenario is for a {width}x{height} map, the map is {world.dims[0]}x{world.dims[1]}",
        )
    for what, (x, y) in (("start", start), ("goal", goal)):
        if not world.in_bounds((x, y, 0)):
            raise FormatError(path, line_no, f"{what} ({x}, {y}) is outside the {width}x{height} map")
