"""bench/bench_lacam3.py without LaCAM3 itself: rows whose files are missing are skipped
with a note, LaCAM3's runs are skipped when LACAM3 is unset, and a LaCAM3 result file is
read into the columns (a stand-in binary writes one as LaCAM3 does)."""

from __future__ import annotations

import importlib
import stat
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "bench"


@pytest.fixture
def bench(monkeypatch):
    monkeypatch.syspath_prepend(str(BENCH))
    module = importlib.import_module("bench_lacam3")
    yield module
    sys.modules.pop("bench_lacam3", None)


def test_a_row_without_its_files_is_skipped_with_a_note(bench, monkeypatch, tmp_path):
    monkeypatch.setenv("PARETOSWARM_BENCH_DATA", str(tmp_path))
    rows = bench.measure("no-such-map.map", "no-such.scen", 10, 1, ["auto"], tmp_path)
    assert rows == [
        {"map": "no-such-map", "N": 10, "limit_s": 1, "planner": "-", "solved": False, "note": rows[0]["note"]}
    ]
    assert "no-such-map.map not found" in rows[0]["note"]


def test_lacam3_is_skipped_when_unset_and_read_from_its_result_file(bench, monkeypatch, tmp_path):
    monkeypatch.delenv("LACAM3", raising=False)
    monkeypatch.setattr(bench, "paretoswarm", lambda *a: {"solved": False, "wall_s": 0.1, "peak_mb": 1})
    rows = bench.measure("random-32-32-20.map", "random-32-32-20-random-1.scen", 5, 1, ["auto"], tmp_path)
    assert rows[0]["planner"] == "lacam3" and "LACAM3 is not set" in rows[0]["note"]
    # A stand-in for LaCAM3's binary: writes the result file named by -o, as LaCAM3 does.
    fake = tmp_path / "lacam3"
    fake.write_text(
        "#!/bin/sh\n"
        'while [ "$1" != "-o" ]; do shift; done\n'
        'printf "agents=5\\nsolved=1\\nsoc=60\\nsoc_lb=50\\nmakespan=14\\n'
        'comp_time_initial_solution=12\\n" > "$2"\n'
    )
    fake.chmod(fake.stat().st_mode | stat.S_IEXEC)
    monkeypatch.setenv("LACAM3", str(fake))
    rows = bench.measure("random-32-32-20.map", "random-32-32-20-random-1.scen", 5, 1, ["auto"], tmp_path)
    lacam3 = rows[0]
    assert lacam3["solved"] and lacam3["soc"] == 60 and lacam3["makespan"] == 14
    assert lacam3["first_s"] == pytest.approx(0.012) and lacam3["soc_lb"] == pytest.approx(1.2)
    assert rows[1]["planner"] == "paretoswarm auto" and not rows[1]["solved"]


def test_medians_count_solved_runs_for_quality_and_every_run_for_time(bench):
    runs = [
        {"planner": "p", "solved": True, "soc_lb": 1.5, "wall_s": 10.0, "peak_mb": 100},
        {"planner": "p", "solved": False, "wall_s": 12.0, "peak_mb": 300},
        {"planner": "p", "solved": True, "soc_lb": 1.1, "wall_s": 11.0, "peak_mb": 200},
    ]
    row = bench.median_row(runs)
    assert row["solved"] and row["runs"] == 3
    assert row["soc_lb"] == pytest.approx(1.3) and row["wall_s"] == 11.0 and row["peak_mb"] == 200


def test_a_filtered_run_replaces_its_rows_and_keeps_the_others(bench):
    stored = [
        {"map": "m", "N": "10", "limit_s": "10", "planner": "lacam3", "soc_lb": "1.1"},
        {"map": "m", "N": "10", "limit_s": "10", "planner": "paretoswarm mapf", "soc_lb": "1.3"},
        {"map": "w", "N": "20", "limit_s": "10", "planner": "paretoswarm mapf", "soc_lb": "2.0"},
    ]
    rows = [
        {"map": "m", "N": 10, "limit_s": 10, "planner": "lacam3", "solved": False, "note": bench.UNSET},
        {"map": "m", "N": 10, "limit_s": 10, "planner": "paretoswarm mapf", "soc_lb": 1.2},
        {"map": "z", "N": 5, "limit_s": 10, "planner": "paretoswarm mapf", "soc_lb": 1.0},
    ]
    out = bench.merged(stored, rows)
    assert [(r["map"], r["planner"], r["soc_lb"]) for r in out] == [
        ("m", "lacam3", "1.1"),  # LACAM3 unset: the stored measurement stays
        ("m", "paretoswarm mapf", 1.2),
        ("w", "paretoswarm mapf", "2.0"),
        ("z", "paretoswarm mapf", 1.0),
    ]


def test_the_rows_of_a_seeded_scenario_are_named_apart(bench, monkeypatch, tmp_path):
    monkeypatch.setenv("PARETOSWARM_BENCH_DATA", str(tmp_path))
    rows = bench.measure("den520d.map", "den520d-seeded-1.scen", 10, 1, ["auto"], tmp_path)
    assert rows[0]["map"] == "den520d (seeded)"


def test_a_filter_picks_rows_by_map_and_fleet_or_by_scenario(bench, monkeypatch):
    asked = []
    monkeypatch.setattr(bench, "measure", lambda m, s, n, *a: asked.append((m, s, n)) or [])
    bench.run(only=("seeded-1",))
    assert asked and all("seeded-1" in s for _, s, _ in asked)
    assert {m for m, _, _ in asked} == {"den520d.map", "Berlin_1_256.map"}
    asked.clear()
    bench.run(only=("maze-32-32-2.map:200",))
    assert asked == [("maze-32-32-2.map", "maze-32-32-2-random-1.scen", 200)]


def test_a_filtered_deadline_run_keeps_the_rows_it_did_not_measure(bench, monkeypatch, tmp_path):
    report = importlib.import_module("report")
    deadline = importlib.import_module("bench_deadline")
    monkeypatch.setattr(report, "RESULTS", tmp_path)
    row = {"map": "m", "N": 10, "limit_s": 10, "solved": True, "wall_s": 9.0, "load_1m": 1.0}
    deadline.write([row, {**row, "map": "w"}])
    deadline.write([{**row, "wall_s": 8.0}, {**row, "map": "z"}], partial=True)
    rows = report.stored_rows("deadline")
    assert [(r["map"], r["wall_s"]) for r in rows] == [("m", "8.0"), ("w", "9.0"), ("z", "9.0")]
    assert "separate runs" in (tmp_path / "deadline.md").read_text()
