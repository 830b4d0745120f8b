"""MovingAI's 3D voxel formats (Brewer & Sturtevant, "Benchmarks for Pathfinding in 3D Voxel
Space", SoCS 2018).

``.3dmap``: ``voxel X Y Z`` then one blocked voxel ``x y z`` per line.
``.3dscen``: ``version 1``, the map's file name, then one query per line:
``sx sy sz gx gy gz cost ratio`` (cost is 26-connected: not comparable with ours). A
``.3dscen`` naming another map file than the one given is refused, as for ``.scen``.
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


def read_3dmap(path: str | Path) -> World:
    """Read a ``.3dmap``; voxels are 1 m with the centre of (0, 0, 0) at the origin."""
    lines = read_lines(path, what="map")
    if not lines:
        raise FormatError(path, None, "the file is empty: expected a 'voxel X Y Z' header")
    header = lines[0].split()
    if len(header) != 4 or header[0].lower() != "voxel":
        raise FormatError(path, 1, f"expected a 'voxel X Y Z' header, got {describe_token(lines[0].strip())}")
    dims = tuple(parse_int(path, 1, v, w) for v, w in zip(header[1:], ("X", "Y", "Z"), strict=True))
    if min(dims) <= 0:
        raise FormatError(path, 1, f"voxel dimensions must be positive, got {dims}")
    if dims[0] * dims[1] * dims[2] > MAX_MAP_CELLS:
        raise FormatError(
            path, 1, f"a {dims[0]}x{dims[1]}x{dims[2]} map has more than the limit of {MAX_MAP_CELLS:,} cells"
        )
    blocked = np.zeros(dims, dtype=bool)
    for line_no, raw in enumerate(lines[1:], start=2):
        parts = raw.split()
        if not parts:
            continue
        if len(parts) != 3:
            raise FormatError(path, line_no, f"expected a voxel 'x y z', got {len(parts)} values")
        cell = tuple(parse_int(path, line_no, v, w) for v, w in zip(parts, "xyz", strict=True))
        if not all(0 <= c < d for c, d in zip(cell, dims, strict=True)):
            raise FormatError(path, line_no, f"voxel {cell} is outside the map {dims}")
        blocked[cell] = True
    return World(blocked, source=str(path), format="3dmap")


def write_3dmap(world: World, path: str | Path) -> None:
    """Write ``world`` as a ``.3dmap`` (blocked voxels in x, y, z order)."""
    nx, ny, nz = world.dims
    cells = np.argwhere(world.blocked)
    body = "".join(f"{x} {y} {z}\n" for x, y, z in cells)
    atomic_write(path, f"voxel {nx} {ny} {nz}\n" + body)


@dataclass(frozen=True)
class Scen3dRow:
    """One query of a 3D scenario."""

    line: int
    start: tuple[int, int, int]
    goal: tuple[int, int, int]
    cost: float


def read_3dscen(
    path: str | Path, world: World | None = None, queries: int | None = None
) -> tuple[str, list[Scen3dRow]]:
    """Read a ``.3dscen``: (map file name, queries); with ``world``, check cells are in
    bounds; with ``queries``, stop after that many (the rest of the file is not read)."""
    lines = stream_lines(path, MAX_SCENARIO_BYTES, "scenario")
    check_scenario_version(path, next(lines, (1, None))[1])
    map_line = next(lines, (2, ""))[1]
    if not map_line.strip():
        raise FormatError(path, 2, "expected the map's file name on line 2")
    map_name = map_line.strip()
    if world is not None and world.source is not None and Path(map_name).name != Path(world.source).name:
        raise FormatError(
            path,
            2,
            f"the scenario is for map '{terminal_text(Path(map_name).name, 60)}', "
            f"not '{terminal_text(Path(world.source).name, 60)}'",
        )
    rows = []
    for line_no, raw in lines:
        if queries is not None and len(rows) >= queries:
            break
        if raw.split():
            rows.append(_3dscen_row(path, line_no, raw, world))
    lines.close()
    return map_name, rows


def _3dscen_row(path, line_no: int, raw: str, world: World | None) -> Scen3dRow:
    parts = raw.split()
    if len(parts) != 8:
        raise FormatError(path, line_no, f"expected 8 values 'sx sy sz gx gy gz cost ratio', got {len(parts)}")
    coords = [parse_int(path, line_no, v, "coordinate") for v in parts[:6]]
    cost = parse_float(path, line_no, parts[6], "cost")
    parse_float(path, line_no, parts[7], "ratio")
    start, goal = tuple(coords[:3]), tuple(coords[3:])
    if world is not None:
        for what, cell in (("start", start), ("goal", goal)):
            if not world.in_bounds(cell):
                raise FormatError(path, line_no, f"{what} {cell} is outside the map {world.dims}")
    return Scen3dRow(line_no, start, goal, cost)
