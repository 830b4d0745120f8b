"""A benchmark's rows as a table on the console and a CSV under bench/results/, the
machine named in every row."""

from __future__ import annotations

import csv
import io
from pathlib import Path

from paretoswarm.output import atomic_write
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
    path = atomic_write(RESULTS / f"{name}.csv", _csv(rows, list(rows[0]), host))
    console.print(f"wrote {path}")


def _csv(rows: list[dict], keys: list[str], host: str) -> str:
    """The rows' ``keys`` as CSV text, the machine first in every row."""
    text = io.StringIO(newline="")
    writer = csv.DictWriter(text, fieldnames=["machine", *keys], extrasaction="ignore")
    writer.writeheader()
    writer.writerows({"machine": host, **row} for row in rows)
    return text.getvalue()


def write_csv_and_markdown(name: str, rows: list[dict], keys: list[str], host: str, caption: str) -> None:
    """bench/results/NAME.csv (the machine in every row) and NAME.md: the table of ``keys``
    under ``host``; ``caption`` (how the rows were measured)."""
    atomic_write(RESULTS / f"{name}.csv", _csv(rows, keys, host))
    lines = [f"{host}; {caption}", ""]
    lines += ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    lines += ["| " + " | ".join("" if r.get(k) is None else str(r.get(k)) for k in keys) + " |" for r in rows]
    atomic_write(RESULTS / f"{name}.md", "\n".join(lines) + "\n")
    print(f"wrote {RESULTS / f'{name}.csv'} and {RESULTS / f'{name}.md'}")


def stored_rows(name: str) -> list[dict]:
    """The rows of bench/results/NAME.csv, each with the machine it was measured on (empty
    when there is none)."""
    path = RESULTS / f"{name}.csv"
    if not path.is_file():
        return []
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def merged(stored: list[dict], rows: list[dict], key: tuple[str, ...], fresh=lambda row: True) -> list[dict]:
    """``stored`` rows with ``rows`` in place of those of the same ``key`` fields, and after
    them those that are new: a run of a few rows (a filter) keeps the others' measurements.
    A row for which ``fresh`` is false (e.g. a tool that was not there) keeps the stored one."""

    def key_of(row: dict) -> tuple[str, ...]:
        return tuple(str(row.get(k)) for k in key)

    new = {key_of(r): r for r in rows if fresh(r)}
    out = [new.pop(key_of(r), r) for r in stored]
    known = {key_of(r) for r in out}
    return out + [r for r in rows if key_of(r) in new or key_of(r) not in known]
