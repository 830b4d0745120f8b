"""The sweep's progress bar: runs done, failed and remaining, and the Dask dashboard."""

from __future__ import annotations

from contextlib import contextmanager

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn


@contextmanager
def sweep_display(console: Console):
    """Yields ``(on_start, on_done)`` for `runner.execute`; draws on ``console``."""
    columns = (
        TextColumn("sweep"),
        BarColumn(),
        TextColumn("{task.completed}/{task.total} done, {task.fields[failed]} failed, {task.fields[left]} remaining"),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
    )
    with Progress(*columns, console=console, transient=False) as display:
        state = {"task": None, "failed": 0}

        def on_start(todo: int, skipped: int, dashboard: str | None) -> None:
            if skipped:
                console.print(f"{skipped} runs already in the results: skipped", soft_wrap=True)
            if dashboard:
                console.print(f"Dask dashboard: {dashboard}", soft_wrap=True)
            if todo:
                state["task"] = display.add_task("sweep", total=todo, failed=0, left=todo)

        def on_done(row: dict) -> None:
            state["failed"] += not row.get("success")
            task = display.tasks[0]
            display.update(state["task"], advance=1, failed=state["failed"], left=int(task.total - task.completed - 1))

        yield on_start, on_done
