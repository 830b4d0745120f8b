"""The results table: one small Parquet file per finished run under ``RESULTS/runs/``,
written atomically (temporary file, then rename), so a sweep killed at any moment keeps
every finished run and never a half-written one. Reading concatenates them, unifying the
columns (a field one solver does not report is null for its runs).

The same files read as one table elsewhere too, e.g. DuckDB:
``SELECT * FROM read_parquet('RESULTS/runs/*.parquet', union_by_name = true)``.
"""

from __future__ import annotations

from pathlib import Path

RUNS = "runs"
TABLE = "table.parquet"


def _run_file(results: Path, run_id: str) -> Path:
    if not run_id.isalnum():  # ids are hex digests; never let a value pick a path
        raise ValueError(f"bad run id {run_id!r}")
    return results / RUNS / f"{run_id}.parquet"


def write_atomic(table, path: Path) -> None:
    import pyarrow.parquet as pq

    from ..output import atomic_path

    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)


def append_run(results: Path, row: dict) -> Path:
    """Store one finished run (its parameters and metrics) as its own Parquet file."""
    import pyarrow as pa

    path = _run_file(results, row["run_id"])
    write_atomic(pa.Table.from_pylist([row]), path)
    return path


def finished_ids(results: Path) -> set[str]:
    """Ids of the runs already in the table (a rerun skips them)."""
    folder = results / RUNS
    if not folder.is_dir():
        return set()
    return {p.stem for p in folder.glob("*.parquet") if not p.name.startswith(".")}


def read_table(results: str | Path):
    """Every finished run as one pyarrow Table (columns unified, missing ones null)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    folder = Path(results) / RUNS
    files = sorted(p for p in folder.glob("*.parquet") if not p.name.startswith(".")) if folder.is_dir() else []
    if not files:
        return pa.table({})
    tables = [pq.read_table(p) for p in files]
    return pa.concat_tables(tables, promote_options="permissive")


def write_table(results: Path) -> Path:
    """Write the consolidated ``RESULTS/table.parquet`` (readable by pandas, polars, DuckDB)."""
    path = results / TABLE
    write_atomic(read_table(results), path)
    return path
