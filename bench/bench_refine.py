"""Refined flight against the plan's per-step and ADG flights: per instance the refined
nominal time, the slowest drone's solo time-optimal time through its own cells (ruckig legs,
stopping at corners), refinement time, certified closest pair, pieces per upload, and
executed time under delays (speed 0.5-1.5x per node, stalls) with Lighthouse noise in the PD
simulator (`refine/execute.py`), next to the ADG's executed time under the same delay model
(`execution/delays.py`, kinematic).

Rooms: `paretoswarm.generate.cluttered_room` (12 x 12 x 3 m, 0.2 m cells, pillars, a
formation swap). Run: ``uv run --locked python bench/bench_refine.py
[RUNS]`` (writes bench/results/refine.csv; `make bench` runs it too).
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np
import paretoswarm as ps
from paretoswarm.budget import Deadline
from paretoswarm.examples import example_path
from paretoswarm.execution.adg import build_adg
from paretoswarm.execution.delays import _nominal_adg_time, run_delayed
from paretoswarm.execution.timeoptimal import leg_profile
from paretoswarm.execution.trajectory import Limits
from paretoswarm.generate import cluttered_room
from paretoswarm.refine import refine
from paretoswarm.refine.execute import fly

sys.path.insert(0, str(Path(__file__).parent))
from instances import thesis  # noqa: E402
from paretoswarm.sweep.machine import machine  # noqa: E402


def solo_time(plan) -> float:
    """The slowest drone's time-optimal flight through its own cells: straight legs, ruckig."""
    cell = np.asarray(plan.cell_size)
    worst = 0.0
    for r in plan.robots:
        cells = [c for k, c in enumerate(r.schedule) if k == 0 or c != r.schedule[k - 1]]
        total, k = 0.0, 0
        while k < len(cells) - 1:
            d = np.subtract(cells[k + 1], cells[k])
            end = k + 1
            while end < len(cells) - 1 and np.array_equal(np.subtract(cells[end + 1], cells[end]), d):
                end += 1
            total += leg_profile(float(np.abs(d * cell).sum() * (end - k)), 1.0, 2.0, 10.0).duration
            k = end
        worst = max(worst, total)
    return worst


def instances():
    yield "doughnut", ps.load_scenario(example_path("doughnut.yaml"))
    yield "oval20 6 envelope", thesis("oval20", 6, 4)
    for n in [int(x) for x in os.environ.get("REFINE_ROOMS", "50,100,200").split(",") if x]:
        # formations 3 cells (0.6 m) apart: 2 cells are inside the grown envelope (0.46 m in z)
        yield f"room {n}", cluttered_room(n, seed=n, spacing=3)


def measure(name: str, scenario, runs: int) -> dict:
    """One instance: plan, refine within 60 s, fly ``runs`` noisy delayed runs of each."""
    plan = ps.plan(scenario, Deadline(60))
    started = time.perf_counter()
    flight = refine(plan, scenario.world.blocked, deadline=Deadline(60))
    refine_s = time.perf_counter() - started
    executed, intrusions, contacts = [], 0, 0
    for seed in range(runs):
        r = fly(flight, seed=seed, blocked=scenario.world.blocked, cell_size=plan.cell_size, origin=plan.origin)
        executed.append(r.completion_time if r.completed else np.inf)
        intrusions += r.intrusions > 0
        contacts += r.obstacle_contacts > 0
    adg = build_adg(plan)
    rng = np.random.default_rng(7)
    adg_runs = [run_delayed(plan, "adg", rng, adg=adg).executed for _ in range(runs)]
    median = (lambda xs: round(float(np.median(xs)), 2)) if runs else (lambda xs: None)
    solo = solo_time(plan)
    uploads = flight.uploads()
    return {
        "load_1min": round(os.getloadavg()[0], 2),
        "instance": name,
        "robots": len(plan.robots),
        "refined_s": round(flight.duration, 2),
        "solo_timeoptimal_s": round(solo, 2),
        "refined_over_solo": round(flight.duration / solo, 3) if solo else None,
        "adg_nominal_s": round(_nominal_adg_time(adg, Limits(), 10.0), 2),
        "refine_s": round(refine_s, 2),
        "closest_envelope_units": round(flight.certificate.lower, 4),
        "required": round(flight.certificate.required, 4),
        "smoothed": sum(flight.smoothed),
        "pieces_per_upload_max": max(max(len(p) for p in u.pieces) for u in uploads),
        "uploads": len(uploads),
        "runs": runs,
        "executed_median_s": median(executed),
        "runs_with_intrusion": intrusions,
        "runs_with_contact": contacts,
        "adg_delayed_median_s": median(adg_runs),
        "executed_over_adg": round(float(np.median(executed) / np.median(adg_runs)), 3) if runs else None,
    }


def run(runs: int | None = None):
    """The table for `bench/run.py` (``make bench``): REFINE_RUNS noisy delayed runs per
    instance (default 10; rooms REFINE_ROOM_RUNS, default 2, 0 for none: the executor is numpy
    per tick, minutes a run for 200 drones)."""
    runs = runs or int(os.environ.get("REFINE_RUNS", "10"))
    room_runs = int(os.environ.get("REFINE_ROOM_RUNS", "2"))
    rows = []
    for name, scenario in instances():
        rows.append(measure(name, scenario, room_runs if name.startswith("room") else runs))
        print(rows[-1], flush=True)
    return rows


def main() -> None:
    from report import report
    from rich.console import Console

    runs = int(sys.argv[1]) if len(sys.argv) > 1 else None
    report("refine", run(runs), Console(width=200), machine())


if __name__ == "__main__":
    main()
