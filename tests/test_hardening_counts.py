"""The README and the Reliability page quote the counts of the last full run of the hostile
command-line harness (bench/results/fuzz_cli.json, written by ``make fuzz``), and that run
found nothing."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
COUNTS = json.loads((ROOT / "bench" / "results" / "fuzz_cli.json").read_text())


def test_the_last_full_run_found_nothing():
    kinds = ("failed", "tracebacks", "hangs", "invalid_plans", "raw_control", "through_a_link")
    assert {k: COUNTS[k] for k in kinds} == dict.fromkeys(kinds, 0)
    killed = COUNTS["kill_export"]
    assert killed["tries"] >= 50 and killed["mixed"] == 0 and killed["leftovers_after_next_run"] == 0
    assert killed["old"] + killed["new"] == killed["tries"]


@pytest.mark.parametrize("page", ["README.md", "docs/reliability.md"])
def test_the_docs_quote_the_last_full_run(page):
    text = " ".join((ROOT / page).read_text().split())  # as one line: a figure may wrap
    killed = COUNTS["kill_export"]
    for phrase in (
        f"{COUNTS['runs']:,} runs",
        f"{COUNTS['tracebacks']} tracebacks",
        f"{COUNTS['hangs']} hangs",
        f"{COUNTS['invalid_plans']} plans the validator rejects",
        f"{killed['tries']} random moments",
        f"{killed['mixed']} mixed",
        f"{killed['leftovers_after_next_run']} temporary files",
    ):
        assert phrase in text, (page, phrase)
