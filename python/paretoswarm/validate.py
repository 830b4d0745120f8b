"""The independent plan validator. It reads only the plan and the world's occupancy and
shares no code with the planners (no import of the core, the solvers or the collision
code of the pictures and the simulator): a plan passes only if it is right by this
module's own reading of the model.

What it checks (each problem is one line naming the robot, the time and the cells):

- the header: known collision model and objective, finite positive cell sizes and envelope
  radii, distinct robot names, at least one robot, the map's SHA-256 (a ``plan/2`` file that
  names a map must record it: every one this version writes does; a ``plan/1`` file, older
  than the digest, is checked without it and the report says so);
- every schedule: makespan + 1 steps, starting at the robot's start and ending at its goal,
  every cell in bounds and free, every step a wait or a move to one of the 4 (2D) / 6 (3D)
  face neighbours; robots may revisit cells (plans that step aside do);
- a fixed-path plan's path: a chain of free neighbouring cells from start to goal, with its
  path_index among the candidates, and the schedule moving along it one index at a time;
- arrivals (a robot's arrival is 1 + the last step it is not at its goal), makespan (the
  last arrival), sum of costs (the sum of arrivals), the lower bounds (they must not exceed
  the plan's own costs; computed exactly by breadth-first search on small instances);
- conflicts under the plan's collision model: ``cell`` forbids two robots in one cell
  (vertex) and two robots exchanging cells (swap); ``strict`` also forbids entering a cell
  another robot occupied at the step before (following); ``envelope`` forbids two robots
  closer than the axis-aligned ellipsoid (radius_xy, radius_xy, radius_z) at any moment,
  the robots of a step moving with one shared profile, so that their displacement is
  linear within the step (see `paretoswarm.execution.trajectory`).

Everything is vectorized with numpy over robots x steps, one window of steps at a time
(`CHUNK_CELLS` robot-steps), so that the memory of a check does not grow with the plan;
the envelope check finds the candidate pairs of each step with a spatial hash of the moves'
midpoints (buckets as large as the envelope plus one move, so only neighbouring buckets
can hold a conflict), not by looking at all pairs.

Size: `paretoswarm.formats.plan_check.validate_file` reads the plan file compactly (`paretoswarm.formats.plan_compact`:
12 bytes per cell besides the file's text), so the largest plan allowed
(`paretoswarm.limits.MAX_PLAN_CELLS` cells) is validated in well under a gigabyte.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

COLLISIONS = ("cell", "strict", "envelope")
OBJECTIVES = ("makespan", "sum_of_costs")
#: Shortest distances are computed exactly (one breadth-first search per robot) when
#: robots x free cells is at most this (about 0.5 s of Python); above, the bounds are only
#: checked against the costs, so that validating a large fleet's plan stays a small part of planning.
EXACT_BOUND_WORK = 400_000
#: Robot-steps per window of the checks (bounds their memory: about 100 bytes each, 25 MB).
CHUNK_CELLS = 250_000
#: Robot-steps up to which the schedules are gathered into one array of 12 bytes a cell
#: (`_Schedules`): 96 MB at most, beside the rows themselves.
GATHER_CELLS = 8_000_000
#: Robot-steps per chunk of the envelope check (bounds its memory).
ENVELOPE_CHUNK = 200_000
#: Problems of one kind listed at most.
MAX_LISTED = 100
NO_ROBOTS = "the plan has no robots: there is nothing to validate"


def validate_plan(plan, blocked, map_sha256: str | None = None) -> list[str]:
    """Problems found in ``plan`` (a `Plan`) on the occupancy ``blocked[x, y, z]``; empty
    when the plan is valid. ``map_sha256`` is the digest of the map file the plan is
    checked against, compared with the plan's own when both are known."""
    rows = [_integer_cells(r.schedule) if isinstance(r.schedule, list | tuple) else None for r in plan.robots]
    return validate_rows(plan, plan.robots, rows, blocked, map_sha256)


def validate_rows(plan, robots, rows: list[np.ndarray | None], blocked, map_sha256) -> list[str]:
    """The checks of module text on ``robots`` (name, start, goal, path, path_index,
    arrival) whose schedules are ``rows`` ((steps, 3) integer arrays; None: malformed)."""
    blocked = np.asarray(blocked, dtype=bool)
    if blocked.ndim == 2:
        blocked = blocked[:, :, None]
    problems = _check_header(plan, map_sha256)
    if problems:
        return problems
    if not robots:
        return [NO_ROBOTS]
    horizon = plan.makespan + 1
    problems = [p for r, row in zip(robots, rows, strict=True) for p in _check_shape(r, row, horizon)]
    problems += [p for r in robots for p in _check_ends(r)]
    if problems:
        return problems
    schedules = _Schedules(rows)
    problems = _check_schedules(robots, schedules, blocked)
    if problems:
        return problems
    problems += _check_paths(plan, robots, schedules, blocked)
    problems += _check_costs(plan, robots, schedules)
    problems += _conflicts(plan, robots, schedules, blocked.shape)
    if plan.collision == "envelope" and not problems:
        problems += _envelope_conflicts(plan, robots, schedules)
    problems += _check_bounds(plan, robots, blocked)
    return problems


class _Schedules:
    """The robots' schedules, read one window of steps at a time (module text). A plan of
    at most `GATHER_CELLS` robot-steps is first gathered into one (robots, steps, 3) array
    of 32-bit cells (the shape and the coordinates are checked before), so that a window is
    a slice of it: stacking every robot's row anew for each window took a second per pass
    on a plan of 10,000 robots. A larger plan (at most a few hundred robots of very long
    schedules, by `paretoswarm.limits`) keeps its rows and its memory."""

    def __init__(self, rows: list[np.ndarray]):
        self.robots = len(rows)
        self.steps = len(rows[0])
        self.span = max(1, CHUNK_CELLS // self.robots)
        self.rows = rows
        self.cells = None
        if self.robots * self.steps <= GATHER_CELLS:
            self.cells = np.empty((self.robots, self.steps, 3), dtype=np.int32)
            for k, row in enumerate(rows):
                self.cells[k] = row

    def windows(self, moves: bool = False):
        """(first step, (robots, steps of the window, 3) int64 cells) over the plan; with
        ``moves`` the windows overlap by one step, so that every move t -> t + 1 is in one."""
        last = self.steps - 1 if moves else self.steps
        for first in range(0, max(last, 0), self.span):
            end = min(self.steps, first + self.span + (1 if moves else 0))
            yield first, self._slice(first, end)

    def _slice(self, first: int, end: int) -> np.ndarray:
        if self.cells is not None:
            return self.cells[:, first:end].astype(np.int64)
        return np.stack([row[first:end] for row in self.rows]).astype(np.int64, copy=False)

    def row(self, robot: int) -> np.ndarray:
        """One robot's schedule, (steps, 3) int64."""
        return np.asarray(self.rows[robot]).astype(np.int64)

    def cell(self, robot: int, t: int) -> tuple[int, ...]:
        return tuple(int(v) for v in self.rows[robot][t])

    def ends(self, k: int) -> np.ndarray:
        """Every robot's cell at step ``k`` (0 or -1)."""
        return self._slice(k % self.steps, k % self.steps + 1)[:, 0]


def _finite_positive(values) -> bool:
    try:
        return all(isinstance(v, int | float) and math.isfinite(v) and v > 0 for v in values)
    except TypeError:
        return False


def _check_header(plan, map_sha256) -> list[str]:
    out = []
    if plan.collision not in COLLISIONS:
        out.append(f"unknown collision model {plan.collision!r} (expected one of {', '.join(COLLISIONS)})")
    if plan.objective not in OBJECTIVES:
        out.append(f"unknown objective {plan.objective!r} (expected one of {', '.join(OBJECTIVES)})")
    if len(plan.cell_size) != 3 or not _finite_positive(plan.cell_size):
        out.append(f"cell_size {tuple(plan.cell_size)} must be three finite positive numbers")
    if plan.collision == "envelope" and (plan.envelope is None or not _finite_positive(plan.envelope)):
        out.append(f"an envelope plan needs two finite positive radii, got {plan.envelope}")
    names = [r.name for r in plan.robots]
    if len(set(names)) != len(names):
        twice = next(n for n in names if names.count(n) > 1)
        out.append(f"the robot name {twice!r} is used twice")
    for key in ("makespan", "sum_of_costs", "lower_bound"):
        value = getattr(plan, key)
        if type(value) is not int or value < 0:
            out.append(f"{key} {value!r} must be a non-negative integer")
    recorded = getattr(plan, "map_sha256", None)
    if recorded is not None and map_sha256 is not None and recorded != map_sha256:
        out.append(f"the map is not the plan's: its SHA-256 is {map_sha256[:12]}..., the plan's {recorded[:12]}...")
    return out


#: Coordinates beyond 32 bits cannot be on any map (and would overflow numpy's integers).
_CELL_RANGE = 1 << 31


def _is_cell(c) -> bool:
    return (
        isinstance(c, tuple | list)
        and len(c) == 3
        and all(type(v) is int and -_CELL_RANGE <= v < _CELL_RANGE for v in c)
    )


def _integer_cells(value) -> np.ndarray | None:
    """``value`` as an (n, 3) integer array of 32-bit coordinates, or None when it is not a
    list of such cells."""
    if isinstance(value, np.ndarray):
        array = value
    else:
        try:
            array = np.asarray(value)
        except (ValueError, OverflowError):  # ragged, or integers beyond 64 bits
            return None
    if array.ndim != 2 or array.shape[1] != 3 or array.dtype.kind not in "iu":
        return None
    if array.size and (array.min() < -_CELL_RANGE or array.max() >= _CELL_RANGE):
        return None
    return array


def _check_shape(r, cells: np.ndarray | None, horizon: int) -> list[str]:
    """Why a robot's schedule is malformed: not cells of 3 integers, or not makespan + 1 steps."""
    who = f"robot {r.name!r}"
    if cells is None:
        return [f"{who}: its schedule must be a list of cells of 3 (32-bit) integers"]
    if len(cells) != horizon:
        return [f"{who}: schedule has {len(cells)} steps, expected makespan + 1 = {horizon}"]
    return []


def _check_ends(r) -> list[str]:
    who = f"robot {r.name!r}"
    if not _is_cell(r.start) or not _is_cell(r.goal):
        return [f"{who}: start and goal must be cells of 3 integers"]
    if type(r.arrival) is not int:
        return [f"{who}: arrival {r.arrival!r} must be an integer"]
    return []


def _cell(values) -> tuple[int, ...]:
    return tuple(int(v) for v in values)


def _first_per_robot(schedules: _Schedules, bad, moves: bool = False) -> dict[int, int]:
    """{robot: first step} of every robot for which ``bad(window)`` (a (robots, steps)
    mask of the window) holds somewhere."""
    first: dict[int, int] = {}
    for start, window in schedules.windows(moves):
        mask = bad(window)
        for i in np.flatnonzero(mask.any(axis=1)):
            first.setdefault(int(i), start + int(np.argmax(mask[i])))
    return dict(sorted(first.items()))


def _check_schedules(robots, schedules: _Schedules, blocked) -> list[str]:
    """Bounds, obstacles, start, goal and the step rule, all robots at once."""
    out = []
    dims = np.array(blocked.shape)
    shown = _cell(dims)
    outside = _first_per_robot(schedules, lambda w: ((w < 0) | (w >= dims)).any(axis=2))
    for i, t in outside.items():
        out.append(f"robot {robots[i].name!r}: at t={t} cell {schedules.cell(i, t)} is outside the map {shown}")
    if out:
        return out
    hit = _first_per_robot(schedules, lambda w: blocked[w[..., 0], w[..., 1], w[..., 2]])
    for i, t in hit.items():
        out.append(f"robot {robots[i].name!r}: at t={t} cell {schedules.cell(i, t)} is inside an obstacle")
    first, last = schedules.ends(0), schedules.ends(-1)
    starts = np.array([r.start for r in robots])
    goals = np.array([r.goal for r in robots])
    for i in np.flatnonzero((first != starts).any(axis=1)):
        r = robots[i]
        out.append(f"robot {r.name!r}: its schedule starts at {_cell(first[i])}, not at its start {_cell(r.start)}")
    for i in np.flatnonzero((last != goals).any(axis=1)):
        r = robots[i]
        out.append(f"robot {r.name!r}: does not end at its goal {_cell(r.goal)} but at {_cell(last[i])}")
    jumps = _first_per_robot(schedules, lambda w: np.abs(np.diff(w, axis=1)).sum(axis=2) > 1, moves=True)
    for i, t in jumps.items():
        out.append(
            f"robot {robots[i].name!r}: at t={t}->{t + 1} it moves from {schedules.cell(i, t)} "
            f"to {schedules.cell(i, t + 1)}, not a wait or a step to a neighbouring cell"
        )
    return out


def _check_paths(plan, robots, schedules: _Schedules, blocked) -> list[str]:
    """The fixed-path part of a plan: path chain, path_index range, schedule along the path."""
    out = []
    candidates = plan.solver.get("paths_per_robot") if isinstance(plan.solver, dict) else None
    for i, r in enumerate(robots):
        if r.path is None:
            continue
        who = f"robot {r.name!r}"
        path = [_cell(c) for c in r.path]
        if type(r.path_index) is not int or r.path_index < 0:
            out.append(f"{who}: path_index {r.path_index!r} must be a non-negative integer")
        elif type(candidates) is int and r.path_index >= candidates:
            out.append(f"{who}: path_index {r.path_index} is beyond the {candidates} candidate paths")
        if not path or path[0] != tuple(r.start) or path[-1] != tuple(r.goal):
            out.append(f"{who}: its path does not run from its start to its goal")
            continue
        bad = [k for k, c in enumerate(path) if not _free(blocked, c)]
        if bad:
            out.append(f"{who}: path cell {bad[0]} {path[bad[0]]} is out of bounds or blocked")
            continue
        steps = [k for k in range(1, len(path)) if _l1(path[k], path[k - 1]) != 1]
        if steps:
            out.append(f"{who}: path cells {steps[0] - 1} and {steps[0]} are not neighbours")
            continue
        if len(set(path)) != len(path):
            out.append(f"{who}: its path visits a cell twice")
            continue
        out += _along_path(who, path, schedules, i, blocked.shape)
    return out


def _along_path(who: str, path, schedules: _Schedules, robot: int, shape) -> list[str]:
    """The schedule moves along ``path`` one index at a time (or waits), from index 0."""
    nx, ny, _ = shape
    ids = np.array([x + nx * (y + ny * z) for x, y, z in path], dtype=np.int64)
    order = np.argsort(ids)
    cells = schedules.row(robot)
    found = cells[:, 0] + nx * (cells[:, 1] + ny * cells[:, 2])
    slot = np.minimum(np.searchsorted(ids[order], found), len(ids) - 1)
    on_path = ids[order][slot] == found
    index = np.where(on_path, order[slot], -10)
    before = np.concatenate([[0], index[:-1]])
    bad = np.flatnonzero(~on_path | (np.abs(index - before) > 1))
    if bad.size == 0:
        return []
    t = int(bad[0])
    at = 0 if t == 0 else int(index[t - 1])
    return [f"{who}: at t={t} cell {schedules.cell(robot, t)} is not on its path next to index {at}"]


def _l1(a, b) -> int:
    return sum(abs(u - v) for u, v in zip(a, b, strict=True))


def _free(blocked, cell) -> bool:
    return all(0 <= c < d for c, d in zip(cell, blocked.shape, strict=False)) and not blocked[tuple(cell)]


def _arrivals(robots, schedules: _Schedules) -> np.ndarray:
    """Every robot's arrival: 1 + the last step it is not at its goal (0 if never away)."""
    goals = np.array([r.goal for r in robots], dtype=np.int64)
    arrivals = np.zeros(len(robots), dtype=np.int64)
    for start, window in schedules.windows():
        away = (window != goals[:, None, :]).any(axis=2)
        last = away.shape[1] - 1 - np.argmax(away[:, ::-1], axis=1)
        arrivals = np.where(away.any(axis=1), start + last + 1, arrivals)
    return arrivals


def _check_costs(plan, robots, schedules: _Schedules) -> list[str]:
    out = []
    arrivals = _arrivals(robots, schedules)
    for r, a in zip(robots, arrivals, strict=True):
        if r.arrival != a:
            out.append(f"robot {r.name!r}: reported arrival {r.arrival}, but it stays at its goal from t={int(a)}")
    if plan.makespan != int(arrivals.max()):
        out.append(f"makespan {plan.makespan} is not the last arrival {int(arrivals.max())}")
    if plan.sum_of_costs != int(arrivals.sum()):
        out.append(f"sum_of_costs {plan.sum_of_costs} is not the sum of arrivals {int(arrivals.sum())}")
    return out


def _cell_ids(cells, shape) -> np.ndarray:
    nx, ny, _ = shape
    return cells[..., 0] + nx * (cells[..., 1] + ny * cells[..., 2])


def _conflicts(plan, robots, schedules: _Schedules, shape) -> list[str]:
    """Vertex and swap conflicts (and following ones under ``strict``), window by window,
    at most `MAX_LISTED` of each kind in time order."""
    vertex: list[str] = []
    for start, window in schedules.windows():
        if len(vertex) < MAX_LISTED:
            vertex += _vertex_conflicts(robots, schedules, _cell_ids(window, shape), start)
    swap: list[str] = []
    following: list[str] = []
    for start, window in schedules.windows(moves=True):
        ids = _cell_ids(window, shape)
        if len(swap) < MAX_LISTED:
            swap += _swap_conflicts(robots, schedules, ids, start)
        if plan.collision == "strict" and len(following) < MAX_LISTED:
            following += _following_conflicts(robots, schedules, ids, start)
    return vertex[:MAX_LISTED] + swap[:MAX_LISTED] + following[:MAX_LISTED]


def _vertex_conflicts(robots, schedules: _Schedules, ids, first: int) -> list[str]:
    if not _repeats_in_a_step(ids):
        return []
    order = np.argsort(ids, axis=0, kind="stable")
    ranked = np.take_along_axis(ids, order, axis=0)
    same = ranked[1:] == ranked[:-1]  # (n-1, steps)
    out = []
    conflict_k, conflict_t = np.nonzero(same)
    chosen = np.argsort(conflict_t, kind="stable")[:MAX_LISTED]
    for k, t in zip(conflict_k[chosen], conflict_t[chosen], strict=True):
        i, j = int(order[k, t]), int(order[k + 1, t])
        step = first + int(t)
        out.append(f"t={step}: {robots[i].name!r} and {robots[j].name!r} are both in {schedules.cell(i, step)}")
    return out


def _repeats_in_a_step(ids) -> bool:
    """True when some step (column) of ``ids`` holds a cell twice: one count of the
    (step, cell) pairs, linear where the sort that names the robots is not (the check of a
    plan without conflicts, the common case, does only this)."""
    low = int(ids.min(initial=0))
    span = int(ids.max(initial=0)) - low + 1
    if ids.size == 0 or span * ids.shape[1] > 8 * ids.size + (1 << 16):
        return True  # sparse cells: the sort decides
    keys = (ids - low) + span * np.arange(ids.shape[1])[None, :]
    return bool((np.bincount(keys.ravel(), minlength=span * ids.shape[1]) > 1).any())


def _swap_conflicts(robots, schedules: _Schedules, ids, first: int) -> list[str]:
    if ids.shape[1] < 2:
        return []
    src, dst = ids[:, :-1], ids[:, 1:]
    robot, t = np.nonzero(src != dst)
    if robot.size == 0:
        return []
    a, b = src[robot, t], dst[robot, t]
    low, high = np.minimum(a, b), np.maximum(a, b)
    order = np.lexsort((high, low, t))
    same = (t[order][1:] == t[order][:-1]) & (low[order][1:] == low[order][:-1]) & (high[order][1:] == high[order][:-1])
    out = []
    for k in np.flatnonzero(same)[:MAX_LISTED]:
        i, j = int(robot[order[k]]), int(robot[order[k + 1]])
        step = first + int(t[order[k]])
        out.append(
            f"t={step}->{step + 1}: {robots[i].name!r} and {robots[j].name!r} swap cells "
            f"{schedules.cell(i, step)} and {schedules.cell(i, step + 1)}"
        )
    return out


def _following_conflicts(robots, schedules: _Schedules, ids, first: int) -> list[str]:
    """``strict``: a robot enters a cell that another robot occupied at the step before."""
    if ids.shape[1] < 2:
        return []
    steps = ids.shape[1]
    span = int(ids.max()) + 1
    t_grid = np.arange(steps - 1)[None, :]
    before = (t_grid * span + ids[:, :-1]).ravel()  # key of (step, cell) occupied at step t
    order = np.argsort(before)
    sorted_before = before[order]
    robot, t = np.nonzero(ids[:, :-1] != ids[:, 1:])
    entered = t * span + ids[robot, t + 1]
    pos = np.searchsorted(sorted_before, entered)
    pos = np.minimum(pos, sorted_before.size - 1)
    hit = sorted_before[pos] == entered
    out = []
    for k in np.flatnonzero(hit)[:MAX_LISTED]:
        i = int(robot[k])
        j = int(order[pos[k]] // (steps - 1))
        step = first + int(t[k])
        out.append(
            f"t={step}->{step + 1}: {robots[i].name!r} enters {schedules.cell(i, step + 1)} "
            f"while {robots[j].name!r} leaves it (strict)"
        )
    return out


# The 13 neighbouring bucket offsets with (dx, dy, dz) > (0, 0, 0): with the bucket itself
# they visit every unordered pair of neighbouring buckets once.
_HALF = [(dx, dy, dz) for dx in (-1, 0, 1) for dy in (-1, 0, 1) for dz in (-1, 0, 1) if (dx, dy, dz) > (0, 0, 0)]


def _envelope_conflicts(plan, robots, schedules: _Schedules) -> list[str]:
    """Pairs whose scaled distance (metres / radii) drops below 1 in some step."""
    rxy, rz = plan.envelope
    scale = np.asarray(plan.cell_size, dtype=float) / np.array([rxy, rxy, rz])
    n = schedules.robots
    if schedules.steps == 1:  # a plan of one step: the robots stand still for it
        q = schedules.ends(0).astype(float)[:, None, :] * scale
        return _envelope_chunk(robots, np.concatenate([q, q], axis=1), 0, 1.0)
    reach = 1.0
    for _, window in schedules.windows(moves=True):  # the longest move, scaled
        q = window.astype(float) * scale
        reach = max(reach, 1.0 + float(np.linalg.norm(np.diff(q, axis=1), axis=2).max(initial=0.0)))
    chunk = max(1, ENVELOPE_CHUNK // n)
    out: list[str] = []
    for start, window in schedules.windows(moves=True):
        q = window.astype(float) * scale
        for first in range(0, q.shape[1] - 1, chunk):
            last = min(q.shape[1] - 1, first + chunk)
            out += _envelope_chunk(robots, q[:, first : last + 1], start + first, reach)
            if len(out) >= MAX_LISTED:
                return out[:MAX_LISTED]
    return out[:MAX_LISTED]


def _envelope_chunk(robots, q, first: int, reach: float) -> list[str]:
    n, steps = q.shape[0], q.shape[1] - 1
    p0 = q[:, :-1].reshape(-1, 3)  # item = robot * steps + t
    p1 = q[:, 1:].reshape(-1, 3)
    mid = (p0 + p1) / 2
    # Two moves can come within 1 only if their midpoints are within 1 + half of each
    # move's length <= reach: with buckets of side reach, only neighbouring buckets.
    bucket = np.floor(mid / reach).astype(np.int64)
    bucket -= bucket.min(axis=0) - 1  # >= 1, so a neighbour is >= 0
    size = bucket.max(axis=0) + 2
    t = np.tile(np.arange(steps), n)
    key = ((t * size[0] + bucket[:, 0]) * size[1] + bucket[:, 1]) * size[2] + bucket[:, 2]
    order = np.argsort(key, kind="stable")
    ranked = key[order]
    found_a, found_b = [], []
    for offset in [(0, 0, 0), *_HALF]:
        code = (offset[0] * size[1] + offset[1]) * size[2] + offset[2]
        lo = np.searchsorted(ranked, ranked + code, "left")
        hi = np.searchsorted(ranked, ranked + code, "right")
        if code == 0:
            lo = np.arange(ranked.size) + 1  # later members of the same bucket only
        count = np.maximum(hi - lo, 0)
        total = int(count.sum())
        if total == 0:
            continue
        a = np.repeat(np.arange(ranked.size), count)
        start = np.repeat(lo - np.cumsum(count) + count, count)
        b = start + np.arange(total)
        found_a.append(order[a])
        found_b.append(order[b])
    if not found_a:
        return []
    a, b = np.concatenate(found_a), np.concatenate(found_b)
    d0 = p0[a] - p0[b]
    dd = (p1[a] - p1[b]) - d0
    denom = (dd * dd).sum(axis=1)
    s = np.clip(-(d0 * dd).sum(axis=1) / np.where(denom > 0, denom, 1.0), 0.0, 1.0)
    closest = d0 + s[:, None] * dd
    clearance = (closest * closest).sum(axis=1)
    bad = np.flatnonzero(clearance < 1.0 - 1e-9)
    bad = bad[np.argsort(a[bad] % steps, kind="stable")]
    out = []
    for k in bad[:MAX_LISTED]:
        i, j, step = int(a[k] // steps), int(b[k] // steps), int(a[k] % steps) + first
        out.append(
            f"t={step}->{step + 1}: {robots[i].name!r} and {robots[j].name!r} come inside the envelope "
            f"(clearance {clearance[k]:.3f} < 1)"
        )
    return out


def _check_bounds(plan, robots, blocked) -> list[str]:
    out = []
    if robots and all(r.path is not None for r in robots):
        seed_bound = max(len(r.path) - 1 for r in robots)
        if plan.lower_bound != seed_bound:
            out.append(f"lower_bound {plan.lower_bound} is not the longest chosen path {seed_bound}")
    elif plan.lower_bound > plan.makespan:
        out.append(f"lower_bound {plan.lower_bound} exceeds the makespan {plan.makespan}")
    total = getattr(plan, "lower_bound_sum", None)
    longest = getattr(plan, "lower_bound_makespan", None)
    if total is None and longest is None:
        return out
    if total is not None and total > plan.sum_of_costs:
        out.append(f"lower_bound_sum {total} exceeds the sum of costs {plan.sum_of_costs}")
    if longest is not None and longest > plan.makespan:
        out.append(f"lower_bound_makespan {longest} exceeds the makespan {plan.makespan}")
    if len(robots) * int((~blocked).sum()) > EXACT_BOUND_WORK:
        return out
    distances = [_distance(blocked, tuple(r.start), tuple(r.goal)) for r in robots]
    if total is not None and total != sum(distances):
        out.append(f"lower_bound_sum {total} is not the sum of shortest distances {sum(distances)}")
    if longest is not None and longest != max(distances):
        out.append(f"lower_bound_makespan {longest} is not the longest shortest distance {max(distances)}")
    return out


def _distance(blocked, start, goal) -> int:
    """Breadth-first search on the 4/6-connected free cells (the validator's own)."""
    if start == goal:
        return 0
    seen = {start}
    frontier = deque([(start, 0)])
    shape = blocked.shape
    while frontier:
        (x, y, z), d = frontier.popleft()
        for n in ((x + 1, y, z), (x - 1, y, z), (x, y + 1, z), (x, y - 1, z), (x, y, z + 1), (x, y, z - 1)):
            if n in seen or not (0 <= n[0] < shape[0] and 0 <= n[1] < shape[1] and 0 <= n[2] < shape[2]):
                continue
            if blocked[n]:
                continue
            if n == goal:
                return d + 1
            seen.add(n)
            frontier.append((n, d + 1))
    return -1
