"""The seed's drone instances with the default planner: ``plan`` with ``auto`` (time limit
20 s) on oval20 and random20, drones S[k] -> G[k], m = 4, under the seed's cell model (the
model of the thesis's code, so that the times compare; the envelope a user's drones get by
default is in bench_seed_hard.py, where some of these starts are too close for it). Per
instance the median of 5 runs of the time to the first plan and of the coordination search
(``solver.time_s``, its proof attempt included), and the whole ``plan`` call (candidate
paths, search, Pareto retime, validation). The original code's times are the thesis code's
on the same instances (measured earlier on this machine type; not rebuilt here).
Run alone with ``uv run --locked python bench/run.py seed``."""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

import paretoswarm as ps  # noqa: E402
from instances import THESIS_MAPS, thesis  # noqa: E402

CASES = [("oval20", n) for n in (4, 6, 8, 12, 16)] + [("random20", n) for n in (6, 8, 16)]
ORIGINAL = {("oval20", 4): "4.0–5.3 s", ("oval20", 6): "5.5–11.1 s", ("random20", 6): "8.8–9.5 s"}
REPEATS = 5


def case_row(name: str, n: int) -> dict:
    sc = thesis(name, n, 4, collision="cell")
    runs = []
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        p = ps.plan(sc, time_limit=20)
        runs.append((time.perf_counter() - t0, p))
    plan = runs[-1][1]
    s = plan.solver
    return {
        "instance": name,
        "n": n,
        "m": 4,
        "makespan": plan.makespan,
        "bound": s.get("lower_bound_all_combinations", ""),
        "proven": bool(s.get("proven_optimal")),
        "first_s": round(statistics.median(r[1].solver.get("first_plan_s", 0.0) for r in runs), 5),
        "solver_s": round(statistics.median(r[1].solver.get("time_s", 0.0) for r in runs), 5),
        "plan_s": round(statistics.median(r[0] for r in runs), 5),
        "original": ORIGINAL.get((name, n), ""),
    }


def run() -> list[dict]:
    if not THESIS_MAPS.exists():
        print(f"skipped the seed's instances: {THESIS_MAPS} is missing")
        return []
    rows = []
    for name, n in CASES:
        rows.append(case_row(name, n))
        print(rows[-1], flush=True)
    return rows
