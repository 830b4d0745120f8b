"""The deadline of one command: made once, when the command starts (before it reads its
input), and handed down to every part — the core's searches get its `Deadline.stop`, a
`paretoswarm._core.Stop` that every long loop polls (distance tables included); Python
phases (validation, writing, the Pareto step) ask `left`. A part that may use only a share
of the time takes `share`, which keeps the same cancel flag, so one Ctrl-C stops them all.

``None`` and ``inf`` both mean no limit, here and everywhere (the core reads them alike).
"""

from __future__ import annotations

import math
import os
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

from ._core import Stop
from .errors import InvalidInputError
from .limits import MAX_TIME_LIMIT

T = TypeVar("T")


class Deadline:
    """``seconds`` from ``started`` (a ``time.perf_counter()`` reading, default now), or
    no limit for None / inf."""

    def __init__(self, seconds: float | None = None, started: float | None = None, *, _stop=None) -> None:
        if seconds is not None and seconds != math.inf:
            if type(seconds) not in (int, float) or not 0 < seconds <= MAX_TIME_LIMIT:
                raise InvalidInputError(
                    f"the time limit must be a number of seconds above 0 and at most {MAX_TIME_LIMIT:g}, "
                    f"or inf, got {seconds}"
                )
        else:
            seconds = None
        self.started = time.perf_counter() if started is None else started
        self.seconds = seconds
        if _stop is None:
            left = None if seconds is None else max(1e-6, seconds - (time.perf_counter() - self.started))
            _stop = Stop(left)
        self.stop = _stop

    @classmethod
    def never(cls) -> Deadline:
        return cls(None)

    @property
    def limited(self) -> bool:
        return self.seconds is not None

    def elapsed(self) -> float:
        return time.perf_counter() - self.started

    def left(self) -> float:
        """Seconds left (inf without a limit; 0 once past it)."""
        remaining = self.stop.remaining()
        return math.inf if remaining is None else max(0.0, remaining)

    def expired(self) -> bool:
        return self.stop.expired()

    @property
    def cancelled(self) -> bool:
        return self.stop.cancelled

    def cancel(self) -> None:
        """Stop every part that polls this deadline or a share of it."""
        self.stop.cancel()

    def share(self, fraction: float) -> Deadline:
        """A deadline ``fraction`` of the time left from now (never later than this one),
        with this one's cancel flag."""
        stop = self.stop.share(fraction)
        return self._child(stop)

    def keeping(self, seconds: float) -> Deadline:
        """This deadline less ``seconds`` kept for what follows (never before now)."""
        return self._child(self.stop.keeping(seconds))

    def at_most(self, seconds: float) -> Deadline:
        """The sooner of this deadline and ``seconds`` from now, with this one's cancel flag."""
        return self._child(self.stop.within(seconds))

    def _child(self, stop) -> Deadline:
        child = Deadline.__new__(Deadline)
        child.started = self.started
        remaining = stop.remaining()
        child.seconds = None if remaining is None else self.elapsed() + remaining
        child.stop = stop
        return child


def check_time_limit(value: float, what: str = "time limit") -> float:
    """``value`` if it is a number of seconds in (0, `MAX_TIME_LIMIT`], or ``inf`` (no
    limit: the one meaning of infinity everywhere), else a one-line `InvalidInputError`."""
    if isinstance(value, int | float) and not isinstance(value, bool) and value == float("inf"):
        return float(value)
    if not isinstance(value, int | float) or isinstance(value, bool) or not (0 < value <= MAX_TIME_LIMIT):
        raise InvalidInputError(
            f"{what} must be a number of seconds above 0 and at most {MAX_TIME_LIMIT:g}, or inf, got {value}"
        )
    return float(value)


def process_started() -> float:
    """The ``time.perf_counter()`` reading at which this process started, when it was
    started as the ``paretoswarm`` command and the system says when (Linux:
    /proc/self/stat), else now: a command's time limit counts from its start, so that the
    interpreter's start-up and the imports before the command runs (a second and more on
    a loaded machine) are inside it. A command run inside a longer-lived process (a test,
    a notebook) counts from now."""
    now = time.perf_counter()
    if not _started_as_command():
        return now
    try:
        fields = Path("/proc/self/stat").read_text().rpartition(")")[2].split()
        ticks = int(fields[19])  # field 22 of proc(5), counted from the third
        age = time.clock_gettime(time.CLOCK_BOOTTIME) - ticks / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError, AttributeError):
        return now
    return now - min(max(age, 0.0), 60.0)


def _started_as_command() -> bool:
    """True when this process runs the command line: the ``paretoswarm`` script, or
    ``python -m paretoswarm.cli``."""
    import sys

    script = Path(sys.argv[0]) if sys.argv and sys.argv[0] else Path()
    return script.name == "paretoswarm" or script.parts[-3:] == ("paretoswarm", "cli", "__main__.py")


def interruptible(work: Callable[[], T], stop, name: str) -> T:
    """``work()`` — a core call polling ``stop`` (a `paretoswarm._core.Stop`) — in a worker
    thread named ``name``: the main thread stays free to take a Ctrl-C, which cancels
    ``stop``, and the call returns what it found so far (the core stops at its next poll),
    so an interrupt keeps the best result so far. A second Ctrl-C while it stops raises
    `KeyboardInterrupt` at once (as does the first that reaches here once ``stop`` was
    cancelled: a handler of the caller's took the first)."""
    result: dict = {}
    done = threading.Event()  # not Thread.join: an interrupted join can leave it unusable

    def run():
        try:
            result["value"] = work()
        except BaseException as e:  # re-raised in the caller's thread
            result["error"] = e
        finally:
            done.set()

    threading.Thread(target=run, name=name, daemon=True).start()
    try:
        while not done.wait(0.1):
            pass
    except KeyboardInterrupt:
        if stop.cancelled:  # a handler of the caller's took the first one: this is the second
            raise
        stop.cancel()
        done.wait()
    if "error" in result:
        raise result["error"]
    return result["value"]
