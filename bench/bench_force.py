"""Speed of the force method's step loop (issue #6: 100 robots at >= 100x real time):
simulated seconds per wall-clock second, median of 3 runs."""

from __future__ import annotations

import statistics
import time

from instances import MOVINGAI, movingai
from paretoswarm.baselines.force import simulate_force

SIMULATED_S = 20.0


def run() -> list[dict]:
    if not MOVINGAI.exists():
        print(f"skipped force benchmark: {MOVINGAI} is missing")
        return []
    rows = []
    for agents in (10, 50, 100):
        scenario = movingai("random-32-32-20", agents)
        walls = []
        for _ in range(3):
            t0 = time.perf_counter()
            result = simulate_force(scenario, time_limit=SIMULATED_S)
            walls.append(time.perf_counter() - t0)
        wall = statistics.median(walls)
        rows.append(
            {
                "map": "random-32-32-20",
                "robots": agents,
                "simulated_s": round(result.completion_time, 2),
                "wall_s": round(wall, 4),
                "x_real_time": round(result.completion_time / wall, 1),
                "all_arrived": result.success,
                "intruding_pairs": len(result.intrusions),
                "obstacle_contacts": len(result.obstacle_contacts),
            }
        )
    return rows
