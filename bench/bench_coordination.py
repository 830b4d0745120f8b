"""Coordination benchmarks (issue #3): the thesis's drone instances for n = 2..6 and
m = 1..4, the issue's targets, and the first N rows of MovingAI scenarios. Every plan is
checked by the independent validator (`paretoswarm.plan` does that before returning).

Times are medians over repeated runs of the coordination alone (candidate paths are
searched once per instance, outside the timing): `time_s` to the end of the search,
`first_s` to the first plan found.
"""

from __future__ import annotations

import statistics
import time

import numpy as np
import paretoswarm as ps
from instances import MOVINGAI, THESIS_MAPS, movingai, thesis
from paretoswarm.api import candidate_paths

# The original code's results on the instances (m = 4, measured by the issue).
REFERENCE = {("oval20", 4): (50, 5.3), ("oval20", 6): (54, 11.1), ("random20", 6): (43, 9.5)}
TIME_LIMIT = 20.0


def coordinate(scenario, found, solver: str, time_limit: float = TIME_LIMIT) -> dict:
    names = scenario.names
    cands = [found.paths[n] for n in names]
    t0 = time.perf_counter()
    out = scenario.world.grid.coordinate(cands, names, solver=solver, time_limit=time_limit)
    out["time_s"] = time.perf_counter() - t0
    return out


def measure(scenario, solver: str, paths: int, time_limit: float = TIME_LIMIT) -> dict:
    """One validated `paretoswarm.plan` run, then (when it took under a second) two more
    runs of the coordination alone; times are the median."""
    try:
        t0 = time.perf_counter()
        plan = ps.plan(scenario, solver=solver, paths=paths, time_limit=time_limit)
        first_total = time.perf_counter() - t0
    except ps.ParetoswarmError as e:
        return {"error": f"{type(e).__name__}: {e}"[:70]}
    s = plan.solver
    times, firsts = [s["time_s"]], [s["first_plan_s"]]
    if first_total < 1.0:
        found = candidate_paths(scenario, paths=paths)
        for _ in range(2):
            out = coordinate(scenario, found, solver, time_limit)
            times.append(out["time_s"])
            firsts.append(out["first_plan_s"])
    return {
        "makespan": plan.makespan,
        "lower_bound": s["lower_bound_all_combinations"],
        "proven": s["proven_optimal"],
        "soc": plan.sum_of_costs,
        "nodes": s["expanded"],
        "evaluated": s["combinations_evaluated"],
        "combinations": f"{paths}^{len(scenario.robots)}",
        "solvers": "+".join(s["solvers_used"]),
        "first_s": round(statistics.median(firsts), 5),
        "time_s": round(statistics.median(times), 5),
    }


def row(name: str, n: int, m: int, solver: str, result: dict) -> dict:
    base = {"instance": name, "n": n, "m": m, "solver": solver}
    keys = ["makespan", "lower_bound", "proven", "soc", "nodes", "evaluated", "combinations", "solvers"]
    keys += ["first_s", "time_s", "error"]
    return base | {k: result.get(k, "") for k in keys}


def thesis_rows() -> list[dict]:
    rows = []
    for map_name in ("random20", "oval20"):
        for n in range(2, 7):
            for m in range(1, 5):
                rows.append(row(map_name, n, m, "auto", measure(thesis(map_name, n, m), "auto", m)))
    return rows


def crossing_paths(length: int = 2000, crossings: int = 10):
    """Robot a runs along row y = 1 of a 3-row corridor; robot b runs the other way,
    alternating between rows 0 and 2 and crossing row 1 `crossings` times."""
    a = [(x, 1, 0) for x in range(length)]
    b, y = [], 0
    gap = length // crossings
    for x in reversed(range(length - 2 * crossings)):
        b.append((x, y, 0))
        if x % gap == gap // 2:
            b.append((x, 1, 0))
            y = 2 - y
            b.append((x, y, 0))
    return a, b


def crossing_row() -> dict:
    a, b = crossing_paths()
    world = ps.World(np.zeros((2000, 3, 1), dtype=bool))
    grid = world.grid
    crossings = sum(1 for c in b if c[1] == 1)
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        out = grid.coordinate([[a], [b]], ["a", "b"], solver="exact")
        times.append(time.perf_counter() - t0)
    result = {
        "makespan": out["makespan"],
        "lower_bound": out["lower_bound_all_combinations"],
        "proven": out["proven_optimal"],
        "soc": out["sum_of_costs"],
        "nodes": out["expanded"],
        "evaluated": 1,
        "combinations": "1",
        "solvers": "+".join(out["solvers_used"]),
        "first_s": round(statistics.median(times), 5),
        "time_s": round(statistics.median(times), 5),
    }
    return row(f"crossing: {len(a)} and {len(b)} cells with {crossings} crossings", 2, 1, "exact", result)


def target_rows() -> list[dict]:
    rows = []
    for (map_name, n), (ref_makespan, ref_s) in REFERENCE.items():
        result = measure(thesis(map_name, n, 4), "auto", 4)
        rows.append(row(f"{map_name} (ref {ref_makespan} in {ref_s} s)", n, 4, "auto", result))
    rows.append(row("oval20", 8, 4, "auto", measure(thesis("oval20", 8, 4), "auto", 4)))
    rows.append(row("oval20", 8, 4, "exact", measure(thesis("oval20", 8, 4), "exact", 4, time_limit=30.0)))
    rows.append(crossing_row())
    rows.append(row("random20", 16, 3, "auto", measure(thesis("random20", 16, 3), "auto", 3)))
    return rows


def movingai_rows() -> list[dict]:
    rows = []
    for map_name in ("random-32-32-20", "warehouse-10-20-10-2-1"):
        for agents in (10, 20, 50, 100):
            scenario = movingai(map_name, agents, paths=4)
            rows.append(row(map_name, agents, 4, "auto", measure(scenario, "auto", 4)))
    return rows


def run() -> list[dict]:
    rows = []
    if THESIS_MAPS.exists():
        rows += target_rows() + thesis_rows()
    else:
        print(f"skipped thesis instances: {THESIS_MAPS} is missing")
        rows.append(crossing_row())
    if MOVINGAI.exists():
        rows += movingai_rows()
    else:
        print(f"skipped MovingAI instances: {MOVINGAI} is missing")
    return rows
