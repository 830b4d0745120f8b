"""One run in its own process, under a hard wall-clock and memory limit.

The child is forked from the (already imported) worker, so a run starts in milliseconds
instead of the ~0.7 s a fresh interpreter needs to import the package. The worker must be
a process that never calls the core (a Dask worker, or the runner's own fresh process):
a fork copies the core's thread pool without its threads, and a child using it would
wait forever.
The child:

- dies with its parent (Linux ``PR_SET_PDEATHSIG``), so killing a worker kills its run;
- may add ``memory_limit_mb`` to the address space it starts with (``RLIMIT_AS``);
- uses ``threads`` threads for the core's parallel searches (``RAYON_NUM_THREADS``);
- sends its metrics back as one JSON document through a pipe.

The parent waits at most ``time_limit`` + `GRACE_S` (the planner is given what is left of
``time_limit``, less `kinds.MARGIN_S`, and usually stops itself with its best plan), then kills the child and
records a timeout. Peak memory is the child's maximum resident set (``wait4``): the pages
it touched, including those still shared with the worker it was forked from.
"""

from __future__ import annotations

import json
import os
import resource
import select
import signal
import socket
import sys
import tempfile
import time
import traceback

# A run still going this long after its limit is killed: the planner's own stop, the
# plan's validation and the metrics fit in it; a kill is recorded within 1 s of the limit.
GRACE_S = 0.75
STATUSES = ("ok", "no_solution", "timeout", "memory", "error", "crash")


def _die_with_parent() -> None:
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass  # not Linux: an orphaned run still ends at its own time limit


def _address_space() -> int:
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[0]) * resource.getpagesize()
    except OSError:
        return 0


def _classify(exc: BaseException) -> tuple[str, str]:
    from ..errors import LimitReachedError, NoSolutionError, ParetoswarmError

    message = f"{type(exc).__name__}: {exc}"[:500]
    if isinstance(exc, MemoryError):
        return "memory", message
    if isinstance(exc, LimitReachedError):
        return "timeout", message
    if isinstance(exc, NoSolutionError):
        return "no_solution", message
    if isinstance(exc, ParetoswarmError):
        return "error", message
    return "crash", message + " | " + traceback.format_exc(limit=-3).replace("\n", " ")[-400:]


def _child(run: dict, deadline: float, write_fd: int, err_fd: int) -> None:
    """In the forked child: limits, the run, the answer. Never returns."""
    code = 0
    try:
        os.dup2(err_fd, 2)
        _die_with_parent()
        if run.get("threads", 1):  # 0: the core's default, every core
            os.environ["RAYON_NUM_THREADS"] = str(run.get("threads", 1))
        limit = _address_space() + int(run["memory_limit_mb"]) * 1024 * 1024
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
        from .kinds import KINDS

        try:
            metrics = {"status": "ok", **KINDS[run["kind"]](run, deadline)}
        except BaseException as e:  # everything becomes a recorded status
            status, message = _classify(e)
            metrics = {"status": status, "message": message, "success": False}
        payload = json.dumps(metrics, default=_jsonable).encode()
        view = memoryview(payload)
        while view:
            view = view[os.write(write_fd, view) :]
    except BaseException:
        code = 70
    finally:
        os._exit(code)


def _jsonable(value):
    if hasattr(value, "item"):  # numpy scalars
        return value.item()
    return str(value)


def run_isolated(run: dict) -> dict:
    """Execute ``run`` in a child process; the run's parameters plus its metrics, its
    ``status`` (one of `STATUSES`), ``wall_s``, peak memory, the host and worker."""
    time_limit = float(run["time_limit"])
    started = time.monotonic()
    deadline = started + time_limit
    read_fd, write_fd = os.pipe()
    err = tempfile.TemporaryFile()
    sys.stdout.flush()
    sys.stderr.flush()
    pid = os.fork()
    if pid == 0:
        os.close(read_fd)
        _child(run, deadline, write_fd, err.fileno())
    os.close(write_fd)
    chunks, timed_out = [], False
    try:
        while True:
            left = deadline + GRACE_S - time.monotonic()
            if left <= 0:
                timed_out = True
                break
            ready, _, _ = select.select([read_fd], [], [], left)
            if not ready:
                continue
            chunk = os.read(read_fd, 1 << 16)
            if not chunk:
                break
            chunks.append(chunk)
    finally:
        os.close(read_fd)
        if timed_out:
            os.kill(pid, signal.SIGKILL)
        _, wait_status, usage = os.wait4(pid, 0)
    wall = time.monotonic() - started
    metrics = _outcome(b"".join(chunks), timed_out, wait_status, err, time_limit)
    err.close()
    return {
        **run,
        **metrics,
        "wall_s": wall,
        "peak_rss_mb": usage.ru_maxrss / 1024,  # kB on Linux
        "host": socket.gethostname(),
        "worker_pid": os.getpid(),
        "finished_at": time.time(),
    }


def _outcome(payload: bytes, timed_out: bool, wait_status: int, err, time_limit: float) -> dict:
    if timed_out:
        return {"status": "timeout", "success": False, "message": f"killed at the {time_limit:g} s limit"}
    if payload:
        try:
            return json.loads(payload)
        except ValueError:
            pass
    err.seek(0)
    tail = err.read()[-400:].decode("utf-8", "replace").strip().replace("\n", " | ")
    if os.WIFSIGNALED(wait_status):
        sig = signal.Signals(os.WTERMSIG(wait_status)).name
        status = "memory" if "memory allocation" in tail else "crash"
        return {"status": status, "success": False, "message": f"killed by {sig}" + (f": {tail}" if tail else "")}
    code = os.WEXITSTATUS(wait_status)
    return {"status": "crash", "success": False, "message": f"exit code {code} without a result: {tail}"}
