"""The MAPF planner (LaCAM* with PIBT, then large-neighbourhood search) on the MovingAI
instances of the scaling targets, 10 s each, through the native binding.

Each instance runs in a child process so that its peak memory (max RSS) is its own.
`python bench/bench_mapf.py` prints the table and writes bench/results/mapf.csv;
`run()` returns the rows for bench/run.py.
"""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
import time
from pathlib import Path

DATA = Path(__file__).resolve().parents[1] / "tests" / "data" / "movingai"
RESULTS = Path(__file__).parent / "results"
TIME_LIMIT = 10.0
# Crazyflie downwash envelope on 0.2 m cells (the scenario defaults: 0.15 m sideways, 0.30 m in z).
DRONE = ((0.2, 0.2, 0.2), (0.15, 0.15, 0.30))

# (map, scenario, agents, collision)
INSTANCES = [
    *[("random-32-32-20.map", "random-32-32-20-random-1.scen", n, "cell") for n in (50, 100, 200, 300, 400)],
    *[("warehouse-10-20-10-2-1.map", "warehouse-10-20-10-2-1-random-1.scen", n, "cell") for n in (200, 1000)],
    *[("warehouse-20-40-10-2-2.map", "warehouse-20-40-10-2-2-seeded-1.scen", n, "cell") for n in (1000, 2000)],
    ("3d/Simple.3dmap", "3d/Simple-mapf-1.3dscen", 1000, "cell"),
    *[("3d/Simple.3dmap", "3d/Simple-mapf-1.3dscen", n, "envelope") for n in (200, 500, 1000)],
]


# Rows read for the envelope model, of which the first `agents` apart from each other are kept.
ENVELOPE_ROWS = 2000


def apart(starts, goals, agents, cell, radii):
    """The first `agents` rows whose start and goal are outside the envelope of every
    earlier kept row's (MovingAI's rows stack robots one cell apart in z, inside the
    downwash): the envelope instance is the cell instance thinned to robots that can
    stand where the scenario puts them."""
    reach = [int(radii[k] / cell[k]) + 1 for k in range(3)]
    offsets = [
        (dx, dy, dz)
        for dx in range(-reach[0], reach[0] + 1)
        for dy in range(-reach[1], reach[1] + 1)
        for dz in range(-reach[2], reach[2] + 1)
        if sum((d * cell[k] / radii[k]) ** 2 for k, d in enumerate((dx, dy, dz))) < 1 - 1e-9
    ]
    taken_s, taken_g, keep = set(), set(), []
    for s, g in zip(starts, goals, strict=True):
        near = lambda c, taken: any((c[0] + o[0], c[1] + o[1], c[2] + o[2]) in taken for o in offsets)  # noqa: E731
        if near(s, taken_s) or near(g, taken_g):
            continue
        taken_s.add(s)
        taken_g.add(g)
        keep.append((s, g))
        if len(keep) == agents:
            break
    if len(keep) < agents:
        raise ValueError(f"only {len(keep)} rows are apart under the envelope")
    return [s for s, _ in keep], [g for _, g in keep]


def one(map_name: str, scen: str, agents: int, collision: str, time_limit: float, seed: int = 0) -> dict:
    """Plan one instance in this process; the measured figures as a dict."""
    from paretoswarm import _core
    from paretoswarm.formats import scenario_from_movingai

    envelope = DRONE if collision == "envelope" else None
    rows = ENVELOPE_ROWS if envelope else agents
    scenario = scenario_from_movingai(DATA / map_name, DATA / scen, rows)
    grid = scenario.world.grid
    starts = [tuple(int(v) for v in r.start) for r in scenario.robots]
    goals = [tuple(int(v) for v in r.goal) for r in scenario.robots]
    if envelope:
        starts, goals = apart(starts, goals, agents, *envelope)
    t0 = time.perf_counter()
    try:
        r = _core.solve_mapf(
            grid, starts, goals, collision=collision, envelope=envelope, stop=_core.Stop(time_limit), seed=seed
        )
    except Exception as e:  # a row that says what happened, not a crashed benchmark
        return {"solved": False, "error": f"{type(e).__name__}: {e}", "total_s": time.perf_counter() - t0}
    total = time.perf_counter() - t0
    s = r["stats"]
    return {
        "solved": True,
        "first_s": s["first_solution_s"],
        "total_s": total,
        "makespan": r["makespan"],
        "soc": r["sum_of_costs"],
        "lb_sum": r["lower_bound_sum"],
        "lb_max": r["lower_bound_max"],
        "nodes": s["nodes"],
        "refinements": f"{s['refinements_accepted']}/{s['refinements_tried']}",
    }


def measure(map_name: str, scen: str, agents: int, collision: str, time_limit: float = TIME_LIMIT) -> dict:
    """One instance in a child process, with its peak RSS."""
    args = [sys.executable, __file__, "--one", map_name, scen, str(agents), collision, str(time_limit)]
    child = subprocess.Popen(args, stdout=subprocess.PIPE, text=True)
    out = child.stdout.read()
    _, status, usage = os.wait4(child.pid, 0)
    child.returncode = os.waitstatus_to_exitcode(status)
    try:
        result = json.loads(out.strip().splitlines()[-1])
    except (ValueError, IndexError):
        result = {"solved": False, "error": f"child exited with {child.returncode}"}
    row = {"map": Path(map_name).stem, "N": agents, "collision": collision, "solved": result["solved"]}
    if result["solved"]:
        row.update(
            first_s=round(result["first_s"], 3),
            total_s=round(result["total_s"], 2),
            makespan=result["makespan"],
            soc=result["soc"],
            lb_sum=result["lb_sum"],
            lb_max=result["lb_max"],
            soc_ratio=round(result["soc"] / max(result["lb_sum"], 1), 3),
            makespan_ratio=round(result["makespan"] / max(result["lb_max"], 1), 3),
            nodes=result["nodes"],
            refinements=result["refinements"],
        )
    else:
        row.update(error=result.get("error", ""))
    row["peak_rss_mb"] = round(usage.ru_maxrss / 1024)
    return row


def run() -> list[dict]:
    return [measure(*inst) for inst in INSTANCES]


def main() -> None:
    if len(sys.argv) > 1 and sys.argv[1] == "--one":
        map_name, scen, agents, collision, limit = sys.argv[2:7]
        print(json.dumps(one(map_name, scen, int(agents), collision, float(limit))))
        return
    sys.path.insert(0, str(Path(__file__).parent))
    from paretoswarm.sweep.machine import machine

    only = sys.argv[1:]
    rows = []
    for inst in INSTANCES:
        if only and not any(o in f"{inst[0]}:{inst[2]}:{inst[3]}" for o in only):
            continue
        row = measure(*inst)
        print(row, flush=True)
        rows.append(row)
    keys = []
    for row in rows:
        keys += [k for k in row if k not in keys]
    RESULTS.mkdir(exist_ok=True)
    path = RESULTS / "mapf.csv"
    tmp = path.with_suffix(".tmp")
    with tmp.open("w", newline="") as f:
        f.write(f"# {machine()}, time limit {TIME_LIMIT} s\n")
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    tmp.replace(path)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
