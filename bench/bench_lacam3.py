"""The MAPF planner side by side with LaCAM3 (Okumura, "Engineering LaCAM*", AAMAS-24), on
the same MovingAI rows, one run after the other (never side by side: both use every core).

LaCAM3 is not part of this repository: build it elsewhere (``cmake -B build && make -C
build`` in a clone of github.com/Kei18/lacam3) and point the environment variable
``LACAM3`` at its ``build/main``; without it the LaCAM3 runs are skipped with a note.
paretoswarm runs as a user runs it: ``paretoswarm plan --map M --scen S --agents N
--time-limit T --objective sum --solver auto|mapf`` in its own process (the sum of arrival
times is the figure compared; LaCAM3 minimises its sum of loss, which is close to it).

Maps and scenarios are looked up by file name in the folders of the environment variable
``PARETOSWARM_BENCH_DATA`` (separated by ``:``), then in tests/data/movingai; a row whose
files are missing is reported as skipped. The repository carries the 32 x 32 maps and both
warehouses, and seeded scenarios for den520d and Berlin_1_256 (bench/seeded_scen.py);
den520d, Berlin_1_256 (their maps and MovingAI's random-1 scenarios) and the 10,000-agent
warehouse scenario of LaCAM3's experiments (``warehouse-20-40-10-2-2-10000agents-1.scen``)
come from outside.

Columns: solved, first plan (s, as the planner reports it), SoC / LB (LaCAM3's lower bound:
the sum of every agent's distance to its goal, which is paretoswarm's ``lower_bound_sum``
too), makespan, wall (s, the whole process), peak memory (MB, the child's max RSS), and the
1-minute load average before the run (the machine is shared).

``python bench/bench_lacam3.py [--repeat K] [--solvers auto,mapf] [FILTER...]`` prints the
table and writes bench/results/lacam3.csv and lacam3.md (medians over the K runs of a row;
a FILTER picks the rows whose ``map:N`` or scenario file name holds it, e.g.
``maze-32-32-2.map:200`` or ``seeded-1``; the rows measured replace the stored ones of the same
row and planner, the others stay);
``run()`` returns the rows for bench/run.py.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
RESULTS = Path(__file__).parent / "results"
LIMIT = 10
WH2040_10K = "warehouse-20-40-10-2-2-10000agents-1.scen"

# (map, scenario, agents, time limit in s)
ROWS = [
    *[("random-32-32-20.map", "random-32-32-20-random-1.scen", n, LIMIT) for n in (100, 200, 300, 400)],
    *[("room-32-32-4.map", "room-32-32-4-random-1.scen", n, LIMIT) for n in (100, 200)],
    *[("maze-32-32-2.map", "maze-32-32-2-random-1.scen", n, LIMIT) for n in (50, 100, 200)],
    *[("warehouse-10-20-10-2-1.map", "warehouse-10-20-10-2-1-random-1.scen", n, LIMIT) for n in (200, 500, 1000)],
    *[("den520d.map", "den520d-random-1.scen", n, LIMIT) for n in (200, 500, 1000)],
    *[("Berlin_1_256.map", "Berlin_1_256-random-1.scen", n, LIMIT) for n in (200, 500, 1000)],
    # The same maps with the seeded scenarios of bench/seeded_scen.py (in tests/data/movingai),
    # for machines that have the maps but not MovingAI's scenarios.
    *[("den520d.map", "den520d-seeded-1.scen", n, LIMIT) for n in (200, 500, 1000)],
    *[("Berlin_1_256.map", "Berlin_1_256-seeded-1.scen", n, LIMIT) for n in (200, 500, 1000)],
    *[("warehouse-20-40-10-2-2.map", WH2040_10K, n, LIMIT) for n in (1000, 2000, 4000)],
    ("warehouse-20-40-10-2-2.map", WH2040_10K, 10_000, 60),
    # 3D (LaCAM3 plans on 2D maps only): the deadline on a 1.46 M-cell voxel map.
    *[("3d/Simple.3dmap", "3d/Simple-mapf-1.3dscen", n, LIMIT) for n in (500, 1000)],
]


def data_dirs() -> list[Path]:
    extra = [Path(p) for p in os.environ.get("PARETOSWARM_BENCH_DATA", "").split(":") if p]
    return [*extra, REPO / "tests" / "data" / "movingai"]


def find(name: str) -> Path | None:
    return next((d / name for d in data_dirs() if (d / name).is_file()), None)


def run_child(cmd: list[str]) -> tuple[int, float, int, str]:
    """Runs `cmd` through a fresh Python that reports the child's own max RSS (each
    measurement needs its own parent, since the children's max RSS never goes down)."""
    probe = (
        "import resource, subprocess, sys, time, json\n"
        "t = time.perf_counter()\n"
        "p = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)\n"
        "wall = time.perf_counter() - t\n"
        "rss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss\n"
        "err = (p.stderr.strip().splitlines() or [''])[-1]\n"
        "print(json.dumps([p.returncode, wall, rss // 1024, err]))\n"
    )
    out = subprocess.run([sys.executable, "-c", probe, *cmd], capture_output=True, text=True, check=True)
    code, wall, rss, err = json.loads(out.stdout.strip().splitlines()[-1])
    return code, wall, rss, err


def lacam3(binary: str, map_path: Path, scen: Path, agents: int, limit: int, work: Path) -> dict:
    out = work / "lacam3.txt"
    out.unlink(missing_ok=True)
    cmd = [binary, "-m", str(map_path), "-i", str(scen), "-N", str(agents), "-t", str(limit), "-o", str(out), "-l"]
    code, wall, rss, err = run_child(cmd)
    log = {}
    if out.exists():
        for line in out.read_text().splitlines():
            key, sep, value = line.partition("=")
            if sep:
                log[key] = value
    solved = code == 0 and log.get("solved") == "1" and int(log.get("soc", "0")) > 0
    row = {"solved": solved, "wall_s": wall, "peak_mb": rss, "lb": int(log["soc_lb"]) if "soc_lb" in log else None}
    if solved:
        row.update(
            first_s=int(log["comp_time_initial_solution"]) / 1000,
            soc=int(log["soc"]),
            makespan=int(log["makespan"]),
        )
    elif code != 0:
        row["note"] = f"exit {code}: {err}"
    return row


def paretoswarm(solver: str, map_path: Path, scen: Path, agents: int, limit: int, work: Path) -> dict:
    plan = work / "plan.json"
    plan.unlink(missing_ok=True)
    cmd = [
        *[sys.executable, "-m", "paretoswarm.cli", "plan", "--map", str(map_path), "--scen", str(scen)],
        *["--agents", str(agents), "--time-limit", str(limit), "--objective", "sum", "--solver", solver],
        *["-o", str(plan)],
    ]
    code, wall, rss, err = run_child(cmd)
    row = {"solved": code == 0 and plan.exists(), "wall_s": wall, "peak_mb": rss}
    if row["solved"]:
        p = json.loads(plan.read_text())
        row.update(
            first_s=p["solver"].get("first_plan_s"),
            soc=p["sum_of_costs"],
            makespan=p["makespan"],
            lb=p["lower_bound_sum"],
        )
    else:
        row["note"] = f"exit {code}: {err}"
    return row


def measure(map_name: str, scen_name: str, agents: int, limit: int, solvers: list[str], work: Path) -> list[dict]:
    """One row per planner, in the order LaCAM3, then each paretoswarm solver."""
    map_path, scen = find(map_name), find(scen_name)
    # A seeded scenario's rows are told apart from the map's MovingAI ones.
    seeded = " (seeded)" if "seeded" in scen_name else ""
    base = {"map": Path(map_name).stem + seeded, "N": agents, "limit_s": limit}
    if map_path is None or scen is None:
        missing = map_name if map_path is None else scen_name
        return [{**base, "planner": "-", "solved": False, "note": f"skipped: {missing} not found"}]
    rows = []
    binary = os.environ.get("LACAM3")
    runs = [("lacam3", None)] + [(f"paretoswarm {s}", s) for s in solvers]
    lb = None
    for name, solver in runs:
        load = round(os.getloadavg()[0], 2)
        if solver is None:
            if map_name.endswith(".3dmap"):
                rows.append({**base, "planner": name, "solved": False, "note": "skipped: LaCAM3 plans on 2D maps"})
                continue
            if not binary:
                rows.append({**base, "planner": name, "solved": False, "note": UNSET})
                continue
            r = lacam3(binary, map_path, scen, agents, limit, work)
            lb = r.pop("lb")
        else:
            r = paretoswarm(solver, map_path, scen, agents, limit, work)
            ours = r.pop("lb", None)
            if lb is not None and ours is not None and ours != lb:
                r["note"] = f"lower bounds differ: LaCAM3 {lb}, paretoswarm {ours}"
            lb = lb if lb is not None else ours
        rows.append({**base, "planner": name, "load_1m": load, **r})
    for r in rows:
        if r.get("solved") and lb:
            r["soc_lb"] = r["soc"] / lb
    return rows


COLUMNS = ["map", "N", "limit_s", "planner", "solved", "first_s", "soc_lb", "makespan", "wall_s", "peak_mb"]


def median_row(runs: list[dict]) -> dict:
    """Medians over repeated runs of one (row, planner): numbers by their median, solved
    when most runs solved, notes joined."""
    out = dict(runs[0])
    out["runs"] = len(runs)
    out["solved"] = sum(bool(r.get("solved")) for r in runs) * 2 > len(runs)
    solved = [r for r in runs if r.get("solved")]
    for key, among in [(k, solved) for k in ("first_s", "soc_lb", "makespan", "soc")] + [
        (k, runs) for k in ("wall_s", "peak_mb", "load_1m")
    ]:
        values = [r[key] for r in among if r.get(key) is not None]
        out[key] = statistics.median(values) if values else None
    notes = sorted({r["note"] for r in runs if r.get("note")})
    out["note"] = "; ".join(notes)
    return out


def formatted(row: dict) -> dict:
    digits = {"first_s": 3, "soc_lb": 3, "wall_s": 2, "load_1m": 2}
    out = {}
    for k, v in row.items():
        if isinstance(v, float) and k in digits:
            v = round(v, digits[k])
        elif isinstance(v, float):
            v = round(v)
        out[k] = v
    return out


def run(repeat: int = 1, solvers: tuple[str, ...] = ("auto", "mapf"), only: tuple[str, ...] = ()) -> list[dict]:
    table = []
    with tempfile.TemporaryDirectory(prefix="bench-lacam3-") as tmp:
        for map_name, scen, agents, limit in ROWS:
            if only and not any(o in f"{map_name}:{agents}" or o in scen for o in only):
                continue
            per_planner: dict[str, list[dict]] = {}
            for _ in range(repeat):
                for r in measure(map_name, scen, agents, limit, list(solvers), Path(tmp)):
                    per_planner.setdefault(r["planner"], []).append(r)
            for runs in per_planner.values():
                row = formatted(median_row(runs))
                print(row, flush=True)
                table.append(row)
    return table


UNSET = "skipped: LACAM3 is not set"
ROW_KEY = ("map", "N", "limit_s", "planner")


def merged(stored: list[dict], rows: list[dict]) -> list[dict]:
    """``stored`` rows (as read from lacam3.csv) with ``rows`` in place of those of the same
    map, N, limit and planner (`report.merged`); a LaCAM3 row skipped because LACAM3 is
    unset keeps the stored measurement."""
    from report import merged as merged_rows

    return merged_rows(stored, rows, ROW_KEY, fresh=lambda r: r.get("note") != UNSET)


def write(rows: list[dict], repeat: int, partial: bool = False) -> None:
    """bench/results/lacam3.csv (the machine in every row, as bench/run.py writes it) and
    lacam3.md, the table with the machine and the number of runs above it; ``partial`` (a
    filtered run): merged into the stored rows (`merged`)."""
    sys.path.insert(0, str(REPO / "python"))
    from paretoswarm.sweep.machine import machine
    from report import stored_rows, write_csv_and_markdown

    keys = [*COLUMNS, "load_1m", "runs", "note"]
    caption = f"medians of {repeat} run(s) per row, one run at a time."
    if partial:
        rows = merged(stored_rows("lacam3"), rows)
        caption = (
            "medians of the runs per row (runs), one run at a time; rows measured in separate runs "
            "(load_1m; the CSV names each row's machine)."
        )
    write_csv_and_markdown("lacam3", rows, keys, machine(), caption)


def main(argv: list[str]) -> None:
    repeat, solvers, only = 1, ("auto", "mapf"), []
    args = iter(argv)
    for a in args:
        if a == "--repeat":
            repeat = int(next(args))
        elif a == "--solvers":
            solvers = tuple(next(args).split(","))
        else:
            only.append(a)
    rows = run(repeat, solvers, tuple(only))
    write(rows, repeat, partial=bool(only))


if __name__ == "__main__":
    main(sys.argv[1:])
