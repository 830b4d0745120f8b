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


def write_csv_and_markdown(name: str, rows: list[dict], keys: list[str], host: str, caption: str) -> None:
    """bench/results/NAME.csv (the machine in every row) and NAME.md: the table of ``keys``
    under ``host``; ``caption`` (how the rows were measured)."""
    RESULTS.mkdir(exist_ok=True)
    with (RESULTS / f"{name}.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["machine", *keys], extrasaction="ignore")
        w.writeheader()
        w.writerows({"machine": host, **r} for r in rows)
    lines = [f"{host}; {caption}", ""]
    lines += ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    lines += ["| " + " | ".join("" if r.get(k) is None else str(r.get(k)) for k in keys) + " |" for r in rows]
    (RESULTS / f"{name}.md").write_text("\n".join(lines) + "\n")
    print(f"wrote {RESULTS / f'{name}.csv'} and {RESULTS / f'{name}.md'}")
