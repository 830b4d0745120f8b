"""Every phase under the deadline: ``paretoswarm plan ... --time-limit T`` in its own
process, as a user runs it, on every kind of map of the benchmarks (MovingAI 2D maps,
the warehouses up to 10,000 robots, the 3D voxel map, generated Crazyflie rooms under the
envelope of the drones a user gets), with the wall time of the whole process against the
limit (the target: at most T + 0.5 s), its CPU time, its peak memory and the plan's sum
of arrivals over the lower bound.

The time limit counts from the process's start, so the wall time includes the
interpreter's start-up and imports. The children run with Python's bytecode cache on (as
an installed package has it: an environment with PYTHONDONTWRITEBYTECODE recompiles every
module at every start, seconds on a loaded machine); one warm-up import fills it first.
The CPU time tells how much of the machine the run had: on a loaded machine the wall time
of start-up and of the work after the search grows with the load, which the planner's own
measure of its finishing cost follows only in part. The 1-minute load average before each
run is in the table.

Maps come from the folders of ``PARETOSWARM_BENCH_DATA`` (separated by ``:``) and
tests/data/movingai, as in bench_lacam3.py; a row whose files are missing is reported as
skipped (the MovingAI 3D maps DA1 and Complex are not among the data here: Simple.3dmap,
1.46 M cells, is the 3D row).

``python bench/bench_deadline.py [FILTER...]`` prints the table and writes
bench/results/deadline.csv and deadline.md (a filtered run merges its rows into them);
``run()`` returns the rows for bench/run.py.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import bench_lacam3

REPO = Path(__file__).resolve().parents[1]
RESULTS = Path(__file__).parent / "results"
SLACK_S = 0.5
WH2040_10K = bench_lacam3.WH2040_10K

# (label, map, scenario, agents, time limit): a generated room has map "room" and its seed
# as the scenario; the rooms' seeds are not the one the planner was tried on (0).
ROWS = [
    ("random-32-32-20", "random-32-32-20.map", "random-32-32-20-random-1.scen", 400, 10),
    ("room-32-32-4", "room-32-32-4.map", "room-32-32-4-random-1.scen", 200, 10),
    ("maze-32-32-2", "maze-32-32-2.map", "maze-32-32-2-random-1.scen", 200, 10),
    ("warehouse-10-20-10-2-1", "warehouse-10-20-10-2-1.map", "warehouse-10-20-10-2-1-random-1.scen", 1000, 10),
    ("den520d", "den520d.map", "den520d-random-1.scen", 1000, 10),
    ("Berlin_1_256", "Berlin_1_256.map", "Berlin_1_256-random-1.scen", 1000, 10),
    # MovingAI's random scenarios of the two large maps may be absent; the seeded ones of
    # bench/seeded_scen.py (in tests/data/movingai) always are there.
    ("den520d (seeded)", "den520d.map", "den520d-seeded-1.scen", 1000, 10),
    ("Berlin_1_256 (seeded)", "Berlin_1_256.map", "Berlin_1_256-seeded-1.scen", 1000, 10),
    ("warehouse-20-40-10-2-2", "warehouse-20-40-10-2-2.map", WH2040_10K, 4000, 10),
    ("warehouse-20-40-10-2-2", "warehouse-20-40-10-2-2.map", WH2040_10K, 10_000, 60),
    ("Simple (3D)", "3d/Simple.3dmap", "3d/Simple-mapf-1.3dscen", 500, 10),
    ("Simple (3D)", "3d/Simple.3dmap", "3d/Simple-mapf-1.3dscen", 1000, 10),
    *[("room (drones)", "room", seed, n, limit) for seed in (1, 2) for n, limit in ((200, 10), (500, 30))],
]


def child_env() -> dict:
    env = dict(os.environ)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    return env


def run_child(cmd: list[str]) -> dict:
    """Runs `cmd` through a fresh Python that reports the child's wall time, CPU time and
    max RSS (each measurement needs its own parent: children's figures add up), and its
    last line on stderr — or the one saying why a plan has no refined flight."""
    probe = (
        "import resource, subprocess, sys, time, json\n"
        "t = time.perf_counter()\n"
        "p = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)\n"
        "wall = time.perf_counter() - t\n"
        "u = resource.getrusage(resource.RUSAGE_CHILDREN)\n"
        "lines = p.stderr.strip().splitlines() or ['']\n"
        "err = next((x for x in lines if 'no refined flight' in x), lines[-1])\n"
        "print(json.dumps([p.returncode, wall, u.ru_utime + u.ru_stime, u.ru_maxrss // 1024, err]))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", probe, *cmd], capture_output=True, text=True, check=True, env=child_env()
    )
    code, wall, cpu, rss, err = json.loads(out.stdout.strip().splitlines()[-1])
    return {"code": code, "wall_s": wall, "cpu_s": cpu, "peak_mb": rss, "err": err}


def warm_up() -> None:
    """Fills the bytecode cache of every module a plan command imports."""
    code = "import paretoswarm.cli.app, paretoswarm.formats, paretoswarm.planning, paretoswarm.validate, rich.table"
    subprocess.run([sys.executable, "-c", code], check=True, env=child_env())


def room_scenario(seed: int, robots: int, folder: Path) -> Path:
    sys.path.insert(0, str(REPO / "python"))
    from paretoswarm.generate import cluttered_room, write_scenario

    out = folder / f"room-{seed}-{robots}"
    out.mkdir(exist_ok=True)
    written = write_scenario(cluttered_room(robots, seed=seed), out)
    return next(p for p in written if p.suffix == ".yaml")


def inputs(map_name: str, scen, agents: int, folder: Path) -> list[str] | str:
    """The plan command's input flags, or why the row is skipped."""
    if map_name == "room":
        return [str(room_scenario(scen, agents, folder))]
    map_path, scen_path = bench_lacam3.find(map_name), bench_lacam3.find(scen)
    if map_path is None or scen_path is None:
        return f"skipped: {map_name if map_path is None else scen} not found"
    return ["--map", str(map_path), "--scen", str(scen_path), "--agents", str(agents)]


def measure(label: str, map_name: str, scen, agents: int, limit: float, folder: Path) -> dict:
    row = {"map": label, "N": agents, "limit_s": limit}
    if map_name == "room":
        row["map"] = f"{label} seed {scen}"
    given = inputs(map_name, scen, agents, folder)
    if isinstance(given, str):
        return {**row, "solved": False, "note": given}
    plan = folder / "plan.json"
    plan.unlink(missing_ok=True)
    cmd = [sys.executable, "-m", "paretoswarm.cli", "plan", *given, "--time-limit", str(limit)]
    cmd += ["--objective", "sum", "-o", str(plan)]
    row["load_1m"] = round(os.getloadavg()[0], 2)
    r = run_child(cmd)
    row.update(wall_s=round(r["wall_s"], 2), cpu_s=round(r["cpu_s"], 2), peak_mb=r["peak_mb"])
    row["over_s"] = round(r["wall_s"] - limit, 2)
    row["in_time"] = r["wall_s"] <= limit + SLACK_S
    row["solved"] = r["code"] == 0 and plan.exists()
    if row["solved"]:
        p = json.loads(plan.read_text())
        row["soc_lb"] = round(p["sum_of_costs"] / p["lower_bound_sum"], 3)
        row["first_s"] = p["solver"].get("first_plan_s")
        row["search_s"] = p["solver"].get("time_s")
        if p.get("flight"):  # drones: the refined flight the plan carries (none: its steps are flown)
            row["flight_s"] = round(max(sum(x["duration"] for x in r["pieces"]) for r in p["flight"]["robots"]), 2)
            row["smoothed"] = sum(r["smoothed"] for r in p["flight"]["robots"])
        elif "no refined flight" in r["err"]:
            row["note"] = r["err"].split("no refined flight: ", 1)[1][:160]
    else:
        row["note"] = f"exit {r['code']}: {r['err']}"
    return row


COLUMNS = ["map", "N", "limit_s", "solved", "wall_s", "over_s", "in_time", "cpu_s", "search_s", "first_s"]
COLUMNS += ["soc_lb", "flight_s", "smoothed", "peak_mb", "load_1m", "note"]


def run(only: tuple[str, ...] = ()) -> list[dict]:
    warm_up()
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench-deadline-") as tmp:
        for label, map_name, scen, agents, limit in ROWS:
            name = f"{label} seed {scen}" if map_name == "room" else label
            if only and not any(o in f"{name}:{agents}" for o in only):
                continue
            row = measure(label, map_name, scen, agents, limit, Path(tmp))
            if isinstance(row.get("first_s"), float):
                row["first_s"] = round(row["first_s"], 3)
            if isinstance(row.get("search_s"), float):
                row["search_s"] = round(row["search_s"], 2)
            print(row, flush=True)
            rows.append(row)
    return rows


def write(rows: list[dict], partial: bool = False) -> None:
    """bench/results/deadline.csv and .md; ``partial`` (a filtered run): the rows measured
    replace the stored ones of the same map, N and limit, the others are kept."""
    sys.path.insert(0, str(REPO / "python"))
    from paretoswarm.sweep.machine import machine
    from report import merged, stored_rows, write_csv_and_markdown

    caption = f"one run per row, one at a time; target: wall <= limit + {SLACK_S} s."
    if partial:
        rows = merged(stored_rows("deadline"), rows, ("map", "N", "limit_s"))
        caption += " Rows measured in separate runs (load_1m; the CSV names each row's machine)."
    write_csv_and_markdown("deadline", rows, COLUMNS, machine(), caption)


if __name__ == "__main__":
    write(run(tuple(sys.argv[1:])), partial=len(sys.argv) > 1)
