"""Sweeps: a tiny spec on a two-worker local Dask cluster, hanging, crashing and memory-hungry
runs recorded as such, resume, a worker killed mid-sweep, and the report's pictures."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys

import numpy as np
import pyarrow.parquet as pq
import pytest
from conftest import DATA, FIXTURES
from paretoswarm.errors import FormatError, InvalidInputError
from paretoswarm.sweep.isolate import GRACE_S
from paretoswarm.sweep.runner import execute, sweep
from paretoswarm.sweep.spec import SweepSpec, expand, load_spec
from paretoswarm.sweep.table import finished_ids, read_table

RANDOM_MAP = DATA / "movingai" / "random-32-32-20.map"


def write_spec(tmp_path, **fields) -> str:
    spec = {
        "name": "tiny",
        "kind": "plan",
        "instances": [{"map": str(RANDOM_MAP)}],
        "agents": [4, 8],
        "solvers": [{"solver": "lg2"}, {"solver": "pp", "paths": 2}],
        "seeds": 2,
        "time_limit": 10,
    } | fields
    path = tmp_path / "spec.yaml"
    path.write_text(json.dumps(spec))  # JSON is YAML
    return path


@pytest.fixture(scope="module")
def cluster():
    """One two-worker local cluster for the module (each sweep connects with --scheduler)."""
    import logging

    from distributed import LocalCluster

    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, silence_logs=logging.ERROR, dashboard_address=":0"
    ) as c:
        yield c


def test_tiny_spec_on_two_workers_gives_one_row_per_run(tmp_path, cluster):
    spec = write_spec(tmp_path)
    outcome = sweep(spec, tmp_path / "results", scheduler=cluster.scheduler_address)
    assert outcome.total == 2 * 2 * 2 and outcome.statuses == {"ok": 8}
    table = pq.read_table(tmp_path / "results" / "table.parquet")
    assert table.num_rows == 8
    for column in ("run_id", "instance", "agents", "solver", "seed", "status", "success", "planning_s"):
        assert column in table.column_names
    for column in ("first_solution_s", "makespan", "sum_of_costs", "makespan_lb", "soc_lb", "soc_ratio"):
        assert column in table.column_names
    for column in ("peak_rss_mb", "wall_s", "solver_expanded", "host"):
        assert column in table.column_names
    rows = table.to_pylist()
    assert sorted((r["agents"], r["solver"], r["seed"]) for r in rows) == sorted(
        (a, s, k) for a in (4, 8) for s in ("lg2", "pp") for k in (0, 1)
    )
    for r in rows:
        assert r["makespan"] >= r["makespan_lb"] > 0 and r["sum_of_costs"] >= r["soc_lb"] > 0
        assert r["soc_ratio"] == pytest.approx(r["sum_of_costs"] / r["soc_lb"])
        assert 0 < r["first_solution_s"] <= r["planning_s"] < r["wall_s"] < 10
        assert r["peak_rss_mb"] > 1
    assert len({r["worker_pid"] for r in rows}) == 2  # both workers took runs
    info = json.loads((tmp_path / "results" / "sweep.json").read_text())
    assert "cores" in info["machine"] and info["executed"] == 8


def test_seed_zero_is_the_first_rows_and_other_seeds_differ(tmp_path):
    runs = expand(load_spec(write_spec(tmp_path, agents=[5], solvers=[{"solver": "lg2"}], seeds=3)))
    again = dict(runs[1], run_id="again")
    by_id = {r["run_id"]: r for r in execute([*runs, again], serial=True).rows}
    rows = [by_id[r["run_id"]] for r in runs]
    first = subprocess.run(
        [sys.executable, "-m", "paretoswarm.cli", "plan", "--map", str(RANDOM_MAP), "--scen",
         str(DATA / "movingai" / "random-32-32-20-random-1.scen"), "--agents", "5", "--solver", "lg2",
         "-o", str(tmp_path / "p.json")],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert first.returncode == 0, first.stderr
    plan = json.loads((tmp_path / "p.json").read_text())
    assert rows[0]["makespan"] == plan["makespan"] and rows[0]["sum_of_costs"] == plan["sum_of_costs"]
    assert len({r["soc_lb"] for r in rows}) > 1  # other seeds draw other agents
    assert by_id["again"]["soc_lb"] == rows[1]["soc_lb"]  # same seed, same instance


def test_hanging_crashing_and_memory_hungry_runs_are_recorded_and_the_sweep_goes_on(tmp_path, cluster):
    base = {"instance": "t", "source": "scenario", "scenario": str(FIXTURES / "tiny.yaml"), "memory_limit_mb": 256}
    runs = [
        {**base, "kind": "_sleep", "time_limit": 1.0, "run_id": "a1"},
        {**base, "kind": "_crash", "time_limit": 5.0, "run_id": "a2"},
        {**base, "kind": "_alloc", "time_limit": 5.0, "run_id": "a3"},
        # a plan's thread pools and tables reserve address space beyond what they touch
        {
            **base,
            "kind": "plan",
            "solver": "auto",
            "options": "{}",
            "seed": 0,
            "time_limit": 5.0,
            "run_id": "a4",
            "memory_limit_mb": 1024,
        },  # fmt: skip
    ]
    outcome = execute(runs, tmp_path, scheduler=cluster.scheduler_address)
    by_id = {r["run_id"]: r for r in outcome.rows}
    assert by_id["a1"]["status"] == "timeout" and 1.0 <= by_id["a1"]["wall_s"] <= 1.0 + GRACE_S + 0.5
    assert by_id["a2"]["status"] == "crash" and "SIGSEGV" in by_id["a2"]["message"]
    assert by_id["a3"]["status"] == "memory"
    assert by_id["a4"]["status"] == "ok" and by_id["a4"]["success"]
    assert finished_ids(tmp_path) == {"a1", "a2", "a3", "a4"}
    assert sorted(read_table(tmp_path).column("status").to_pylist()) == ["crash", "memory", "ok", "timeout"]


def test_no_solution_and_bad_input_are_statuses_not_crashes(tmp_path):
    # a corridor: two robots must swap ends, no way around
    (tmp_path / "c.map").write_text("1,1,1,1,1,1\n1,0,0,0,0,1\n1,1,1,1,1,1\n")
    (tmp_path / "swap.yaml").write_text(
        "map: c.map\nrobots:\n  - {name: a, start: [1, 1, 0], goal: [4, 1, 0]}\n"
        "  - {name: b, start: [4, 1, 0], goal: [1, 1, 0]}\n"
    )
    (tmp_path / "bad.yaml").write_text("map: c.map\nrobots:\n  - {name: a, start: [0, 0, 0], goal: [4, 1, 0]}\n")
    run = {"kind": "plan", "instance": "swap", "source": "scenario", "solver": "auto", "options": "{}", "seed": 0,
           "time_limit": 5.0, "memory_limit_mb": 512, "run_id": "b1"}  # fmt: skip
    both = [
        run | {"scenario": str(tmp_path / "swap.yaml")},
        run | {"scenario": str(tmp_path / "bad.yaml"), "run_id": "b2"},
    ]
    swap, bad = sorted(execute(both, serial=True).rows, key=lambda r: r["run_id"])
    assert swap["status"] == "no_solution" and not swap["success"]
    assert "a and b cannot be coordinated" in swap["message"]
    assert bad["status"] == "error" and "inside an obstacle" in bad["message"]


def test_resume_runs_only_the_missing_runs(tmp_path):
    spec = write_spec(tmp_path, agents=[4], seeds=2)
    results = tmp_path / "results"
    first = sweep(spec, results, serial=True)
    assert first.total == 4 and len(first.rows) == 4
    victim = sorted((results / "runs").glob("*.parquet"))[0]
    victim.unlink()
    again = sweep(spec, results, serial=True)
    assert again.skipped == 3 and [r["run_id"] for r in again.rows] == [victim.stem]
    assert read_table(results).num_rows == 4
    assert sweep(spec, results, serial=True).rows == []


def test_a_worker_killed_mid_sweep_loses_no_finished_run(tmp_path, cluster):
    # Solvers that end by themselves, long before the limit: lg2 and pp run their branch
    # and bound to it, and on a loaded machine (the two workers share the cores with
    # whatever else runs) a run at its limit may be killed as a timeout after it, which
    # is not what this test is about (the hanging run of the test above is).
    solvers = [{"solver": "auto"}, {"solver": "mapf"}]
    spec = write_spec(tmp_path, agents=[10, 20], seeds=3, solvers=solvers)
    results = tmp_path / "results"
    killed = []

    def kill_one(row):
        if not killed:
            killed.append(row["worker_pid"])
            os.kill(row["worker_pid"], signal.SIGKILL)

    outcome = sweep(spec, results, scheduler=cluster.scheduler_address, on_done=kill_one)
    assert killed and outcome.total == 12
    ids = {r["run_id"] for r in expand(load_spec(spec), base=tmp_path)}
    assert finished_ids(results) == ids  # the killed worker's run was given to another
    failed = [r for r in read_table(results).to_pylist() if r["status"] != "ok"]
    assert not failed, [(r["agents"], r["solver"], r["status"], r.get("message")) for r in failed]


def test_bad_specs_are_one_clear_error(tmp_path):
    with pytest.raises(FormatError, match="agents"):
        load_spec(write_spec(tmp_path, agents=None))
    with pytest.raises(InvalidInputError, match="unknown solver 'nope'"):
        expand(load_spec(write_spec(tmp_path, solvers=[{"solver": "nope"}])))
    with pytest.raises(InvalidInputError, match="no map matches"):
        expand(SweepSpec.model_validate({"kind": "plan", "instances": [{"map": "missing-*.map"}], "agents": [1]}))
    (tmp_path / "bad.yaml").write_text("kind: plan\ninstances: [{map: a.map, bogus: 1}]\nagents: [1]\n")
    result = subprocess.run(
        [sys.executable, "-m", "paretoswarm.cli", "sweep", str(tmp_path / "bad.yaml"), "-o", str(tmp_path / "r")],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert "bad.yaml" in result.stderr and "Traceback" not in result.stderr


def test_sweep_commands_have_help():
    for command in ("sweep", "sweep-report"):
        result = subprocess.run(
            [sys.executable, "-m", "paretoswarm.cli", command, "--help"], capture_output=True, text=True, timeout=60
        )
        assert result.returncode == 0 and "Usage" in result.stdout, result.stderr


def test_the_command_line_does_not_import_dask_or_pyarrow():
    code = "import sys, paretoswarm.cli; print(sorted({'distributed', 'dask', 'pyarrow'} & set(sys.modules)))"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert result.stdout.strip() == "[]", result.stdout + result.stderr


def test_report_pictures_are_not_blank(tmp_path):
    spec = write_spec(tmp_path, agents=[2, 6], seeds=1)
    sweep(spec, tmp_path / "results", serial=True)
    result = subprocess.run(
        [sys.executable, "-m", "paretoswarm.cli", "sweep-report", str(tmp_path / "results"), "-o",
         str(tmp_path / "report")], capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    written = [tmp_path / "report" / name for name in ("success.png", "runtime.png", "soc_ratio.png", "report.md")]
    assert all(f"wrote {p}" in result.stdout for p in written)
    import matplotlib.image as mpimg

    for path in written[:3]:
        pixels = mpimg.imread(path)[..., :3]
        assert pixels.std() > 0.05, path  # lines, labels and ticks, not an empty canvas
        # Both solvers drawn: the line colours of the first two lines appear.
        blue, orange = np.array([0.12, 0.47, 0.71]), np.array([1.0, 0.5, 0.05])
        for colour in (blue, orange):
            assert (np.abs(pixels - colour).sum(axis=-1) < 0.1).sum() > 20, path
    md = written[3].read_text()
    assert md.count("\n| random-32-32-20 random-1 |") == 4 and "cores" in md


def test_simulate_runs_fly_the_plan_with_the_seed_as_noise_seed(tmp_path):
    spec = write_spec(
        tmp_path,
        kind="simulate",
        instances=[{"scenario": str(FIXTURES / "tiny.yaml")}],
        agents=None,
        solvers=[{"solver": "auto"}],
        seeds=[1, 2],
        simulation={"noise": 0.02},
    )
    outcome = sweep(spec, tmp_path / "results", serial=True)
    assert outcome.statuses == {"ok": 2}
    for r in outcome.rows:
        assert r["sim_success"] is True and r["sim_completion_s"] > 0 and r["sim_distance_m"] > 0
        assert r["noise"] == 0.02 and r["mode"] == "protocol" and r["robots"] == 2
    a, b = sorted(outcome.rows, key=lambda r: r["seed"])
    assert a["makespan"] == b["makespan"] and a["sim_distance_m"] != b["sim_distance_m"]  # same plan, other noise


def test_a_serial_sweep_from_a_process_that_used_the_core_does_not_hang(tmp_path):
    import paretoswarm as ps

    sc = ps.scenario_from_movingai(RANDOM_MAP, DATA / "movingai" / "random-32-32-20-random-1.scen", 10)
    ps.plan(sc, solver="pp", time_limit=5)  # starts the core's global thread pool in this process
    spec = write_spec(tmp_path, agents=[10], solvers=[{"solver": "pp"}], seeds=1, time_limit=5)
    outcome = sweep(spec, tmp_path / "results", serial=True)
    assert outcome.statuses == {"ok": 1}
