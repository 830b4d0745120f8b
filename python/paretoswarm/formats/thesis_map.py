"""The seed's ``.map`` format (§3.1).

XY planes from the bottom (z = 0) to the top, separated by a blank line; one row per line
(y = the line's position in its plane, 0 first); comma-separated ``0`` (free) / ``1``
(obstacle), x = the position in the row. Every plane is surrounded by a ring of 1s: the
room's walls. There is no ring in z. A map read here is placed in the seed's room by
default (see `World.with_room`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import FormatError
from ..limits import MAX_MAP_CELLS
from ..names import describe_token
from ..output import atomic_write
from ..world import World
from ._text import read_lines


def read_thesis_map(path: str | Path) -> World:
    """Read a seed ``.map`` file; the world is placed in the seed's 3 m x 6 m room."""
    blocked = parse_thesis_map(read_lines(path, what="map"), path)
    return World(blocked, source=str(path), format="thesis").with_room()


def parse_thesis_map(lines: list[str], path: str | Path = "<text>") -> np.ndarray:
    """Parse the lines of a seed ``.map`` into ``blocked[x, y, z]``."""
    planes = _split_planes(lines, path)
    if not planes:
        raise FormatError(path, None, "the file is empty: expected at least one plane of comma-separated 0/1 rows")
    width = len(planes[0][0][1])
    height = len(planes[0])
    for z, plane in enumerate(planes):
        first_line = plane[0][0]
        if len(plane) != height:
            raise FormatError(
                path,
                first_line,
                f"plane z={z} has {len(plane)} rows, but plane z=0 has {height} (truncated plane?)",
            )
        for line_no, row in plane:
            if len(row) != width:
                raise FormatError(path, line_no, f"row has {len(row)} values, expected {width} like the first row")
        _check_ring(path, z, plane, width, height)
    blocked = np.array([[row for _, row in plane] for plane in planes], dtype=bool)  # [z, y, x]
    return np.ascontiguousarray(blocked.transpose(2, 1, 0))


def _split_planes(lines: list[str], path) -> list[list[tuple[int, list[int]]]]:
    planes: list[list[tuple[int, list[int]]]] = []
    current: list[tuple[int, list[int]]] = []
    cells = 0
    for line_no, raw in enumerate(lines, start=1):
        text = raw.strip()
        cells += text.count(",") + 1 if text else 0
        if cells > MAX_MAP_CELLS:
            raise FormatError(path, line_no, f"the map has more than the limit of {MAX_MAP_CELLS:,} cells")
        if not text:
            if current:
                planes.append(current)
                current = []
            continue
        current.append((line_no, _parse_row(path, line_no, text)))
    if current:
        planes.append(current)
    return planes


def _parse_row(path, line_no: int, text: str) -> list[int]:
    row = []
    for column, token in enumerate(text.split(","), start=1):
        token = token.strip()
        if token not in ("0", "1"):
            shown = describe_token(token) if token else "an empty value"
            raise FormatError(path, line_no, f"value {column} is {shown}; expected 0 (free) or 1 (obstacle)")
        row.append(int(token))
    return row


def _check_ring(path, z: int, plane, width: int, height: int) -> None:
    if width < 3 or height < 3:
        raise FormatError(
            path,
            plane[0][0],
            f"plane z={z} is {width}x{height}; a plane needs at least 3x3 cells (ring and inside)",
        )
    for index in (0, height - 1):
        line_no, row = plane[index]
        if not all(row):
            x = row.index(0)
            raise FormatError(
                path, line_no, f"plane z={z} lacks its ring of 1s: row y={index} has a 0 at x={x} (seed §3.1)"
            )
    for y, (line_no, row) in enumerate(plane):
        for x in (0, width - 1):
            if not row[x]:
                raise FormatError(
                    path, line_no, f"plane z={z} lacks its ring of 1s: cell x={x}, y={y} is 0 (seed §3.1)"
                )


def has_ring(blocked: np.ndarray) -> bool:
    """True when every XY plane of ``blocked[x, y, z]`` is surrounded by obstacles."""
    b = np.asarray(blocked, dtype=bool)
    if b.shape[0] < 3 or b.shape[1] < 3:
        return False
    return bool(b[0, :, :].all() and b[-1, :, :].all() and b[:, 0, :].all() and b[:, -1, :].all())


def without_ring(blocked: np.ndarray) -> np.ndarray:
    """``blocked`` with its ring of walls cleared when it has one (the obstacles inside the
    room, as the seed's genMap.py builds them), else a copy."""
    cells = np.asarray(blocked, dtype=bool).copy()
    if has_ring(cells):
        cells[0, :, :] = cells[-1, :, :] = False
        cells[:, 0, :] = cells[:, -1, :] = False
    return cells


def add_ring(blocked: np.ndarray) -> np.ndarray:
    """``blocked`` padded by one obstacle cell on each x/y side (cells shift by +1 in x and y)."""
    return np.pad(np.asarray(blocked, dtype=bool), ((1, 1), (1, 1), (0, 0)), constant_values=True)


def format_thesis_map(blocked: np.ndarray) -> str:
    """Text of a seed ``.map`` for ``blocked[x, y, z]``, which must already have its ring."""
    b = np.asarray(blocked, dtype=bool)
    planes = []
    for z in range(b.shape[2]):
        rows = (",".join("1" if b[x, y, z] else "0" for x in range(b.shape[0])) for y in range(b.shape[1]))
        planes.append("\n".join(rows))
    return "\n\n".join(planes) + "\n"


def write_thesis_map(world: World, path: str | Path) -> None:
    """Write ``world`` as a seed ``.map``. A world without the ring gets one added (its cells
    then shift by +1 in x and y); one that has it is written as it is."""
    blocked = world.blocked if has_ring(world.blocked) else add_ring(world.blocked)
    atomic_write(path, format_thesis_map(blocked))
