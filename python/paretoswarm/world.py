"""The world: a 3D occupancy grid with its grid <-> world (metres) transform.

Cells are the map file's own 0-based indices ``(x, y, z)``; a 2D map is one plane, ``z = 0``.
``World.blocked`` is a numpy bool array of shape ``(nx, ny, nz)`` indexed ``[x, y, z]``.
A cell's centre in metres is ``origin + index * cell_size`` (docs/formats.md, "Axes and units").
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np

from ._core import Grid, WorldTransform
from .errors import InvalidInputError

Cell = tuple[int, int, int]

#: The seed's room (§2.3): the map's x/y extent, ring included, spans 3 m x 6 m centred on
#: the origin, and its z-planes span 1 m to 2 m above the floor.
THESIS_ROOM_XY = (3.0, 6.0)
THESIS_Z_RANGE = (1.0, 2.0)


@dataclass(frozen=True, eq=False)
class World:
    """An occupancy grid (``blocked[x, y, z]``), its cell size and origin in metres.

    ``origin`` is the world position of the centre of cell (0, 0, 0); ``cell_size`` is the
    distance between neighbouring cell centres along each axis, in metres.
    """

    blocked: np.ndarray
    cell_size: tuple[float, float, float] = (1.0, 1.0, 1.0)
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    source: str | None = None
    format: str = "memory"
    extra: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        blocked = np.asarray(self.blocked, dtype=bool)
        if blocked.ndim == 2:
            blocked = blocked[:, :, None]
        if blocked.ndim != 3 or min(blocked.shape) == 0:
            raise InvalidInputError(f"a world needs a non-empty (nx, ny, nz) grid, got shape {blocked.shape}")
        object.__setattr__(self, "blocked", blocked)
        transform = WorldTransform(tuple(map(float, self.cell_size)), tuple(map(float, self.origin)))
        object.__setattr__(self, "cell_size", tuple(transform.cell_size))
        object.__setattr__(self, "origin", tuple(transform.origin))

    @property
    def dims(self) -> Cell:
        """``(nx, ny, nz)`` in cells."""
        return tuple(int(d) for d in self.blocked.shape)  # type: ignore[return-value]

    @property
    def is_2d(self) -> bool:
        return self.dims[2] == 1

    @cached_property
    def grid(self) -> Grid:
        """The core's copy of the occupancy grid (built once)."""
        return Grid(self.dims, np.asfortranarray(self.blocked).tobytes(order="F"))

    @cached_property
    def transform(self) -> WorldTransform:
        return WorldTransform(self.cell_size, self.origin)

    def with_transform(self, cell_size=None, origin=None) -> World:
        """A copy with another cell size (a number or one per axis, metres) and/or origin."""
        if cell_size is not None and np.ndim(cell_size) == 0:
            cell_size = (float(cell_size),) * 3
        return replace(
            self,
            cell_size=tuple(cell_size) if cell_size is not None else self.cell_size,
            origin=tuple(origin) if origin is not None else self.origin,
        )

    def with_room(self, room_xy=THESIS_ROOM_XY, z_range=THESIS_Z_RANGE) -> World:
        """A copy placed in a room the seed's way: x/y extent ``room_xy`` (metres) centred on
        the origin, z-planes spanning ``z_range`` (metres)."""
        t = WorldTransform.from_room(self.dims, tuple(room_xy), tuple(z_range))
        return replace(self, cell_size=tuple(t.cell_size), origin=tuple(t.origin))

    def in_bounds(self, cell) -> bool:
        return len(cell) == 3 and all(0 <= int(c) < d for c, d in zip(cell, self.dims, strict=True))

    def is_free(self, cell) -> bool:
        return self.in_bounds(cell) and not bool(self.blocked[tuple(int(c) for c in cell)])

    @property
    def free_count(self) -> int:
        return int(self.grid.free_count())

    @cached_property
    def components(self) -> tuple[np.ndarray, list[int]]:
        """``(labels[x, y, z], sizes)``: a component label per free cell (-1 for obstacles)."""
        raw, sizes = self.grid.components()
        labels = np.frombuffer(raw, dtype="<u4").astype(np.int64)
        labels[labels == 0xFFFFFFFF] = -1
        return labels.reshape(self.dims, order="F"), list(sizes)

    def connected(self, a, b) -> bool:
        labels, _ = self.components
        la, lb = labels[tuple(a)], labels[tuple(b)]
        return bool(la >= 0 and la == lb)

    def to_world(self, cells) -> np.ndarray:
        """Centres (metres) of ``cells`` (an (N, 3) array-like of grid indices)."""
        cells = [tuple(int(v) for v in c) for c in cells]
        return np.array(self.transform.to_world(cells), dtype=float).reshape(-1, 3)

    def to_cell(self, points) -> np.ndarray:
        """Nearest cells of ``points`` (metres), unchecked against the bounds."""
        points = [tuple(float(v) for v in p) for p in points]
        return np.array(self.transform.to_cell(points), dtype=np.int64).reshape(-1, 3)
