"""Every export of big plans: generated Crazyflie rooms (`paretoswarm generate room`) of 50,
100 and 200 drones, planned with the MAPF planner under the cell model (the rooms put
drones in formation two cells apart in z, inside each other's envelope), and the 200-drone
plan flown there and back twice (five times its makespan, for a long flight), each plan as
planned (its steps) and carrying its refined flight (what ``plan`` makes for drones); each format
written ``REPEATS`` times through the command line's `export_plan`; the median seconds,
the files written and, for the Crazyflie formats, the uploads and the most pieces in one.

Run: ``uv run --locked python bench/run.py exports`` (writes bench/results/exports.csv).
The plans are made in a temporary folder first (planning is not what is measured;
``EXPORT_PLAN_SECONDS``, default 20, is the planner's time limit; the makespan is in the
table). ``EXPORT_REPEATS`` (default 3) is how many times each export runs,
``EXPORT_SIZES`` (default 50,100,200) the fleets; the last is also flown there and back.
"""

from __future__ import annotations

import dataclasses
import os
import shutil
import statistics
import tempfile
import time
from pathlib import Path

import paretoswarm as ps
from paretoswarm.export import EXPORTERS, export_plan
from paretoswarm.export.flight import make_flight
from paretoswarm.generate import cluttered_room, write_scenario
from paretoswarm.plan import Plan

SIZES = tuple(int(n) for n in os.environ.get("EXPORT_SIZES", "50,100,200").split(","))
REPEATS = int(os.environ.get("EXPORT_REPEATS", "3"))
TIME_LIMIT = float(os.environ.get("EXPORT_PLAN_SECONDS", "20"))


def room_plan(robots: int, folder: Path) -> Plan:
    """The seed-0 room of ``robots`` drones, written into ``folder`` (the plan names its
    map, which gazebo reads) and planned."""
    _, scenario_path = write_scenario(cluttered_room(robots=robots, seed=0), folder / f"room-{robots}")
    scenario = ps.load_scenario(scenario_path).with_fleet(collision="cell")
    plan = ps.plan(scenario, solver="mapf", time_limit=TIME_LIMIT)
    plan.save(folder / f"room-{robots}.json")
    return plan


def time_export(fmt: str, plan: Plan) -> tuple[float, float, str]:
    """Median wall and CPU seconds of ``REPEATS`` exports into fresh folders (CPU time is
    what a loaded machine changes least), and the files written (or why the format refuses
    the plan: lacam is 2D)."""
    wall, cpu, files = [], [], ""
    for _ in range(REPEATS):
        out = Path(tempfile.mkdtemp(prefix=f"bench-{fmt}-"))
        try:
            started, started_cpu = time.perf_counter(), time.process_time()
            export_plan(fmt, plan, out)
            wall.append(time.perf_counter() - started)
            cpu.append(time.process_time() - started_cpu)
            files = str(sum(1 for p in out.rglob("*") if p.is_file()))
        except ps.ParetoswarmError as e:
            return time.perf_counter() - started, time.process_time() - started_cpu, f"refused: {str(e)[:40]}"
        finally:
            shutil.rmtree(out, ignore_errors=True)
    return statistics.median(wall), statistics.median(cpu), files


def there_and_back(plan: Plan, times: int = 2) -> Plan:
    """``plan`` flown to the goals and back ``times`` times, then to the goals again: a valid
    plan (the reverse of a plan is one) of (2·times + 1) × its makespan, for long flights."""
    robots = []
    for r in plan.robots:
        there = list(r.schedule)
        schedule = there + (there[::-1][1:] + there[1:]) * times
        robots.append(dataclasses.replace(r, path=None, path_index=None, schedule=schedule, arrival=len(schedule) - 1))
    makespan = len(robots[0].schedule) - 1
    return dataclasses.replace(plan, robots=robots, makespan=makespan, sum_of_costs=sum(r.arrival for r in robots))


def refined(plan: Plan) -> Plan:
    """``plan`` carrying its refined flight (what ``plan`` writes for drones by default)."""
    from paretoswarm.formats import load_map
    from paretoswarm.refine import attach

    path = Path(plan.map).parent / f"refined-{len(plan.robots)}-{plan.makespan}.json"
    attach(plan, load_map(plan.map).blocked).save(path)  # read back as every command reads it
    return Plan.load(path)


def run() -> list[dict]:
    with tempfile.TemporaryDirectory(prefix="bench-exports-") as folder:
        plans = [room_plan(robots, Path(folder)) for robots in SIZES]
        plans = [*plans, there_and_back(plans[-1])]
        return [row for plan in plans for flown in (plan, refined(plan)) for row in rows_for(flown)]


def rows_for(plan: Plan) -> list[dict]:
    """A row per format for ``plan``."""
    flight = make_flight(plan)
    uploads = len(flight.uploads)
    most = max(len(p) for u in flight.uploads for p in u.pieces)
    rows = []
    for fmt in EXPORTERS:
        seconds, cpu, files = time_export(fmt, plan)
        flies = fmt in ("crazyswarm2", "cflib")
        rows.append(
            {
                "drones": len(plan.robots),
                "makespan": plan.makespan,
                "format": fmt,
                "flies": flight.source,
                "median_s": round(seconds, 2),
                "median_cpu_s": round(cpu, 2),
                "files": files,
                "uploads": uploads if flies else "",
                "most_pieces_in_an_upload": most if flies else "",
                "load_1min": round(os.getloadavg()[0], 1),
            }
        )
        print(rows[-1], flush=True)
    return rows


if __name__ == "__main__":
    from paretoswarm.sweep.machine import machine
    from report import report
    from rich.console import Console

    report("exports", run(), Console(width=160), machine())
