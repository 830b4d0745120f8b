"""The independent plan validator. It reads only the plan and the world's occupancy and
shares no code with the planner (no import of the core or the solvers): a plan passes
only if it is right by this module's own reading of the model.

Checks: every path is a chain of free, in-bounds, 6-adjacent cells from start to goal;
every schedule step stays on the robot's path with an index change of at most 1; no two
robots share a cell (vertex), exchange cells (swap) or, with ``strict``, enter a cell
another robot is leaving (following); reported arrivals, makespan, sum of costs and
lower bound are right.
"""

from __future__ import annotations

import numpy as np


def validate_plan(plan, blocked: np.ndarray) -> list[str]:
    """Problems found in ``plan`` (a `Plan`) on the occupancy ``blocked[x, y, z]``; empty
    when the plan is valid."""
    problems: list[str] = []
    blocked = np.asarray(blocked, dtype=bool)
    horizon = plan.makespan + 1
    for r in plan.robots:
        problems += _check_robot(r, blocked, horizon)
    if problems:
        return problems
    problems += _check_conflicts(plan.robots, horizon, strict=plan.collision == "strict")
    arrivals = [r.arrival for r in plan.robots]
    if plan.robots and plan.makespan != max(arrivals):
        problems.append(f"makespan {plan.makespan} is not the last arrival {max(arrivals)}")
    if plan.sum_of_costs != sum(arrivals):
        problems.append(f"sum_of_costs {plan.sum_of_costs} is not the sum of arrivals {sum(arrivals)}")
    bound = max((len(r.path) - 1 for r in plan.robots), default=0)
    if plan.lower_bound != bound:
        problems.append(f"lower_bound {plan.lower_bound} is not the longest chosen path {bound}")
    return problems


def _free(blocked, cell) -> bool:
    if len(cell) != 3 or not all(0 <= c < d for c, d in zip(cell, blocked.shape, strict=True)):
        return False
    return not blocked[tuple(cell)]


def _check_robot(r, blocked, horizon) -> list[str]:
    out = []
    who = f"robot {r.name!r}"
    if not r.path or tuple(r.path[0]) != tuple(r.start) or tuple(r.path[-1]) != tuple(r.goal):
        return [f"{who}: its path does not run from its start to its goal"]
    for k, cell in enumerate(r.path):
        if not _free(blocked, cell):
            out.append(f"{who}: path cell {k} {tuple(cell)} is out of bounds or blocked")
        if k and sum(abs(a - b) for a, b in zip(cell, r.path[k - 1], strict=False)) != 1:
            out.append(f"{who}: path cells {k - 1} and {k} are not neighbours")
    if len(set(map(tuple, r.path))) != len(r.path):
        out.append(f"{who}: its path visits a cell twice")
    if len(r.schedule) != horizon:
        out.append(f"{who}: schedule has {len(r.schedule)} steps, expected makespan + 1 = {horizon}")
    if out:
        return out
    position = {tuple(c): k for k, c in enumerate(r.path)}
    index = 0
    for t, cell in enumerate(r.schedule):
        k = position.get(tuple(cell))
        if k is None or abs(k - index) > 1 or (t == 0 and k != 0):
            out.append(f"{who}: at t={t} cell {tuple(cell)} is not on its path next to index {index}")
            return out
        index = k
    if index != len(r.path) - 1:
        out.append(f"{who}: does not end at its goal")
    last_away = max((t for t, c in enumerate(r.schedule) if tuple(c) != tuple(r.goal)), default=-1)
    if r.arrival != last_away + 1:
        out.append(f"{who}: reported arrival {r.arrival}, but it stays at its goal from t={last_away + 1}")
    return out


def _check_conflicts(robots, horizon, strict: bool) -> list[str]:
    out = []
    for t in range(horizon):
        occupied: dict[tuple, str] = {}
        for r in robots:
            cell = tuple(r.schedule[t])
            if cell in occupied:
                out.append(f"t={t}: {occupied[cell]!r} and {r.name!r} are both in {cell}")
            occupied[cell] = r.name
        if t == 0:
            continue
        before = {tuple(r.schedule[t - 1]): r for r in robots}
        for r in robots:
            src, dst = tuple(r.schedule[t - 1]), tuple(r.schedule[t])
            other = before.get(dst)
            if src == dst or other is None or other is r:
                continue
            other_dst = tuple(other.schedule[t])
            if other_dst == src:
                if r.name < other.name:
                    out.append(f"t={t - 1}->{t}: {r.name!r} and {other.name!r} swap cells {src} and {dst}")
            elif strict and other_dst != dst:
                out.append(f"t={t - 1}->{t}: {r.name!r} enters {dst} while {other.name!r} leaves it (strict)")
    return out
