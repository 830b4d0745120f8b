"""Run every benchmark: `make bench`. The sweep specs under bench/specs/ run with
`paretoswarm sweep` (each into bench/results/sweeps/NAME/, from scratch); the A* and force
benchmarks stay scripts (they time the core's batch A* and the force method's step loop in
one process, which a run of the product in its own process would not measure). Prints a
table per benchmark, writes CSV files under bench/results/ naming the machine, and rewrites
the README's generated tables (between ``<!-- bench:NAME -->`` markers).

``python bench/run.py NAME...`` runs some of them (the names of ``BENCHMARKS``: seed, seed_hard, astar,
coordination, force, compare, scale, ...). ``lacam3`` (the MAPF planner beside LaCAM3) needs
the environment variables of bench/bench_lacam3.py; ``deadline`` (every phase under the
time limit, per map) the same data folders; ``rooms`` plans generated 3D drone rooms.
"""

from __future__ import annotations

import inspect
import shutil
import subprocess
import sys
from pathlib import Path

from rich.console import Console

sys.path.insert(0, str(Path(__file__).parent))

import bench_astar  # noqa: E402
import bench_compare  # noqa: E402
import bench_coordination  # noqa: E402
import bench_deadline  # noqa: E402
import bench_defaults  # noqa: E402
import bench_exports  # noqa: E402
import bench_flight  # noqa: E402
import bench_force  # noqa: E402
import bench_lacam3  # noqa: E402
import bench_mapf  # noqa: E402
import bench_pareto  # noqa: E402
import bench_refine  # noqa: E402
import bench_reliability  # noqa: E402
import bench_rooms  # noqa: E402
import bench_seed  # noqa: E402
import bench_seed_hard  # noqa: E402
import readme_tables  # noqa: E402
from paretoswarm.sweep.machine import machine  # noqa: E402
from paretoswarm.sweep.table import read_table  # noqa: E402
from report import report  # noqa: E402

BENCH = Path(__file__).parent
RESULTS = BENCH / "results"
SPECS = BENCH / "specs"


def sweep(name: str, workers: int | None = None) -> list[dict]:
    """Run bench/specs/NAME.yaml from scratch with the CLI; its rows. ``workers=1`` for
    timing benchmarks: runs that use every core must not run side by side."""
    results = RESULTS / "sweeps" / name
    shutil.rmtree(results, ignore_errors=True)
    cmd = [sys.executable, "-m", "paretoswarm.cli", "sweep", str(SPECS / f"{name}.yaml"), "-o", str(results)]
    subprocess.run(cmd + (["--workers", str(workers)] if workers else []), check=True)
    return read_table(results).to_pylist()


def coordination() -> list[dict]:
    return bench_coordination.run({name: sweep(name, workers=1) for name in bench_coordination.SPECS})


def scale() -> list[dict]:
    from paretoswarm.sweep.report import summarize, write_report

    rows = sweep("scale")
    write_report(RESULTS / "sweeps" / "scale", RESULTS / "sweeps" / "scale-report")
    return [{k: (round(v, 4) if isinstance(v, float) else v) for k, v in s.items()} for s in summarize(rows)]


BENCHMARKS = {
    "seed": bench_seed.run,
    "seed_hard": bench_seed_hard.run,
    "astar": bench_astar.run,
    "coordination": coordination,
    "force": bench_force.run,
    "compare": bench_compare.run,
    "reliability": bench_reliability.run,
    "flight": bench_flight.run,
    "scale": scale,
    "pareto": bench_pareto.run,
    "mapf": bench_mapf.run,
    "lacam3": bench_lacam3.run,
    "deadline": bench_deadline.run,
    "rooms": bench_rooms.run,
    "flight_envelope": bench_flight.run_envelope,
    "defaults": bench_defaults.run,
    "exports": bench_exports.run,
    "refine": bench_refine.run,
}


def main(selected: list[str]) -> None:
    console = Console(width=160)
    host = machine()
    for name in selected or list(BENCHMARKS):
        result = BENCHMARKS[name]()
        tables = result if inspect.isgenerator(result) else [(name, result)]
        for table, rows in tables:  # a generator reports each table as soon as it is measured
            report(table, rows, console, host)
    readme = BENCH.parent / "README.md"
    readme_tables.update(readme, RESULTS)
    console.print(f"updated the generated tables of {readme}")


if __name__ == "__main__":
    main(sys.argv[1:])
