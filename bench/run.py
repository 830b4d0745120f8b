"""Run every benchmark: `make bench`. Prints a table per benchmark and writes CSV files
under bench/results/, each naming the machine it was measured on."""

from __future__ import annotations

import csv
import inspect
import sys
from pathlib import Path

from rich.console import Console
from rich.table import Table

sys.path.insert(0, str(Path(__file__).parent))

import bench_astar  # noqa: E402
import bench_compare  # noqa: E402
import bench_coordination  # noqa: E402
import bench_flight  # noqa: E402
import bench_force  # noqa: E402
from machine import machine  # noqa: E402

RESULTS = Path(__file__).parent / "results"
BENCHMARKS = {
    "astar": bench_astar.run,
    "coordination": bench_coordination.run,
    "force": bench_force.run,
    "compare": bench_compare.run,
    "flight": bench_flight.run,
    "flight_envelope": bench_flight.run_envelope,
}


def report(name: str, rows: list[dict], console: Console, host: str) -> None:
    if not rows:
        return
    table = Table(title=f"{name} — {host}")
    for key in rows[0]:
        table.add_column(key, justify="right")
    for row in rows:
        table.add_row(*(str(v) for v in row.values()))
    console.print(table)
    RESULTS.mkdir(exist_ok=True)
    path = RESULTS / f"{name}.csv"
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=["machine", *rows[0]])
        writer.writeheader()
        for row in rows:
            writer.writerow({"machine": host, **row})
    console.print(f"wrote {path}")


def main(selected: list[str]) -> None:
    console = Console(width=160)
    host = machine()
    for name in selected or list(BENCHMARKS):
        result = BENCHMARKS[name]()
        tables = result if inspect.isgenerator(result) else [(name, result)]
        for table, rows in tables:  # a generator reports each table as soon as it is measured
            report(table, rows, console, host)


if __name__ == "__main__":
    main(sys.argv[1:])
