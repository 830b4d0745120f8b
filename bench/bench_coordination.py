"""Coordination benchmarks: the thesis's drone instances for n = 2..6 and
m = 1..4, the targets, and the first N rows of MovingAI scenarios, run as sweeps
(bench/specs/coordination*.yaml, movingai.yaml); every plan is checked by the independent
validator (`paretoswarm.plan` does that before returning).

Times are of the coordination alone (the plan's ``solver.time_s``; candidate paths
excluded): `time_s` to the end of the search, `first_s` to the first plan found; medians
over the spec's repetitions (seeds, which do not change these instances). The crossing row
is not a sweep: its two paths are given, not searched, so it times the core directly.
"""

from __future__ import annotations

import statistics
import time
from collections import defaultdict

import numpy as np
import paretoswarm as ps
from paretoswarm import _core

# The original code's results on these instances (m = 4, measured with the thesis's code).
REFERENCE = {("oval20", 4): (50, 5.3), ("oval20", 6): (54, 11.1), ("random20", 6): (43, 9.5)}
SPECS = ("coordination-targets", "coordination-16", "coordination", "movingai")
KEYS = ["makespan", "lower_bound", "proven", "soc", "nodes", "evaluated", "combinations", "solvers"]
KEYS += ["first_s", "time_s", "error"]


def row(name: str, n: int, m: int, solver: str, result: dict) -> dict:
    base = {"instance": name, "n": n, "m": m, "solver": solver}
    return base | {k: result.get(k, "") for k in KEYS}


def from_runs(group: list[dict]) -> dict:
    """One table row from the repetitions of one (instance, m, solver) of a sweep."""
    ok = [r for r in group if r["status"] == "ok"]
    if not ok:
        first = group[0]
        return {"error": (first.get("message") or first["status"])[:70]}
    r = ok[0]
    m = (r.get("solver_paths_per_robot") or 0) or ""
    return {
        "makespan": r["makespan"],
        "lower_bound": r["solver_lower_bound_all_combinations"],
        "proven": r["solver_proven_optimal"],
        "soc": r["sum_of_costs"],
        "nodes": r["solver_expanded"],
        "evaluated": r["solver_combinations_evaluated"],
        "combinations": f"{m}^{r['robots']}",
        "solvers": r["solver_solvers_used"],
        "first_s": round(statistics.median(x["solver_first_plan_s"] for x in ok), 5),
        "time_s": round(statistics.median(x["solver_time_s"] for x in ok), 5),
    }


def sweep_rows(table: list[dict], spec: str) -> list[dict]:
    import json

    groups = defaultdict(list)
    for r in table:
        m = json.loads(r["options"]).get("paths")
        if r["source"] == "scenario":  # NAME-N-drones
            name, n = r["instance"].split("-")[0], int(r["instance"].split("-")[1])
        else:
            name, n = r["instance"].split(" ")[0], r["agents"]
        groups[(name, n, m, r["solver"])].append(r)
    rows = []
    for (name, n, m, solver), group in sorted(groups.items()):
        label = name
        if spec == "coordination-targets" or (spec == "coordination" and (name, n) in REFERENCE and m == 4):
            ref = REFERENCE.get((name, n))
            label = f"{name} (ref {ref[0]} in {ref[1]} s)" if ref else name
        if solver == "exact" and group[0]["time_limit"] != 20:
            solver = f"exact, {group[0]['time_limit']:g} s"
        rows.append(row(label, n, m, solver, from_runs(group)))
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
        out = _core.coordinate(grid, [[a], [b]], ["a", "b"], solver="exact")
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


def run(tables: dict[str, list[dict]]) -> list[dict]:
    """The table from the sweeps' results (``tables[spec]``: that spec's runs)."""
    rows = sweep_rows(tables["coordination-targets"], "coordination-targets")
    rows += sweep_rows(tables["coordination-16"], "coordination-16") + [crossing_row()]
    rows += sweep_rows(tables["coordination"], "coordination") + sweep_rows(tables["movingai"], "movingai")
    return rows
