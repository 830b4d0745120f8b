"""A benchmark's rows as a table on the console and a CSV under bench/results/, the
machine named in every row."""

from __future__ import annotations

import csv
from pathlib import Path

from rich.console import Console
from rich.table import Table

RESULTS = Path(__file__).parent / "results"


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
