"""3D rooms under the downwash envelope: ``paretoswarm plan ROOM.yaml --time-limit T`` in its
own process (as bench_deadline.py runs it) on generated Crazyflie rooms
(`paretoswarm.generate.cluttered_room`: 12 x 12 x 3 m, 0.2 m cells, pillars, two formations
swapping sides, the envelope of the drone fleet a user gets) of 50, 100, 200 and 500 drones.
The targets: 200 drones in 10 s and 500 in 30 s, sum of arrivals over the lower bound at most
1.10, on rooms the planner was not tuned on (seeds 0 to 3 were looked at while it was
built, and seed 5's 200 drones while prioritized planning was made to go first; the rows use
5 to 8).

Per row: solved, wall and CPU seconds of the whole process (the machine is shared: the CPU
seconds say how much of it the run had), the planner's seconds per phase (distance tables,
spreading the preferred paths, LaCAM*, prioritized planning, refinement; from the plan's
``solver.phases``), first plan, SoC/LB, makespan, peak memory, and the 1-minute load before
the run.

``python bench/bench_rooms.py [SEED...] [--drones N...]`` prints the table and writes
bench/results/rooms.csv and rooms.md (``--drones`` picks sizes of the table below);
``run()`` returns the rows for bench/run.py.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import bench_deadline

REPO = Path(__file__).resolve().parents[1]
SEEDS = (5, 6, 7, 8)
# (drones, time limit in seconds)
SIZES = ((50, 10), (100, 10), (200, 10), (500, 30))
COLUMNS = ["map", "N", "limit_s", "solved", "wall_s", "cpu_s", "first_s", "soc_lb", "makespan", "flight_s", "smoothed"]
COLUMNS += ["tables_s", "spread_s", "search_s", "prioritized_s", "refine_s", "peak_mb", "load_1m", "note"]


def measure(seed: int, drones: int, limit: float, folder: Path) -> dict:
    row = bench_deadline.measure("room (drones)", "room", seed, drones, limit, folder)
    row["search_s"] = None  # the plan command's search time: replaced by the phases below
    plan = folder / "plan.json"
    if row["solved"]:
        solver = json.loads(plan.read_text())
        row["makespan"] = solver["makespan"]
        row["first_s"] = round(row["first_s"], 3) if isinstance(row.get("first_s"), float) else row.get("first_s")
        phases = solver["solver"].get("phases") or {}
        for name in ("tables", "spread", "search", "prioritized", "refine"):
            row[f"{name}_s"] = round(phases.get(name, 0.0), 2)
    return row


def run(seeds: tuple[int, ...] = SEEDS, sizes: tuple[tuple[int, int], ...] = SIZES) -> list[dict]:
    bench_deadline.warm_up()
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench-rooms-") as tmp:
        for seed in seeds:
            for drones, limit in sizes:
                row = measure(seed, drones, limit, Path(tmp))
                print(row, flush=True)
                rows.append(row)
    return rows


def write(rows: list[dict], partial: bool = False) -> None:
    """bench/results/rooms.csv and .md; ``partial`` (some sizes or rooms only): the rows measured
    replace the stored ones of the same room, size and limit, the others are kept."""
    sys.path.insert(0, str(REPO / "python"))
    from paretoswarm.sweep.machine import machine
    from report import merged, stored_rows, write_csv_and_markdown

    caption = "one run per row, one at a time; targets: 200 drones in 10 s, 500 in 30 s, SoC/LB <= 1.10."
    if partial:
        rows = merged(stored_rows("rooms"), rows, ("map", "N", "limit_s"))
        caption += " Rows measured in separate runs (load_1m; the CSV names each row's machine)."
    write_csv_and_markdown("rooms", rows, COLUMNS, machine(), caption)


def main() -> None:
    parser = argparse.ArgumentParser(description="Generated Crazyflie rooms under the downwash envelope.")
    parser.add_argument("seeds", nargs="*", type=int, help=f"rooms' seeds (default {' '.join(map(str, SEEDS))})")
    known = [d for d, _ in SIZES]
    parser.add_argument("--drones", nargs="+", type=int, choices=known, help="sizes to run (default all)")
    args = parser.parse_args()
    sizes = tuple(s for s in SIZES if not args.drones or s[0] in args.drones)
    seeds = tuple(args.seeds) or SEEDS
    write(run(seeds, sizes), partial=sizes != SIZES or seeds != SEEDS)


if __name__ == "__main__":
    main()
