"""A* queries per second over every row of the MovingAI scenarios the repository carries, one thread and
all threads. Queries are shortest paths (k = 1)."""

from __future__ import annotations

import statistics
import time
from pathlib import Path

from paretoswarm import _core, load_map
from paretoswarm.formats import read_3dscen, read_movingai_scen

DATA = Path(__file__).resolve().parents[1] / "tests" / "data" / "movingai"
MAPS_2D = ["empty-32-32", "maze-32-32-2", "random-32-32-20", "room-32-32-4", "warehouse-10-20-10-2-1"]
REPEATS = 5


def datasets():
    for name in MAPS_2D:
        world = load_map(DATA / f"{name}.map")
        rows = read_movingai_scen(DATA / f"{name}-random-1.scen", world)
        yield name, world, [(r.start, r.goal) for r in rows]
    world = load_map(DATA / "3d" / "Simple.3dmap")
    _, rows = read_3dscen(DATA / "3d" / "Simple.3dmap.3dscen", world)
    yield "Simple.3dmap", world, [(r.start, r.goal) for r in rows]


def median_seconds(world, queries, threads, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        _core.candidate_paths(world.grid, queries, k=1, penalty=0.0, threads=threads)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def run() -> list[dict]:
    if not DATA.exists():
        print(f"skipped A* benchmark: {DATA} is missing")
        return []
    rows = []
    for name, world, queries in datasets():
        repeats = REPEATS if len(queries) * world.blocked.size < 5e8 else 3
        repeats = 21 if len(queries) * world.blocked.size < 1e7 else repeats
        one = median_seconds(world, queries, 1, repeats)
        every = median_seconds(world, queries, None, repeats)
        rows.append(
            {
                "map": name,
                "dims": "x".join(map(str, world.dims)),
                "queries": len(queries),
                "median_s_1thr": round(one, 5),
                "q_per_s_1thr": round(len(queries) / one),
                "median_s_all": round(every, 5),
                "q_per_s_all": round(len(queries) / every),
                "speedup": round(one / every, 2),
            }
        )
    return rows
