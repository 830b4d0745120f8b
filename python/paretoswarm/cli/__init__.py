"""The ``paretoswarm`` command line: parsing and printing over the library. Every user
error prints one line on stderr and exits 2 (bad input, or an output location that cannot
be written) or 3 (no solution); ``validate`` and ``check`` exit 1 for an invalid or unsafe
plan, and an interrupted ``plan`` exits 130 after saving its best plan so far."""

from __future__ import annotations

from . import flight_cmds, other_cmds, plan_tools, planning_cmds  # noqa: F401  (they register the commands)
from .app import app, count, main, reflow

for _command in app.registered_commands:
    _command.help = reflow(_command.help or _command.callback.__doc__)

#: The count format of the tables (a name tests use).
_count = count

__all__ = ["app", "main"]
