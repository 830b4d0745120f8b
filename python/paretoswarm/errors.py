"""The exception classes of paretoswarm. The Rust core's errors arrive as these too.

The CLI turns every `ParetoswarmError` into one line on stderr and an exit code:
2 for bad input (or an output location that cannot be written), 3 for a problem without a
solution.
"""

from __future__ import annotations

from pathlib import Path


class ParetoswarmError(Exception):
    """Base class: something the user can fix, reported in one line."""

    exit_code = 2


class InvalidInputError(ParetoswarmError, ValueError):
    """The input does not describe a valid problem."""


class FormatError(InvalidInputError):
    """A file is malformed; the message names the file and, where known, the line."""

    def __init__(self, path: str | Path, line: int | None, problem: str):
        self.path = str(path)
        self.line = line
        self.problem = problem
        where = f"{self.path}:{line}" if line is not None else self.path
        super().__init__(f"{where}: {problem}")


class NoSolutionError(ParetoswarmError):
    """The input is valid but has no solution (unreachable goal, deadlock, ...)."""

    exit_code = 3


class LimitReachedError(NoSolutionError):
    """A search hit its time or node limit before it found or ruled out a solution."""


class OutputError(ParetoswarmError):
    """An output file or folder cannot be written (missing folder, no permission, full disk)."""
