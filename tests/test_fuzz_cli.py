"""The fast sample of the command-line fuzz harness (``tests/fuzz/fuzz_cli.py``; ``make
fuzz`` runs all of it): no failure in the hardened modules, no hang, no write through a
link. Failures of the files being restructured (cli.py, scenario.py, ...) are reported by the
harness and not held against this test."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent / "fuzz"))

import fuzz_cli  # noqa: E402


def test_the_fast_sample_finds_no_failure_outside_the_command_line(tmp_path):
    report = tmp_path / "cli.json"
    code = fuzz_cli.main(["--fast", "--timeout", "120", "--report", str(report)])
    import json

    summary = json.loads(report.read_text())["summary"]
    assert summary["runs"] == len(fuzz_cli.FAST_FAMILIES)
    assert code == 0 and summary["outside_restructured"] == 0, summary["by_command_and_cause"]


def test_the_judge_tells_a_module_failure_from_the_command_lines():
    cli = fuzz_cli.Outcome("paths", "name:markup", [], 1, ["traceback"], "cli.py:83", "MarkupError")
    module = fuzz_cli.Outcome("plan", "output:proc", [], 1, ["traceback"], "output.py:120", "OSError")
    hang = fuzz_cli.Outcome("plan", "number:x", [], None, ["hang"])
    names = fuzz_cli.Outcome("plan", "name:bell", [], 0, ["invalid plan"], "", "robots[0].name 'r' holds")
    assert [fuzz_cli.outside_restructured(o) for o in (cli, module, hang, names)] == [False, True, True, False]
    assert fuzz_cli._where('File "/x/paretoswarm/output.py", line 7, in f\nFile "/x/rich/markup.py", line 1') == (
        "output.py:7"
    )
