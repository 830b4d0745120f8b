"""The seed's method on its hard cases: drones on both faces of oval20 (y = 1 and y = 25)
swapping sides through the wall's one hole, 4 to 16 drones, half from each face; and the
seed's own drone instances (bench/instances.py) on oval20, random20 and the doughnut's map
for the same fleet sizes. Each with the fleet ``plan`` uses with no flags (drones: the
envelope model with the default margin) and with the cell model.

Per case, the median of REPEATS runs of ``ps.plan`` at the default time limit (what a user
gets from ``paretoswarm plan`` with no flags): the time to the first plan
(``solver.first_plan_s``, from the start of the coordination search), the whole call
(candidate paths, search, Pareto retime, validation), and the makespan, the lower bound
over all combinations and whether it is proven (those of the last run; they do not depend
on the machine except where the time runs out).

Run alone with ``uv run --locked python bench/run.py seed_hard`` (REPEATS from the
environment variable BENCH_REPEATS, default 3).
"""

from __future__ import annotations

import os
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

import paretoswarm as ps  # noqa: E402
from instances import THESIS_MAPS, thesis  # noqa: E402
from paretoswarm import load_map  # noqa: E402
from paretoswarm.errors import ParetoswarmError  # noqa: E402
from paretoswarm.request import Request  # noqa: E402
from paretoswarm.scenario import Robot, make_scenario  # noqa: E402

SIZES = (4, 8, 12, 16)
REPEATS = int(os.environ.get("BENCH_REPEATS", "3"))
#: (x, z) on a face of oval20, in the order drones are added. Drones from face y = 1 start
#: at FROM_LOW[k] and those from face y = 25 at FROM_HIGH[k]; each flies to the mirror cell
#: (14 - x, 6 - z) on the other face. Both lists are closed under the mirror and disjoint,
#: so no goal is another drone's start, and their cells are 2 apart in x or 3 in z: no two
#: conflict under the default envelope (0.31 m across, 0.46 m high, on 0.2 x 0.17 m cells).
FROM_LOW = [(1, 0), (13, 6), (13, 0), (1, 6), (5, 0), (9, 6), (9, 0), (5, 6)]
FROM_HIGH = [(3, 0), (11, 6), (11, 0), (3, 6), (7, 0), (7, 6), (1, 3), (13, 3)]
#: Fleets: what `plan` chooses for drones with no flags, and the seed's cell model.
FLEETS = {"default": {}, "cell": {"collision": "cell"}}


def swap_scenario(n: int, paths: int = 4, **fleet):
    """n drones (n even, at most 16) on oval20: drone 2k from face y = 1 and drone 2k + 1
    from face y = 25, to the mirror cell on the other face; every
    path passes the wall's one hole at (7, 13, 3)."""
    if n % 2 or not 0 < n <= 2 * len(FROM_LOW):
        raise ValueError(f"swap_scenario takes an even number of drones up to {2 * len(FROM_LOW)}, not {n}")
    source = THESIS_MAPS / "oval20.map"
    world = load_map(source)
    robots = []
    for k in range(n):
        (x, z), y, other = (FROM_LOW[k // 2], 1, 25) if k % 2 == 0 else (FROM_HIGH[k // 2], 25, 1)
        robots.append(Robot(f"d{k}", (x, y, z), (14 - x, other, 6 - z)))
    return make_scenario(world, robots, request=Request(paths=paths), source=str(source), **fleet)


def doughnut_scenario(n: int, **fleet):
    """The seed's drone instances on the doughnut map (the demo's 9 x 13 x 3 room), m = 4."""
    from paretoswarm.examples import example_path

    world = load_map(example_path("doughnut.map"))
    dims = world.dims
    robots, taken_s, taken_g = [], set(), set()
    from instances import nearest_free

    for k in range(n):
        # the demo's four drones, then the remaining corners and edges of the two halves
        x = (1, dims[0] - 2, (dims[0] - 1) // 2)[k % 3]
        z = (0, dims[2] - 1)[(k // 3) % 2]
        side = (k // 6) % 2
        s = nearest_free(world, (x, 1 + side, z), taken_s)
        g = nearest_free(world, (dims[0] - 1 - x, dims[1] - 2 - side, dims[2] - 1 - z), taken_g)
        taken_s.add(s)
        taken_g.add(g)
        robots.append(Robot(f"d{k}", s, g))
    return make_scenario(world, robots, request=Request(paths=4), source=str(example_path("doughnut.map")), **fleet)


def instances():
    """(family, n, fleet name, scenario maker) of every case."""
    for n in SIZES:
        for fleet in FLEETS:
            yield "oval20 swap", n, fleet, lambda n=n, f=fleet: swap_scenario(n, **FLEETS[f])
    for name in ("oval20", "random20"):
        for n in SIZES:
            for fleet in FLEETS:
                yield f"{name} seed", n, fleet, lambda name=name, n=n, f=fleet: thesis(name, n, 4, **FLEETS[f])
    for n in SIZES:
        for fleet in FLEETS:
            yield "doughnut", n, fleet, lambda n=n, f=fleet: doughnut_scenario(n, **FLEETS[f])


def measure(scenario) -> dict:
    """The medians of REPEATS runs of ``ps.plan`` at the default time limit (or the first
    run's error: some added drones start too close for the default envelope)."""
    runs = []
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        try:
            p = ps.plan(scenario)
        except ParetoswarmError as e:
            blank = dict.fromkeys(("first_s", "plan_s", "plan_s_max", "makespan", "bound", "proven", "ran"), "")
            return blank | {"plan_s": round(time.perf_counter() - t0, 4), "error": str(e)[:90]}
        runs.append((time.perf_counter() - t0, p))
    plan = runs[-1][1]
    s = plan.solver
    return {
        "first_s": round(statistics.median(r[1].solver.get("first_plan_s", 0.0) for r in runs), 4),
        "plan_s": round(statistics.median(r[0] for r in runs), 4),
        "plan_s_max": round(max(r[0] for r in runs), 4),
        "makespan": plan.makespan,
        "bound": s.get("lower_bound_all_combinations", ""),
        "proven": bool(s.get("proven_optimal")),
        "ran": plan.planner.get("ran", ""),
        "error": "",
    }


def run() -> list[dict]:
    if not THESIS_MAPS.exists():
        print(f"skipped the seed's hard cases: {THESIS_MAPS} is missing")
        return []
    rows = []
    for family, n, fleet, make in instances():
        sc = make()
        rows.append({"case": family, "n": n, "fleet": fleet, "collision": sc.fleet.collision, **measure(sc)})
        print(rows[-1], flush=True)
    return rows


if __name__ == "__main__":
    only = sys.argv[1:]
    for family, n, fleet, make in instances():
        if only and f"{family}/{n}/{fleet}" not in only and family not in only:
            continue
        print({"case": family, "n": n, "fleet": fleet, **measure(make())}, flush=True)
