"""Run a sweep: skip the runs already in the table, execute the others in parallel on a
Dask cluster (a local one by default: one single-threaded worker process per core), and
store each run the moment it finishes.

Results are written by this process, the client, as the workers hand them back: the
workers need the spec's map files (the same paths, e.g. a shared file system) but not the
results folder. A worker that dies (``kill -9``, out of memory) loses only the runs it was
executing; the scheduler gives them to another worker, and a run that keeps killing
workers is recorded as a crash.
"""

from __future__ import annotations

import json
import os
import time
from collections import Counter
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from .isolate import run_isolated
from .machine import machine
from .spec import expand, load_spec
from .table import append_run, finished_ids, write_atomic, write_table


@dataclass
class Outcome:
    """What a sweep invocation did."""

    total: int
    skipped: int
    rows: list[dict] = field(default_factory=list)
    wall_s: float = 0.0
    dashboard: str | None = None

    @property
    def statuses(self) -> Counter:
        return Counter(r["status"] for r in self.rows)


@contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None):
    """A client of the cluster at ``scheduler``, or of a new local cluster with
    ``workers`` processes (default: one per core), each with one thread."""
    import logging

    from distributed import Client, LocalCluster

    if scheduler:
        with Client(scheduler) as client:
            yield client
        return
    n = workers or os.cpu_count() or 1
    # Dask's own logs stay quiet up to CRITICAL: a run's failure comes back as its row (crash,
    # memory, timeout), and at shutdown a worker's heartbeat racing the closing scheduler logs
    # a CommClosedError traceback at ERROR, after a command that succeeded.
    with (
        LocalCluster(
            n_workers=n, threads_per_worker=1, processes=True, silence_logs=logging.CRITICAL, dashboard_address=":0"
        ) as cluster,
        Client(cluster) as client,
    ):
        yield client


@contextmanager
def _clean_process():
    """One fresh worker process for serial sweeps. Runs are forked from it, never from this
    process: a process that has used the core's thread pool (a test session, a script) would
    fork children that wait forever on threads they do not have."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn")) as pool:
        yield pool


def _lost(run: dict, error: BaseException) -> dict:
    """The row of a run whose worker died under it (every time it was tried)."""
    return {
        **run,
        "status": "crash",
        "success": False,
        "message": f"worker lost: {type(error).__name__}: {error}"[:500],
    }


def execute(
    runs: list[dict],
    results: Path | None = None,
    scheduler: str | None = None,
    workers: int | None = None,
    serial: bool = False,
    on_start: Callable[[int, int, str | None], None] | None = None,
    on_done: Callable[[dict], None] | None = None,
) -> Outcome:
    """Execute the runs not yet in ``results`` (every run when ``results`` is None, then
    rows are only returned). ``serial`` runs them one after the other in one worker
    process (each still in its own child), without Dask. ``on_start(todo, skipped, dashboard)``
    and ``on_done(row)`` drive a progress display."""
    started = time.monotonic()
    done = finished_ids(results) if results is not None else set()
    unique = list({r["run_id"]: r for r in runs}.values())
    todo = [r for r in unique if r["run_id"] not in done]
    outcome = Outcome(total=len(unique), skipped=len(unique) - len(todo))

    def record(row: dict) -> None:
        if results is not None:
            append_run(results, row)
        outcome.rows.append(row)
        if on_done:
            on_done(row)

    if serial or not todo:
        if on_start:
            on_start(len(todo), outcome.skipped, None)
        with _clean_process() as worker:
            for run in todo:
                record(worker.submit(run_isolated, run).result())
    else:
        from distributed import as_completed

        with dask_client(scheduler, workers) as client:
            outcome.dashboard = client.dashboard_link
            if on_start:
                on_start(len(todo), outcome.skipped, outcome.dashboard)
            futures = client.map(run_isolated, todo, key=[f"run-{r['run_id']}" for r in todo], pure=False)
            by_key = {f.key: run for f, run in zip(futures, todo, strict=True)}
            for future in as_completed(futures):
                try:
                    row = future.result()
                except Exception as e:  # the worker died under this run, every time
                    row = _lost(by_key[future.key], e)
                record(row)
                future.release()
    outcome.wall_s = time.monotonic() - started
    return outcome


def sweep(
    spec_path: str | Path,
    results: str | Path,
    scheduler: str | None = None,
    workers: int | None = None,
    serial: bool = False,
    on_start=None,
    on_done=None,
) -> Outcome:
    """Expand the spec at ``spec_path`` and execute its missing runs into ``results``;
    then write the consolidated table and ``sweep.json`` (the spec, machine, timing)."""
    spec_path, results = Path(spec_path), Path(results)
    spec = load_spec(spec_path)
    runs = expand(spec, base=spec_path.parent)
    results.mkdir(parents=True, exist_ok=True)
    outcome = execute(runs, results, scheduler, workers, serial, on_start, on_done)
    write_table(results)
    info = {
        "spec": spec.model_dump(mode="json"),
        "spec_file": str(spec_path.resolve()),
        "machine": machine(),
        "scheduler": scheduler or ("serial" if serial else f"local, {workers or os.cpu_count()} workers"),
        "runs": outcome.total,
        "skipped": outcome.skipped,
        "executed": len(outcome.rows),
        "wall_s": round(outcome.wall_s, 3),
    }
    _write_json(results / "sweep.json", info)
    return outcome


def _write_json(path: Path, data: dict) -> None:
    from ..output import atomic_write

    atomic_write(path, json.dumps(data, indent=1))


__all__ = ["Outcome", "dask_client", "execute", "sweep", "write_atomic"]
