"""The typer application, the consoles and the rules every command shares: one line on
stderr for every user error (exit 2 bad input or output location, 3 no solution, 130
interrupted), results on stdout unless quiet, nothing read from an input file ever taken
as markup.

Start-up is kept short: this module imports only typer and the standard library; each
command imports what it needs (numpy, pydantic, matplotlib, plotly, the core) when it runs.
"""

from __future__ import annotations

import math
import sys
from enum import StrEnum
from typing import Annotated

import typer

from ..errors import ParetoswarmError
from ..fleet import MAX_METRES

app = typer.Typer(
    name="paretoswarm",
    help="Plan collision-free, time-optimal coordinations for robot fleets in 3D grid worlds.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    # Plain help (click's formatter): rich's help renderer imports markdown-it and takes
    # half a second before anything is printed.
    rich_markup_mode=None,
    # Click wraps help at 80 columns by default, even on a wide terminal.
    context_settings={"max_content_width": 120},
)

#: Rows of a robot table printed on the terminal; the plan file has them all.
TABLE_ROWS = 20


class _State:
    quiet = False
    _out = None
    _err = None

    @property
    def out(self):
        """The console for results (stdout); created on first use, since rich is slow to import."""
        if self._out is None:
            self._out = _console(sys.stdout, stderr=False)
        return self._out

    @property
    def err(self):
        if self._err is None:
            self._err = _console(sys.stderr, stderr=True)
        return self._err


def _console(stream, stderr: bool):
    from rich.console import Console

    # One message, one line, whatever the path lengths; a table piped to a file or another
    # program is not cut at 80 columns (rich's default width without a terminal).
    width = None if stream.isatty() else 10_000
    return Console(stderr=stderr, highlight=False, soft_wrap=True, width=width)


state = _State()


def live_display() -> bool:
    """Whether to show a spinner on stderr: not when quiet, and only on a terminal (piped
    into a log, the finished display left a blank line before the error that followed)."""
    return not state.quiet and state.err.is_terminal


def say(*items, **kwargs) -> None:
    """Print a result line or table unless quiet. An item may be a function that makes it
    (a table), so that quiet does not even import rich. A line is never read as markup and
    its control characters are shown as escapes (a name or a path from an input file)."""
    if not state.quiet:
        shown = (item() if callable(item) else item for item in items)
        state.out.print(*(safe(x) if isinstance(x, str) else x for x in shown), markup=False, **kwargs)


def safe(text) -> str:
    """``text`` as it may reach a terminal (`paretoswarm.names.terminal_text`, never cut)."""
    from ..names import terminal_text

    return terminal_text(text, None)


def warn(message: str) -> None:
    """A warning on stderr (shown even when quiet)."""
    state.err.print(safe(f"paretoswarm: warning: {message}"), markup=False, soft_wrap=True)


def pair_text(pair) -> str | None:
    """Two robots' names as "a and b", or None when there is no pair to name (a plan of one
    robot: its measures of the closest pair are empty or the robot with itself)."""
    a, b = (tuple(pair) + ("", ""))[:2]
    return f"{a} and {b}" if a and b and a != b else None


def complain(message: str) -> None:
    """A line on stderr about the result (an intrusion, an invalid plan), shown even when quiet."""
    state.err.print(safe(f"paretoswarm: {message}"), markup=False, soft_wrap=True)


def plain(text, max_chars: int | None = None) -> object:
    """``text`` as a Rich Text for a table cell or title: never read as markup, control
    characters shown as escapes (robot names, paths)."""
    from ..names import rich_text

    return rich_text(text, max_chars)


def _quiet(value: bool) -> None:
    if value:
        state.quiet = True


#: ``-q`` on every command, as well as before it.
Quiet = Annotated[
    bool,
    typer.Option(
        "--quiet", "-q", callback=_quiet, help="Print only errors and warnings (no tables, progress or notes)."
    ),
]


def _version(value: bool) -> None:
    if value:
        from .. import _core

        print(f"paretoswarm {_core.__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version and exit.")
    ] = False,
    quiet: Annotated[
        bool, typer.Option("--quiet", "-q", help="Print only errors and warnings (no tables, progress or notes).")
    ] = False,
) -> None:
    """Plan collision-free, time-optimal coordinations for robot fleets in 3D grid worlds."""
    state.quiet = quiet


def finite(low: float | None = None, high: float | None = None, above: bool = False):
    """A typer callback accepting a finite number within the bounds (None passes)."""

    def check(value):
        if value is None:
            return value
        bad = not math.isfinite(value) or (low is not None and (value <= low if above else value < low))
        bad = bad or (high is not None and value > high)
        if bad:
            lower = "" if low is None else (f"above {low:g}" if above else f"at least {low:g}")
            upper = "" if high is None else f"at most {high:g}"
            raise typer.BadParameter(
                f"must be a finite number {' and '.join(x for x in (lower, upper) if x)}, got {value}"
            )
        return value

    return check


def metres(above: bool = False):
    """A typer callback for a length in metres: finite, at least (or above) 0 and at most
    `paretoswarm.fleet.MAX_METRES`."""
    return finite(0, MAX_METRES, above=above)


#: A seed on every command that takes one: what numpy's and the planner's generators take.
MAX_SEED = (1 << 64) - 1


def seed_option(help_text: str, **kw):
    """``--seed`` of a command whose randomness is seeded: one rule everywhere."""
    return typer.Option(min=0, max=MAX_SEED, help=help_text, **kw)


def time_limit_option(value):
    """--time-limit: a number of seconds above 0, or inf for none (the rule everywhere)."""
    if value is None:
        return value
    from ..budget import check_time_limit

    try:
        return check_time_limit(value, "the time limit")
    except ParetoswarmError as e:
        raise typer.BadParameter(str(e)) from None


def count(n) -> str:
    """A count for people: exact up to a million, then like 1.2e31."""
    n = float(n)
    return f"{n:.0f}" if n < 1e6 else f"{n:.2g}".replace("e+", "e")


class CollisionName(StrEnum):
    cell = "cell"
    strict = "strict"
    envelope = "envelope"


class RobotKind(StrEnum):
    crazyflie = "crazyflie"
    point = "point"


class LocalizationSystem(StrEnum):
    mocap = "mocap"
    lighthouse = "lighthouse"
    loco = "loco"


class Interrupted(ParetoswarmError):
    """The user interrupted a command before it had a result."""

    exit_code = 130


def reflow(text: str | None) -> str | None:
    """A docstring with each paragraph on one line, so that --help wraps it at the
    terminal's width instead of at the source's line breaks (mid-sentence)."""
    if text is None:
        return None
    import inspect

    paragraphs = inspect.cleandoc(text).split("\n\n")
    return "\n\n".join(" ".join(line.strip() for line in p.splitlines()) for p in paragraphs)


def main(argv: list[str] | None = None) -> None:
    """Entry point: run the app; every user error becomes one line on stderr and an exit
    code (2 bad input or usage, 3 no solution, 130 interrupted)."""
    args = sys.argv[1:] if argv is None else list(argv)
    state.quiet = False
    try:
        code = app(args=args or ["--help"], prog_name="paretoswarm", standalone_mode=False)
    except typer.TyperException as e:  # usage errors: unknown option, bad value, ...
        _fail(f"paretoswarm: error: {e.format_message()} (see --help)", e.exit_code)
    except ParetoswarmError as e:
        _fail(f"paretoswarm: error: {e}", e.exit_code)
    except (KeyboardInterrupt, typer.Abort):
        _fail("paretoswarm: interrupted", 130)
    except BrokenPipeError:  # output piped into a program that stopped reading (head, less)
        sys.stderr.close()
        sys.exit(1)
    sys.exit(code if isinstance(code, int) else 0)


def _fail(message: str, code: int):
    from rich.console import Console

    Console(stderr=True, highlight=False, soft_wrap=True).print(safe(message), markup=False)
    sys.exit(code)
