"""Refined flight against the plan's per-step and ADG flights: per instance the refined
nominal time, the slowest drone's solo time-optimal time through its own cells (ruckig legs,
stopping at corners), refinement time, certified closest pair, pieces per upload, and
executed time under delays (speed 0.5-1.5x per node, stalls) with Lighthouse noise in the PD
simulator (`refine/execute.py`), next to the ADG's executed time under the same delay model
(`execution/delays.py`, kinematic); and executed on time (no delays: each drone on the
flight's clock) with the same noise, ``executed_on_time_*`` (the doughnut's target reads
"executed in the simulator ... over 100 noisy seeds": both readings are reported).

Two solo references per instance, for its slowest drone: ``solo_timeoptimal_s``, its
time-optimal straight legs between turns (stopping at each, ruckig: the dependency graph's
flight alone), and ``solo_lower_s``, a lower bound of any flight through its own cells with
corners cut: the shortest path through the cells (less the wall clearance) over the speed
limit, plus v/a for speeding up and slowing down (the speed along a path obeys |s''| <= a).

Rooms: `paretoswarm.generate.cluttered_room` (12 x 12 x 3 m, 0.2 m cells, pillars, a
formation swap), seeded with the room's size plus ``--room-seed`` (0: the rooms of the
earlier figures; another offset: rooms not seen before). Run: ``uv run --locked python
bench/bench_refine.py [--runs N] [--room-runs N] [--rooms 50,100,200] [--room-seed K]
[--on-time-runs N] [--only NAME] [--refine-limit S]`` (writes bench/results/refine.csv; `make
bench` runs it too, with the environment's REFINE_RUNS, REFINE_ROOM_RUNS, REFINE_ON_TIME_RUNS,
REFINE_ROOMS, REFINE_ROOM_SEED).
"""

from __future__ import annotations

import argparse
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
from scipy.optimize import minimize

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


def shortest_through_cells(plan, robot) -> float:
    """Metres of the shortest path from the robot's start to its goal through its cells in
    order (each visit's point inside its cell less the wall clearance; a segment between two
    adjacent cells stays inside their union, which is convex): a convex problem, L-BFGS-B."""
    cell, origin = np.asarray(plan.cell_size), np.asarray(plan.origin)
    wall = max(plan.fleet.margin.total, 0.02 * float(cell.min()))
    cells = np.array([c for k, c in enumerate(robot.schedule) if k == 0 or c != robot.schedule[k - 1]], dtype=float)
    if len(cells) < 2:
        return 0.0
    centres = origin + cells * cell
    lo, hi = centres - (cell / 2 - wall), centres + (cell / 2 - wall)
    lo[0] = hi[0] = centres[0]
    lo[-1] = hi[-1] = centres[-1]

    def length(x):
        p = x.reshape(-1, 3)
        d = np.diff(p, axis=0)
        n = np.sqrt((d * d).sum(axis=1) + 1e-14)
        g = np.zeros_like(p)
        g[1:] += d / n[:, None]
        g[:-1] -= d / n[:, None]
        return n.sum(), g.ravel()

    bounds = list(zip(lo.ravel(), hi.ravel(), strict=True))
    best = minimize(length, centres.ravel(), jac=True, bounds=bounds, method="L-BFGS-B", options={"maxiter": 10000})
    return float(best.fun)


def solo_lower(plan) -> float:
    """A lower bound of the slowest drone's solo flight through its own cells, corners cut:
    rest to rest along a path of at least the shortest length L, T >= L / v + v / a (or
    2 sqrt(L / a) when it never reaches v)."""
    d = plan.fleet.dynamics
    v, a = d.speed, d.acceleration
    worst = 0.0
    for r in plan.robots:
        length = shortest_through_cells(plan, r)
        worst = max(worst, length / v + v / a if length >= v * v / a else 2 * np.sqrt(length / a))
    return worst


def instances(rooms: list[int], room_seed: int):
    yield "doughnut", ps.load_scenario(example_path("doughnut.yaml"))
    yield "oval20 6 envelope", thesis("oval20", 6, 4)
    for n in rooms:
        # formations the fewest cells apart that keep every pair outside the grown envelope
        yield f"room {n} seed {n + room_seed}", cluttered_room(n, seed=n + room_seed)


def measure(name: str, scenario, runs: int, refine_limit: float = 60.0, on_time_runs: int = 0) -> dict:
    """One instance: plan, refine within ``refine_limit`` s (0: no limit, the refinement's
    own time), fly ``runs`` noisy delayed runs of each and ``on_time_runs`` noisy ones on time."""
    plan = ps.plan(scenario, Deadline(60))
    started, cpu = time.perf_counter(), time.process_time()
    flight = refine(plan, scenario.world.blocked, deadline=Deadline(refine_limit) if refine_limit > 0 else None)
    refine_s, refine_cpu = time.perf_counter() - started, time.process_time() - cpu
    executed, intrusions, contacts = [], 0, 0
    for seed in range(runs):
        r = fly(flight, seed=seed, blocked=scenario.world.blocked, cell_size=plan.cell_size, origin=plan.origin)
        executed.append(r.completion_time if r.completed else np.inf)
        intrusions += r.intrusions > 0
        contacts += r.obstacle_contacts > 0
    on_time = [
        fly(
            flight, delays=None, seed=seed, blocked=scenario.world.blocked, cell_size=plan.cell_size, origin=plan.origin
        )
        for seed in range(on_time_runs)
    ]
    on_time_executed = [r.completion_time if r.completed else np.inf for r in on_time]
    adg = build_adg(plan)
    rng = np.random.default_rng(7)
    adg_runs = [run_delayed(plan, "adg", rng, adg=adg).executed for _ in range(runs)]
    median = (lambda xs: round(float(np.median(xs)), 2)) if runs else (lambda xs: None)
    solo = solo_time(plan)
    lower = solo_lower(plan)
    uploads = flight.uploads()
    return {
        "load_1min": round(os.getloadavg()[0], 2),
        "instance": name,
        "robots": len(plan.robots),
        "refined_s": round(flight.duration, 2),
        "solo_timeoptimal_s": round(solo, 2),
        "refined_over_solo": round(flight.duration / solo, 3) if solo else None,
        "solo_lower_s": round(lower, 2),
        "adg_nominal_s": round(_nominal_adg_time(adg, Limits(), 10.0), 2),
        "refine_limit_s": refine_limit or None,
        "refine_s": round(refine_s, 2),
        "refine_cpu_s": round(refine_cpu, 2),
        "closest_envelope_units": round(flight.certificate.lower, 4),
        "required": round(flight.certificate.required, 4),
        "smoothed": sum(flight.smoothed),
        "pieces_per_upload_max": max(max(len(p) for p in u.pieces) for u in uploads),
        "uploads": len(uploads),
        "runs": runs,
        "executed_median_s": median(executed),
        "executed_max_s": round(float(np.max(executed)), 2) if runs else None,
        "runs_with_intrusion": intrusions,
        "runs_with_contact": contacts,
        "on_time_runs": on_time_runs,
        "executed_on_time_median_s": round(float(np.median(on_time_executed)), 2) if on_time else None,
        "executed_on_time_max_s": round(float(np.max(on_time_executed)), 2) if on_time else None,
        "on_time_runs_with_intrusion": sum(r.intrusions > 0 for r in on_time),
        "on_time_runs_with_contact": sum(r.obstacle_contacts > 0 for r in on_time),
        "adg_delayed_median_s": median(adg_runs),
        "executed_over_adg": round(float(np.median(executed) / np.median(adg_runs)), 3) if runs else None,
    }


def run(
    runs: int | None = None,
    room_runs: int | None = None,
    rooms: list[int] | None = None,
    room_seed: int | None = None,
    only: str | None = None,
    refine_limit: float = 60.0,
    on_time_runs: int | None = None,
):
    """The table for `bench/run.py` (``make bench``): ``runs`` noisy delayed runs per
    instance (REFINE_RUNS, default 10; 100 for the targets' figures), ``room_runs`` per room
    (REFINE_ROOM_RUNS, default 2, 0 for none: a run of 200 drones is about ten seconds of
    numpy a simulated minute); ``on_time_runs`` noisy runs on time per instance
    (REFINE_ON_TIME_RUNS, default 2); ``only``: instances whose name contains it;
    ``refine_limit``: seconds the refinement may take (0: no limit)."""
    env = os.environ.get
    runs = int(env("REFINE_RUNS", "10")) if runs is None else runs
    room_runs = int(env("REFINE_ROOM_RUNS", "2")) if room_runs is None else room_runs
    on_time_runs = int(env("REFINE_ON_TIME_RUNS", "2")) if on_time_runs is None else on_time_runs
    rooms = rooms if rooms is not None else [int(x) for x in env("REFINE_ROOMS", "50,100,200").split(",") if x]
    room_seed = int(env("REFINE_ROOM_SEED", "0")) if room_seed is None else room_seed
    rows = []
    for name, scenario in instances(rooms, room_seed):
        if only and only not in name:
            continue
        own_runs = room_runs if name.startswith("room") else runs
        rows.append(measure(name, scenario, own_runs, refine_limit, on_time_runs))
        print(rows[-1], flush=True)
    return rows


def main() -> None:
    from report import report
    from rich.console import Console

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, help="noisy delayed runs per instance (REFINE_RUNS, default 10)")
    parser.add_argument("--room-runs", type=int, help="runs per room (REFINE_ROOM_RUNS, default 2)")
    parser.add_argument("--rooms", help="drones per room, comma-separated (REFINE_ROOMS, default 50,100,200)")
    parser.add_argument("--room-seed", type=int, help="added to each room's seed (REFINE_ROOM_SEED, default 0)")
    parser.add_argument(
        "--on-time-runs", type=int, help="noisy runs on time per instance (REFINE_ON_TIME_RUNS, default 2)"
    )
    parser.add_argument("--only", help="only instances whose name contains this")
    parser.add_argument("--refine-limit", type=float, default=60.0, help="seconds for the refinement (0: no limit)")
    parser.add_argument("--name", default="refine", help="result file stem under bench/results/")
    a = parser.parse_args()
    rooms = None if a.rooms is None else [int(x) for x in a.rooms.split(",") if x]
    rows = run(a.runs, a.room_runs, rooms, a.room_seed, a.only, a.refine_limit, a.on_time_runs)
    report(a.name, rows, Console(width=200), machine())


if __name__ == "__main__":
    main()
