"""The action dependency graph of a plan (Hönig et al., "Persistent and Robust Execution of
MAPF Schedules in Warehouses", RA-L 2019): execute a timed plan without a clock.

Every robot's schedule, waits dropped, is a chain of *visits* (a cell, from the step it
arrives to the step it leaves) joined by *moves* (one cell along one axis). A move may
start when the robot's previous move is done (type 1 in the paper) and when every robot
that, earlier in the plan, visited a cell *conflicting* with the one this move enters has
finished its move out of it (type 2). Conflicting cells are the same cell under the cell
and strict models and cells whose centres lie within the envelope (grown by the margin)
under the envelope model — the plan never holds two robots in such cells at one step, so
visits of conflicting cells are ordered in plan time, and the graph keeps that order
whatever the delays.

Only the latest earlier visit of each conflicting cell becomes an edge: the ones before it
are implied (that visitor waited for them in turn), which keeps the graph near-linear,
O(visits · cells in the envelope).

Why executing it is safe (the continuous part): a robot *holds* the cells of its current
move (or the cell it waits in), and the edges keep two robots from holding conflicting
cells at once. Moves are unit steps along an axis between cell centres; for two such
segments the closest approach of any two points on them, measured in the (axis-aligned)
envelope metric, is reached at a pair of their end cells — per axis the offset is an
integer number of cells plus at most one move of either robot — so no two robots come
inside the envelope, at any relative timing.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InvalidInputError
from ..plan import Plan

ADG_FORMAT = "paretoswarm.adg/1"


@dataclass(frozen=True)
class ADG:
    """Moves of every robot and the dependencies between them.

    ``cells[r]``: robot r's visited cells (grid indices, shape (visits, 3)); its move k goes
    from ``cells[r][k]`` to ``cells[r][k + 1]`` and starts in the plan at step
    ``plan_start[r][k]``. ``move_offset[r]`` numbers moves globally (move k of robot r is
    node ``move_offset[r] + k``); ``edges`` (shape (E, 2)) holds (before, after) pairs of
    global move numbers across robots (type 2); type-1 order is implicit.
    """

    names: list[str]
    cells: list[np.ndarray]
    plan_start: list[np.ndarray]
    move_offset: np.ndarray
    edges: np.ndarray
    cell_size: tuple[float, float, float]
    origin: tuple[float, float, float]
    #: the conflict relation's radii (m) in x/y and z, or None for the cell relation
    radii: tuple[float, float] | None

    @property
    def moves(self) -> int:
        return int(self.move_offset[-1])

    def robot_of(self, node: np.ndarray | int) -> np.ndarray:
        return np.searchsorted(self.move_offset, node, side="right") - 1

    def dependencies(self) -> list[np.ndarray]:
        """Per global move, the global moves it waits for across robots (sorted)."""
        order = np.argsort(self.edges[:, 1], kind="stable") if len(self.edges) else np.zeros(0, int)
        after = self.edges[order, 1]
        before = self.edges[order, 0]
        bounds = np.searchsorted(after, np.arange(self.moves + 1))
        return [before[bounds[m] : bounds[m + 1]] for m in range(self.moves)]

    def to_json(self) -> dict:
        return {
            "format": ADG_FORMAT,
            "cell_size": list(self.cell_size),
            "origin": list(self.origin),
            "conflict": "envelope" if self.radii else "cell",
            "radii": list(self.radii) if self.radii else None,
            "robots": [
                {
                    "name": name,
                    "cells": self.cells[r].tolist(),
                    "plan_start": self.plan_start[r].tolist(),
                    "first_move": int(self.move_offset[r]),
                }
                for r, name in enumerate(self.names)
            ],
            "moves": self.moves,
            "dependencies": self.edges.tolist(),
        }

    def save(self, path: str | Path) -> None:
        Path(path).write_text(json.dumps(self.to_json()) + "\n", encoding="utf-8")


def conflict_offsets(cell_size, radii: tuple[float, float] | None) -> np.ndarray:
    """Cell offsets (shape (n, 3), the zero offset first) whose centres lie strictly inside
    the ellipsoid of ``radii`` (metres); only the zero offset without radii."""
    if radii is None:
        return np.zeros((1, 3), dtype=np.int64)
    r = np.array([radii[0], radii[0], radii[1]], dtype=float)
    cell = np.asarray(cell_size, dtype=float)
    reach = np.ceil(r / cell).astype(int)
    grid = np.stack(np.meshgrid(*(np.arange(-k, k + 1) for k in reach), indexing="ij"), axis=-1).reshape(-1, 3)
    inside = (((grid * cell) / r) ** 2).sum(axis=1) < 1.0 - 1e-9
    grid = grid[inside]
    return grid[np.argsort(np.abs(grid).sum(axis=1), kind="stable")]


def conflict_radii(plan: Plan, margin: float = 0.0) -> tuple[float, float] | None:
    """The radii (m) of the plan's conflict relation: its envelope grown by ``margin`` under
    the envelope model, none (same cell) otherwise."""
    if plan.collision != "envelope":
        return None
    rxy, rz = plan.envelope
    return (rxy + margin, rz + margin)


def build_adg(plan: Plan, margin: float = 0.0) -> ADG:
    """The action dependency graph of ``plan`` (read through its schedules only)."""
    if not plan.robots:
        raise InvalidInputError("the plan has no robots")
    radii = conflict_radii(plan, margin)
    names, cells, starts, arrive, leave, robot_of, visit_of = [], [], [], [], [], [], []
    offsets = [0]
    for r, robot in enumerate(plan.robots):
        s = np.asarray(robot.schedule, dtype=np.int64).reshape(-1, 3)
        if len(s) == 0:
            raise InvalidInputError(f"robot {robot.name!r} has an empty schedule")
        changed = np.flatnonzero(np.any(s[1:] != s[:-1], axis=1)) + 1  # steps a new cell is reached
        if np.any(np.abs(s[changed] - s[changed - 1]).sum(axis=1) != 1):
            raise InvalidInputError(f"robot {robot.name!r}: its schedule moves by more than one cell in a step")
        first = np.concatenate([[0], changed])  # arrival step of each visit
        last = np.concatenate([changed - 1, [len(s) - 1]])  # step it leaves at (last step there)
        names.append(robot.name)
        cells.append(s[first])
        starts.append(changed - 1)
        arrive.append(first)
        leave.append(last)
        robot_of.append(np.full(len(first), r))
        visit_of.append(np.arange(len(first)))
        offsets.append(offsets[-1] + len(changed))
    move_offset = np.array(offsets, dtype=np.int64)
    visit_cells = np.concatenate(cells)
    arrive_all, leave_all = np.concatenate(arrive), np.concatenate(leave)
    robot_all, k_all = np.concatenate(robot_of), np.concatenate(visit_of)
    edges = _type2_edges(visit_cells, arrive_all, leave_all, robot_all, k_all, move_offset, radii, plan.cell_size)
    return ADG(names, cells, starts, move_offset, edges, tuple(plan.cell_size), tuple(plan.origin), radii)


def _type2_edges(cells, arrive, leave, robot, k, move_offset, radii, cell_size) -> np.ndarray:
    """For every visit reached by a move, and every cell conflicting with its cell: the
    latest visit of that cell that ended before, by another robot — its move out must be
    done first. Found by one sort and a binary search per offset."""
    lo = cells.min(axis=0) - 8
    span = cells.max(axis=0) + 8 - lo + 1
    flat = _flat(cells - lo, span)
    horizon = int(leave.max()) + 2
    key = flat * horizon + leave
    order = np.argsort(key, kind="stable")
    sorted_key = key[order]
    entered = np.flatnonzero(k > 0)  # visits reached by a move
    out = []
    for offset in conflict_offsets(cell_size, radii):
        other = cells[entered] + offset
        inside = np.all((other - lo >= 0) & (other - lo < span), axis=1)
        q = entered[inside]
        query = _flat(other[inside] - lo, span) * horizon + (arrive[q] - 1)
        hit = np.searchsorted(sorted_key, query, side="right") - 1
        ok = hit >= 0
        cand = order[np.where(ok, hit, 0)]
        ok &= (sorted_key[np.where(ok, hit, 0)] // horizon) == (query // horizon)
        ok &= robot[cand] != robot[q]
        cand, q = cand[ok], q[ok]
        last_visit = (move_offset[robot[cand] + 1] - move_offset[robot[cand]]) == k[cand]
        if np.any(last_visit):
            raise InvalidInputError("the plan sends a robot into a cell that conflicts with another robot's goal")
        before = move_offset[robot[cand]] + k[cand]  # the earlier visitor's move out
        after = move_offset[robot[q]] + k[q] - 1  # this visitor's move in
        out.append(np.stack([before, after], axis=1))
    edges = np.unique(np.concatenate(out), axis=0) if out else np.zeros((0, 2), np.int64)
    return edges.astype(np.int64)


def _flat(c: np.ndarray, span: np.ndarray) -> np.ndarray:
    return (c[:, 0] * span[1] + c[:, 1]) * span[2] + c[:, 2]


def check_acyclic(adg: ADG) -> None:
    """Raise when the graph has a cycle (a rotation of robots that each wait for the next:
    executing it would deadlock); Kahn's algorithm over type-1 and type-2 edges."""
    n = adg.moves
    robot = adg.robot_of(np.arange(n))
    chain_src = np.arange(n)[:-1][robot[:-1] == robot[1:]] if n > 1 else np.zeros(0, int)
    src = np.concatenate([adg.edges[:, 0], chain_src])
    dst = np.concatenate([adg.edges[:, 1], chain_src + 1])
    indegree = np.bincount(dst, minlength=n)
    order = np.argsort(src, kind="stable")
    src, dst = src[order], dst[order]
    bounds = np.searchsorted(src, np.arange(n + 1))
    ready = list(np.flatnonzero(indegree == 0))
    seen = 0
    while ready:
        m = ready.pop()
        seen += 1
        for d in dst[bounds[m] : bounds[m + 1]]:
            indegree[d] -= 1
            if indegree[d] == 0:
                ready.append(d)
    if seen < n:
        stuck = np.flatnonzero(indegree > 0)[:3]
        who = ", ".join(f"{adg.names[adg.robot_of(m)]} move {m - adg.move_offset[adg.robot_of(m)]}" for m in stuck)
        raise InvalidInputError(
            f"the plan's moves wait for each other in a cycle (a rotation: {who}, ...); "
            "it cannot be executed without a shared clock"
        )
