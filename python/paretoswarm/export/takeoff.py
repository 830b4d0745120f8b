"""Take-off spots, the flight to the start cells and the landing, planned and checked.

Every drone gets its own spot on the floor (z = 0): the floor below its start cell when
the cells below are free and no other drone's spot is within the envelope or closer than
`SPOT_SPACING`, otherwise the nearest cell of the lowest plane (by breadth-first search)
that is. Drones then take off one at a time, in plan order: straight up to the lowest
plane (or to the start, when the spot is below it), then along free cells to the start.
Landing is the same in reverse, from the goal cells. One drone moves at a time, so every
leg is checked exactly against the other drones' resting positions (a segment against
points, in the envelope's metric); a leg that cannot be kept out of their envelopes — or,
where the plan's own start or goal state has a pair inside, no closer than there — is
refused.
"""

from __future__ import annotations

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


def _needs(cell: np.ndarray, others: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """The scaled clearance a leg ending (or starting) at the plan cell ``cell`` keeps from
    each resting point of ``others``: the envelope, or less where the plan itself puts the
    drone closer there (the cell model's formations two cells apart in z are inside the
    downwash envelope): a leg never brings a pair closer than the plan's state it joins."""
    return np.minimum(1.0, np.linalg.norm((others - cell) / radii, axis=1)) - 1e-9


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
    the spot up to the cell, keeping out of the envelopes of the resting ``others`` (or, for
    one the plan itself has inside the envelope at ``cell``, no closer than there: `_needs`);
    with ``target``, the path to that spot. The spot is below the cell when it can be, else
    on the nearest cell of plane 0 (fewest moves, breadth first; ties to the lowest index)
    of the smallest box around the cell that has one."""
    cell_size, origin = np.asarray(cell_size, dtype=float), np.asarray(origin, dtype=float)
    placed = np.asarray(spots, dtype=float).reshape(-1, 3)
    p = _centre(cell, cell_size, origin)
    needs = _needs(p, others, radii)
    x, y, z = cell
    below = np.array([p[0], p[1], FLOOR])
    if not blocked[x, y, : z + 1].any() and _spot_ok(below[None], placed, radii, target)[0]:
        if np.all(_segment_clearance(below, p, others, radii) >= needs):
            return below, [below, p]
    # the search runs in a box around the cell (down to the floor), doubled until it finds a
    # spot or holds the whole map: only the drones near the box matter to it
    half, shape = 8, np.array(blocked.shape)
    while True:
        lo = np.maximum(np.array(cell) - half, 0)
        lo[2] = 0
        hi = np.minimum(np.array(cell) + half + 1, shape)
        chain = _search_box(cell, blocked, lo, hi, cell_size, origin, others, needs, placed, radii, target)
        if chain is not None:
            floor = np.array([chain[0][0], chain[0][1], FLOOR])
            return floor, [floor, *chain]
        if np.all(lo == 0) and np.all(hi == shape):
            raise InvalidInputError(
                f"drone {r}: no take-off or landing spot on free floor, {SPOT_SPACING} m from the others' and out "
                f"of their envelopes, can be reached from its cell {cell}: the room cannot hold the fleet's spots"
            )
        half *= 2


def _search_box(cell, blocked, lo, hi, cell_size, origin, others, needs, placed, radii, target):
    """The centres (metres) from the nearest good plane-0 cell of the box [lo, hi) back to
    ``cell``, through cells clear of ``others``; None when the box has none."""
    box = tuple(slice(a, b) for a, b in zip(lo, hi, strict=True))
    corner = origin + lo * cell_size
    margin = np.maximum(radii, SPOT_SPACING) + cell_size
    low, high = corner - margin, origin + (hi - 1) * cell_size + margin
    near = np.all((others >= low) & (others <= high), axis=1)
    others, needs = others[near], needs[near]
    placed = placed[np.all((placed[:, :2] >= low[:2]) & (placed[:, :2] <= high[:2]), axis=1)]
    safe = ~blocked[box] & ~_near(others, needs, blocked[box].shape, cell_size, corner, radii)
    start = tuple(int(v) for v in np.array(cell) - lo)

    def landing(mask: np.ndarray) -> np.ndarray:
        return _landing_cells(mask, cell_size, corner, others, needs, placed, radii, target)

    distance = _distances(safe, start, landing)
    found = np.argwhere(landing(distance > 0))
    if not len(found):
        return None
    steps = distance[tuple(found.T)]
    end = tuple(int(v) for v in found[np.lexsort((*found.T[::-1], steps))[0]])
    return [_centre(c, cell_size, corner) for c in _walk_back(distance, end)]


def _spot_ok(floors: np.ndarray, placed: np.ndarray, radii: np.ndarray, target) -> np.ndarray:
    """For floor points (m, 3): the spot is the fixed ``target``, or (without one) spaced
    from every spot ``placed`` already (`_spaced`)."""
    if target is not None:
        return np.all(np.isclose(floors, target), axis=1)
    if not len(placed):
        return np.ones(len(floors), dtype=bool)
    offsets = floors[:, None, :] - placed[None, :, :]
    return np.all(np.linalg.norm(offsets / radii, axis=2) >= 1.0, axis=1) & np.all(
        np.linalg.norm(offsets, axis=2) >= SPOT_SPACING - 1e-9, axis=1
    )


def _landing_cells(mask, cell_size, origin, others, needs, placed, radii, target) -> np.ndarray:
    """The cells of plane 0 among ``mask`` whose floor is a good spot and whose leg from the
    floor up to them keeps clear of ``others``."""
    out = np.zeros_like(mask)
    cells = np.argwhere(mask[:, :, :1])
    if not len(cells):
        return out
    tops = origin + cells * cell_size
    floors = tops.copy()
    floors[:, 2] = FLOOR
    ok = _spot_ok(floors, placed, radii, target)
    if len(others) and ok.any():
        # the vertical leg from the floor to the cell's centre against every resting drone
        a, b, q = floors[ok] / radii, tops[ok] / radii, others / radii
        d = b - a
        along = np.einsum("mnk,mk->mn", q[None] - a[:, None], d) / np.maximum((d * d).sum(axis=1), 1e-300)[:, None]
        s = np.clip(along, 0.0, 1.0)
        gaps = np.linalg.norm(a[:, None] + s[:, :, None] * d[:, None] - q[None], axis=2)
        ok[ok] = np.all(gaps >= needs[None], axis=1)
    out[tuple(cells[ok].T)] = True
    return out


def _near(others: np.ndarray, needs: np.ndarray, shape, cell_size, origin, radii) -> np.ndarray:
    """Cells whose centre is closer to one of the resting ``others`` than it ``needs``."""
    near = np.zeros(shape, dtype=bool)
    if not len(others):
        return near
    reach = np.ceil(radii / cell_size).astype(int) + 1
    offsets = np.stack(np.meshgrid(*(np.arange(-k, k + 1) for k in reach), indexing="ij"), axis=-1).reshape(-1, 3)
    nearest = np.rint((others - origin) / cell_size).astype(int)
    cells = nearest[:, None, :] + offsets[None, :, :]  # (others, offsets, 3)
    inside = np.all((cells >= 0) & (cells < np.array(shape)), axis=2)
    gaps = np.linalg.norm((origin + cells * cell_size - others[:, None, :]) / radii, axis=2)
    hit = inside & (gaps < needs[:, None])
    near[tuple(cells[hit].T)] = True
    return near


def _distances(safe: np.ndarray, start: tuple, goal) -> np.ndarray:
    """Moves from ``start`` to every cell through ``safe`` cells (-1: not reached), grown a
    layer at a time until ``goal(layer)`` has a cell of the newest layer (breadth first)."""
    distance = np.full(safe.shape, -1, dtype=np.int64)
    distance[start] = 0
    layer = np.zeros(safe.shape, dtype=bool)
    layer[start] = True
    step = 0
    while layer.any():
        step += 1
        grown = np.zeros_like(layer)
        for axis in range(3):
            lo = [slice(None)] * 3
            hi = [slice(None)] * 3
            lo[axis], hi[axis] = slice(None, -1), slice(1, None)
            grown[tuple(hi)] |= layer[tuple(lo)]
            grown[tuple(lo)] |= layer[tuple(hi)]
        layer = grown & safe & (distance < 0)
        distance[layer] = step
        if goal(layer).any():
            break
    return distance


def _walk_back(distance: np.ndarray, end: tuple) -> list[tuple]:
    """The cells from ``end`` back to the start (distance 0), one move at a time."""
    chain, c = [end], end
    while distance[c] > 0:
        for axis in range(3):
            for step in (-1, 1):
                n = list(c)
                n[axis] += step
                n = tuple(n)
                if 0 <= n[axis] < distance.shape[axis] and distance[n] == distance[c] - 1:
                    break
            else:
                continue
            break
        chain.append(n)
        c = n
    return chain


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
    for phase, paths, before, after, cells in (
        ("take-off", ground.up, ground.spots, starts, starts),
        ("landing", ground.down, goals, ground.landing, goals),
    ):
        for r in range(n):
            rest = np.array([after[o] if o < r else before[o] for o in range(n) if o != r]).reshape(-1, 3)
            other = [o for o in range(n) if o != r]
            needs = _needs(cells[r], rest, radii)
            for a, b in zip(paths[r][:-1], paths[r][1:], strict=True):
                gaps = _segment_clearance(a, b, rest, radii) - needs
                if len(gaps) and gaps.min() < -1e-9:
                    o = int(np.argmin(gaps))
                    raise InvalidInputError(
                        f"{phase}: {names[r]} would come inside the envelope of {names[other[o]]} resting at "
                        f"{np.round(rest[o], 3).tolist()}"
                    )
