"""Walls against the grown envelope: a drone that may be ``margin`` metres off its cell
centre touches a wall when the margin reaches the cell's boundary on a side that is
blocked (the simulators' contact test: the drone's nearest cell is blocked or off the map).
A plan whose paths pass such a cell would clip the walls under that tracking error, so it is
refused, naming the passage (blocked on both sides) or the wall.
"""

from __future__ import annotations

import numpy as np

from ..errors import NoSolutionError


def check_walls(plan, blocked: np.ndarray, margin: float) -> None:
    """Raise when a cell of a robot's schedule has a blocked (or off-map) neighbour closer
    than ``margin`` metres past the cell's boundary, i.e. cell_size / 2 <= margin."""
    blocked = np.asarray(blocked, dtype=bool)
    cell = np.asarray(plan.cell_size, dtype=float)
    shape = np.array(blocked.shape)

    def wall(c) -> bool:
        c = np.asarray(c)
        return bool(np.any(c < 0) or np.any(c >= shape) or blocked[tuple(c)])

    found = {}  # kind -> (cell, axis, robot): passages are named before single walls
    for r in plan.robots:
        for c in dict.fromkeys(map(tuple, r.schedule)):
            for axis in range(3):
                if cell[axis] / 2 > margin or shape[axis] == 1:  # a 2D map has no walls above or below
                    continue
                step = np.eye(3, dtype=int)[axis]
                sides = [wall(np.add(c, step)), wall(np.subtract(c, step))]
                if any(sides):
                    found.setdefault("passage" if all(sides) else "wall", (c, axis, r.name))
    for kind in ("passage", "wall"):
        if kind in found:
            c, axis, name = found[kind]
            raise NoSolutionError(
                f"the {kind} at cell {c} ({'xyz'[axis]}: {cell[axis]:.3g} m cells) cannot hold the envelope grown "
                f"by {margin:.3g} m: robot {name!r} would touch it (needs a margin below {cell[axis] / 2:.3g} m)"
            )
