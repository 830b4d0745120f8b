"""Take-off spots, the flight to the start cells and the landing, planned and checked.

Every drone gets its own spot on the floor (z = 0): the floor below its start cell when
the cells below are free and no other drone's spot is within the envelope or closer than
`SPOT_SPACING`, otherwise the nearest cell of the lowest plane (by breadth-first search)
that is. Drones then take off
one at a time, in plan order: straight up to the lowest plane (or to the start, when the
spot is below it), then along free cells to the start. Landing is the same in reverse, from
the goal cells. One drone moves at a time, so every leg is checked exactly against the
other drones' resting positions (a segment against points, in the envelope's metric); a
leg that cannot be kept out of their envelopes is refused.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInputError
from ..execution.safety import Envelope

FLOOR = 0.0  # metres: the floor's height in the plan's frame
#: metres between any two take-off (or landing) spots, whatever the envelope: a Crazyflie
#: taking off or landing beside another on the ground disturbs it (propeller wash near the
#: ground, and the 92 mm frames of two drones side by side)
SPOT_SPACING = 0.3


@dataclass(frozen=True)
class Ground:
    """Per drone: its take-off ``spots`` and landing spots (x, y, 0), and the ``up`` and
    ``down`` waypoints (metres) flown one drone at a time, in plan order (``up`` ends at the
    start, ``down`` ends on the landing spot)."""

    spots: np.ndarray
    landing: np.ndarray
    up: list[np.ndarray]
    down: list[np.ndarray]


def _centre(cell, cell_size, origin) -> np.ndarray:
    return np.asarray(origin, dtype=float) + np.asarray(cell, dtype=float) * np.asarray(cell_size, dtype=float)


def _segment_clearance(a: np.ndarray, b: np.ndarray, p: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Least scaled distance between the segment ab and each of the points p (n, 3)."""
    a, b, p = a / radii, b / radii, np.asarray(p, dtype=float).reshape(-1, 3) / radii
    d = b - a
    s = np.zeros(len(p)) if not d.any() else np.clip((p - a) @ d / (d @ d), 0.0, 1.0)
    return np.linalg.norm(a + s[:, None] * d - p, axis=1)


def _spaced(spot: np.ndarray, spots: np.ndarray, radii: np.ndarray) -> bool:
    """``spot`` outside every other spot's envelope and at least `SPOT_SPACING` from it."""
    if not len(spots):
        return True
    offsets = spots - spot
    return bool(
        np.all(np.linalg.norm(offsets / radii, axis=1) >= 1.0)
        and np.all(np.linalg.norm(offsets, axis=1) >= SPOT_SPACING - 1e-9)
    )


def _spot_and_path(
    r: int,
    cell: tuple,
    blocked: np.ndarray,
    cell_size,
    origin,
    others: np.ndarray,
    spots: list,
    radii: np.ndarray,
    target: np.ndarray | None = None,
) -> tuple[np.ndarray, list[np.ndarray]]:
    """A floor spot for a drone whose flight starts (or ends) at ``cell``, and the path from
    the spot up to the cell, keeping out of the envelopes of the resting ``others``; with
    ``target``, the path to that spot."""
    x, y, z = cell

    placed = np.asarray(spots, dtype=float).reshape(-1, 3)

    def free_spot(c) -> bool:
        p = _centre(c, cell_size, origin)
        floor = np.array([p[0], p[1], FLOOR])
        if target is not None:
            return bool(np.allclose(floor, target))
        return _spaced(floor, placed, radii)

    def safe_cell(c) -> bool:
        p = _centre(c, cell_size, origin)
        return not blocked[c] and bool(np.all(np.linalg.norm((others - p) / radii, axis=1) >= 1.0))

    def clear(a, b) -> bool:
        return bool(np.all(_segment_clearance(a, b, others, radii) >= 1.0))

    def floor_of(c) -> np.ndarray:
        p = _centre(c, cell_size, origin)
        return np.array([p[0], p[1], FLOOR])

    p = _centre(cell, cell_size, origin)
    if not blocked[x, y, : z + 1].any() and free_spot((x, y, 0)) and clear(floor_of(cell), p):
        return floor_of(cell), [floor_of(cell), p]
    # breadth-first search from the cell over safe cells, for the nearest safe plane-0 cell
    # whose spot is free; the path runs back from it
    start = (x, y, z)
    parent = {start: None}
    queue = deque([start])
    nx, ny, nz = blocked.shape
    while queue:
        c = queue.popleft()
        if c[2] == 0 and free_spot(c) and c != start and clear(floor_of(c), _centre(c, cell_size, origin)):
            chain = []
            while c is not None:
                chain.append(_centre(c, cell_size, origin))
                c = parent[c]
            floor = np.array([chain[0][0], chain[0][1], FLOOR])
            return floor, [floor, *chain]
        for axis in range(3):
            for step in (-1, 1):
                n = list(c)
                n[axis] += step
                n = tuple(n)
                if 0 <= n[0] < nx and 0 <= n[1] < ny and 0 <= n[2] < nz and n not in parent and safe_cell(n):
                    parent[n] = c
                    queue.append(n)
    raise InvalidInputError(
        f"drone {r}: no take-off or landing spot on free floor, {SPOT_SPACING} m from the others' and out of their "
        f"envelopes, can be reached from its cell {cell}: the room cannot hold the fleet's spots"
    )


def plan_ground(plan, blocked: np.ndarray, envelope: Envelope, lift: float = 0.0) -> Ground:
    """Spots and checked take-off and landing legs for ``plan`` on the occupancy
    ``blocked``; ``lift`` (m) raises the plan's cells (2D plans flown at a height)."""
    radii = envelope.radii
    origin = np.asarray(plan.origin, dtype=float) + np.array([0.0, 0.0, lift])
    cs = plan.cell_size
    names = [r.name for r in plan.robots]
    starts = np.array([_centre(r.schedule[0], cs, origin) for r in plan.robots])
    goals = np.array([_centre(r.schedule[-1], cs, origin) for r in plan.robots])
    if np.any(starts[:, 2] <= FLOOR) or np.any(goals[:, 2] <= FLOOR):
        raise InvalidInputError("the plan's cells are at or below the floor (z <= 0 m): fly a 2D plan at a height")

    def legs(before: np.ndarray, after: np.ndarray, reverse: bool, fixed=None):
        """Spots and paths one drone at a time; the others rest at ``after`` (done) or
        ``before`` (not yet); ``fixed`` spots (metres) are kept, only their paths searched."""
        spots, paths = [], []
        for r, robot in enumerate(plan.robots):
            if fixed is not None:
                others = [after[o] if o < r else before[o] for o in range(len(names)) if o != r]
            elif reverse:  # landing: the ones landed so far, and the ones still at their goals
                others = [*spots, *(before[o] for o in range(r + 1, len(names)))]
            else:  # take-off: the ones up so far (the spots of the others are not chosen yet)
                others = [after[o] for o in range(r)]
            others = np.array(others).reshape(-1, 3)
            cell = tuple(int(v) for v in (robot.schedule[-1] if reverse else robot.schedule[0]))
            target = None if fixed is None else fixed[r]
            spot, path = _spot_and_path(r, cell, blocked, cs, origin, others, spots, radii, target)
            spots.append(spot)
            paths.append(path)
        return np.array(spots), paths

    # spots are chosen first (against the drones already placed), then every path is
    # searched again with everyone's resting place known
    spots, _ = legs(np.zeros_like(starts), starts, reverse=False)
    _, up = legs(spots, starts, reverse=False, fixed=spots)
    landing, _ = legs(goals, np.zeros_like(goals), reverse=True)
    _, down_rev = legs(goals, landing, reverse=True, fixed=landing)
    down = [list(reversed(p)) for p in down_rev]
    ground = Ground(spots, landing, [np.array(p) for p in up], [np.array(p) for p in down])
    check_ground(ground, starts, goals, envelope, names)
    return ground


def check_ground(ground: Ground, starts: np.ndarray, goals: np.ndarray, envelope: Envelope, names) -> None:
    """Exact check of the one-at-a-time legs against the resting drones; raises on contact."""
    radii = envelope.radii
    n = len(names)
    for kind, spots in (("take-off", ground.spots), ("landing", ground.landing)):
        gaps = np.linalg.norm(spots[:, None, :] - spots[None, :, :], axis=2) + np.diag(np.full(n, np.inf))
        if n > 1 and gaps.min() < SPOT_SPACING - 1e-9:
            a, b = np.unravel_index(np.argmin(gaps), gaps.shape)
            raise InvalidInputError(
                f"{names[a]} and {names[b]} were given {kind} spots {gaps[a, b]:.2f} m apart, under {SPOT_SPACING} m"
            )
    for phase, paths, before, after in (
        ("take-off", ground.up, ground.spots, starts),
        ("landing", ground.down, goals, ground.landing),
    ):
        for r in range(n):
            rest = np.array([after[o] if o < r else before[o] for o in range(n) if o != r]).reshape(-1, 3)
            other = [o for o in range(n) if o != r]
            for a, b in zip(paths[r][:-1], paths[r][1:], strict=True):
                gaps = _segment_clearance(a, b, rest, radii)
                if len(gaps) and gaps.min() < 1.0 - 1e-9:
                    o = int(np.argmin(gaps))
                    raise InvalidInputError(
                        f"{phase}: {names[r]} would come inside the envelope of {names[other[o]]} resting at "
                        f"{np.round(rest[o], 3).tolist()}"
                    )
