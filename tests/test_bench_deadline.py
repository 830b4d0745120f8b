"""bench/bench_deadline.py on its smallest rows: a missing map is skipped with a note, and
a run is measured (wall, CPU, the limit it kept or not, the plan's quality)."""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "bench"


@pytest.fixture
def bench(monkeypatch):
    monkeypatch.syspath_prepend(str(BENCH))
    module = importlib.import_module("bench_deadline")
    yield module
    for name in ("bench_deadline", "bench_lacam3"):
        sys.modules.pop(name, None)


def test_a_row_without_its_files_is_skipped_with_a_note(bench, monkeypatch, tmp_path):
    monkeypatch.setenv("PARETOSWARM_BENCH_DATA", str(tmp_path))
    row = bench.measure("nowhere", "no-such-map.map", "no-such.scen", 10, 1, tmp_path)
    assert row["solved"] is False and "no-such-map.map not found" in row["note"]


def test_a_run_reports_wall_cpu_and_whether_it_kept_the_limit(bench, tmp_path):
    row = bench.measure("empty", "empty-32-32.map", "empty-32-32-random-1.scen", 20, 5, tmp_path)
    assert row["solved"], row
    assert row["wall_s"] > 0 and row["cpu_s"] > 0 and row["soc_lb"] >= 1
    assert row["in_time"] == (row["wall_s"] <= 5 + bench.SLACK_S)
    assert row["over_s"] == round(row["wall_s"] - 5, 2)
