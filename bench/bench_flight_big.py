"""Executions under random delays of a 100-robot MovingAI plan (``bench/plans/``: made by
the MAPF planner, ``plan --solver mapf --strict``, on empty-32-32 and converted to plan/1).
One run of the protocol or the synchronized trajectories of this plan takes minutes in the
kinematic simulator (550 steps), so they get a few runs and a 0.1 s sampling step; the
ADG gets more. Run: ``uv run --locked python bench/bench_flight_big.py`` (writes
bench/results/flight_delays_100.csv)."""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import numpy as np
from paretoswarm.execution.adg import build_adg
from paretoswarm.execution.delays import run_delayed
from paretoswarm.plan import Plan

sys.path.insert(0, str(Path(__file__).parent))
from paretoswarm.sweep.machine import machine  # noqa: E402

PLAN = Path(__file__).parent / "plans" / "empty-32-32-100-mapf-strict.json"
RUNS = {"adg": (20, 0.02), "protocol": (2, 0.1), "trajectory": (2, 0.1)}


def main() -> None:
    plan = Plan.load(PLAN)
    adg = build_adg(plan)
    rows = []
    for mode, (runs, dt) in RUNS.items():
        rng = np.random.default_rng(7)
        results = [run_delayed(plan, mode, rng, adg=adg if mode == "adg" else None, sample_dt=dt) for _ in range(runs)]
        executed = np.array([r.executed for r in results])
        rows.append(
            {
                "machine": machine(),
                "plan": f"empty-32-32 100 (mapf, strict, makespan {plan.makespan})",
                "mode": mode,
                "runs": runs,
                "sample_dt_s": dt,
                "planned_s": round(results[0].planned, 1),
                "executed_mean_s": round(float(np.mean(executed)), 1),
                "runs_with_collision": sum(r.collisions > 0 for r in results),
                "held_cell_conflicts": sum(r.held_conflicts for r in results) if mode == "adg" else "",
                "deadlocks": sum(r.deadlock for r in results),
            }
        )
        print(rows[-1], flush=True)
    out = Path(__file__).parent / "results" / "flight_delays_100.csv"
    with out.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
