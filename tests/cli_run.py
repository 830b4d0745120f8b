"""The command line run in the test's own process, for the tests of its messages."""

from __future__ import annotations

import pytest
from paretoswarm import cli


def run_cli(capsys, *args) -> tuple[int, str, str]:
    """The command line in this process: (exit code, stdout, stderr)."""
    with pytest.raises(SystemExit) as done:
        cli.main([str(a) for a in args])
    out, err = capsys.readouterr()
    code = done.value.code
    return (0 if code is None else code), out, err


def one_line(err: str) -> bool:
    """One line on stderr and no traceback: how every refusal reads."""
    return "Traceback" not in err and len(err.strip().splitlines()) == 1
