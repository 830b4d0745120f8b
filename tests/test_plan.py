"""Planning end to end, the plan file, and the independent validator (including faults
injected into good plans, which it must catch)."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import subprocess
import sys

import numpy as np
import paretoswarm as ps
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from paretoswarm.examples import example_path
from paretoswarm.plan import Plan
from paretoswarm.validate import validate_plan
from strategies import small_scenarios


@pytest.fixture(scope="module")
def doughnut():
    sc = ps.load_scenario(example_path("doughnut.yaml"))
    return sc, ps.plan(sc, solver="exact")


def test_doughnut_plan_is_valid_and_proven(doughnut):
    sc, p = doughnut
    assert validate_plan(p, sc.world.blocked) == []
    assert p.solver["proven_optimal"] and p.makespan >= p.lower_bound
    assert p.makespan == max(r.arrival for r in p.robots) and p.sum_of_costs == sum(r.arrival for r in p.robots)
    assert [r.name for r in p.robots] == ["cf1", "cf2", "cf3", "cf4"]
    assert all(len(r.schedule) == p.makespan + 1 for r in p.robots)


def test_plan_json_round_trip(tmp_path, doughnut):
    _, p = doughnut
    p.save(tmp_path / "plan.json")
    data = json.loads((tmp_path / "plan.json").read_text())
    assert data["format"] == "paretoswarm.plan/3" and data["robots"][0]["schedule"][0] == list(p.robots[0].start)
    loaded = Plan.load(tmp_path / "plan.json")
    assert loaded.map_sha256 == hashlib.sha256(open(p.map, "rb").read()).hexdigest()
    assert loaded == dataclasses.replace(p, map_sha256=loaded.map_sha256)


_CELL_VALUES = st.one_of(
    st.integers(-(1 << 40), 1 << 40),
    st.booleans(),
    st.floats(allow_nan=True),
    st.integers(0, 9).map(np.int64),
    st.text(max_size=2),
)
_CELLS = st.one_of(
    st.tuples(st.integers(-50, 50), st.integers(-50, 50), st.integers(0, 3)),
    st.lists(_CELL_VALUES, max_size=4),
    st.lists(st.lists(st.integers(0, 9), max_size=2), max_size=2).map(tuple),
)


@settings(max_examples=300, deadline=None)
@given(
    name=st.text(max_size=6),
    schedule=st.lists(_CELLS, max_size=5),
    path=st.none() | st.lists(_CELLS, max_size=3),
    arrival=st.integers(0, 9) | st.floats(allow_nan=True),
)
def test_a_robots_line_is_the_standard_librarys_compact_text(name, schedule, path, arrival):
    # The fast writer against the standard library, on good cells and on everything a
    # hand-made plan may hold: non-ASCII names, floats, NaN, booleans, numpy integers.
    from paretoswarm.plan import RobotPlan, _robot_json, _robot_line

    r = RobotPlan(name, (1, 2, 0), (3, 4, 0), path, None if path is None else 0, schedule, arrival)
    try:
        expected = json.dumps(_robot_json(r), separators=(",", ":"), allow_nan=False)
    except (TypeError, ValueError) as e:
        with pytest.raises(type(e)):
            _robot_line(r)
        return
    assert _robot_line(r) == expected


def _with_robot(p: Plan, k: int, **changes) -> Plan:
    robots = list(p.robots)
    robots[k] = dataclasses.replace(robots[k], **changes)
    return dataclasses.replace(p, robots=robots)


@pytest.mark.parametrize("gathered", [True, False], ids=["schedules gathered", "rows kept"])
def test_validator_catches_injected_faults(doughnut, gathered, monkeypatch):
    import paretoswarm.validate

    if not gathered:  # a plan too large to gather is read row by row
        monkeypatch.setattr(paretoswarm.validate, "GATHER_CELLS", 0)
    sc, p = doughnut
    blocked = sc.world.blocked
    r0, r1 = p.robots[0], p.robots[1]
    t = 5
    # a vertex conflict: robot 1 teleported onto robot 0's cell (also off its path)
    moved = list(r1.schedule)
    moved[t] = r0.schedule[t]
    assert validate_plan(_with_robot(p, 1, schedule=moved), blocked)
    # a jump along the path (index +2)
    jump = list(r0.schedule)
    jump[1] = r0.path[2]
    assert any("not a wait or a step" in m for m in validate_plan(_with_robot(p, 0, schedule=jump), blocked))
    # wrong arrival, wrong makespan, wrong sum
    assert any("arrival" in m for m in validate_plan(_with_robot(p, 0, arrival=r0.arrival - 1), blocked))
    assert validate_plan(dataclasses.replace(p, makespan=p.makespan + 1), blocked)
    assert any("sum_of_costs" in m for m in validate_plan(dataclasses.replace(p, sum_of_costs=0), blocked))
    # a path through an obstacle
    wall = tuple(int(v) for v in np.argwhere(blocked)[0])
    assert validate_plan(_with_robot(p, 0, path=[r0.path[0], wall, *r0.path[1:]]), blocked)


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 6), st.integers(1, 5), st.integers(1, 40), st.integers(-3, 3), st.randoms())
def test_the_validators_count_of_cells_per_step_finds_every_repeat(robots, steps, span, shift, rnd):
    # The linear check that lets a plan without vertex conflicts skip the sort, against a
    # set per step (cells from a narrow or a wide range: the count, or the sort's fallback).
    from paretoswarm.validate import _repeats_in_a_step

    scale = rnd.choice([1, 1000, 1 << 20])
    ids = np.array([[rnd.randrange(span) * scale + shift for _ in range(steps)] for _ in range(robots)])
    repeated = any(len(set(ids[:, t])) < robots for t in range(steps))
    assert _repeats_in_a_step(ids) or not repeated
    if scale == 1:
        assert _repeats_in_a_step(ids) == repeated


def test_validator_catches_a_swap_and_a_following_conflict():
    world = ps.World(np.zeros((4, 1, 1), dtype=bool))
    a = ps.RobotPlan("a", (0, 0, 0), (1, 0, 0), [(0, 0, 0), (1, 0, 0)], 0, [(0, 0, 0), (1, 0, 0)], 1)
    b = ps.RobotPlan("b", (1, 0, 0), (0, 0, 0), [(1, 0, 0), (0, 0, 0)], 0, [(1, 0, 0), (0, 0, 0)], 1)
    swap = Plan(None, (1, 1, 1), (0, 0, 0), "cell", 1, 2, 1, [a, b])
    assert any("swap" in m for m in validate_plan(swap, world.blocked))
    c = ps.RobotPlan("c", (1, 0, 0), (2, 0, 0), [(1, 0, 0), (2, 0, 0)], 0, [(1, 0, 0), (2, 0, 0)], 1)
    follow = Plan(None, (1, 1, 1), (0, 0, 0), "cell", 1, 2, 1, [a, c])
    assert validate_plan(follow, world.blocked) == []
    assert any("strict" in m for m in validate_plan(dataclasses.replace(follow, fleet="strict"), world.blocked))


def test_strict_plans_have_no_following_conflicts(doughnut):
    sc, _ = doughnut
    p = ps.plan(sc.with_fleet(collision="strict"), solver="exact")
    assert p.collision == "strict" and validate_plan(p, sc.world.blocked) == []


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(small_scenarios(), st.sampled_from(["exact", "lg", "lg2", "pp", "auto"]))
def test_every_plan_any_solver_returns_validates(sc, solver):
    if sc is None:
        return
    try:
        p = ps.plan(sc, solver=solver)
    except ps.NoSolutionError:
        return
    assert validate_plan(p, sc.world.blocked) == []
    assert p.makespan >= p.lower_bound


def run(*args):
    return subprocess.run([sys.executable, "-m", "paretoswarm.cli", *args], capture_output=True, text=True, timeout=120)


def test_cli_plan_and_validate(tmp_path, fixtures):
    out = tmp_path / "plan.json"
    result = run("plan", str(fixtures / "tiny.yaml"), "-o", str(out), "--solver", "exact")
    assert result.returncode == 0, result.stderr
    assert run("validate", str(out)).returncode == 0
    data = json.loads(out.read_text())
    data["robots"][0]["arrival"] += 1
    out.write_text(json.dumps(data))
    bad = run("validate", str(out))
    assert bad.returncode == 1 and "arrival" in bad.stderr and "Traceback" not in bad.stderr


def test_cli_plan_unsolvable_exits_3(tmp_path):
    # a corridor: two robots must swap ends, no way around
    (tmp_path / "c.map").write_text("1,1,1,1,1,1\n1,0,0,0,0,1\n1,1,1,1,1,1\n")
    (tmp_path / "s.yaml").write_text(
        "map: c.map\nrobots:\n  - {name: a, start: [1, 1, 0], goal: [4, 1, 0]}\n"
        "  - {name: b, start: [4, 1, 0], goal: [1, 1, 0]}\n"
    )
    result = run("plan", str(tmp_path / "s.yaml"), "-o", str(tmp_path / "p.json"))
    assert result.returncode == 3
    assert "a and b cannot be coordinated" in result.stderr and "Traceback" not in result.stderr
    assert "the configuration search is exhausted" in result.stderr, "auto also tried the whole grid"
    assert not (tmp_path / "p.json").exists()


def run_in(cwd, *args):
    return subprocess.run(
        [sys.executable, "-m", "paretoswarm.cli", *args], capture_output=True, text=True, timeout=120, cwd=cwd
    )


def test_plan_made_from_a_relative_path_validates_from_elsewhere(tmp_path, fixtures):
    out = tmp_path / "plan.json"
    assert run_in(fixtures, "plan", "tiny.yaml", "-o", str(out)).returncode == 0
    assert run_in(tmp_path, "validate", "plan.json").returncode == 0


@pytest.mark.parametrize(
    ("text", "words"),
    [("{not json", "not valid JSON"), ('{"format": "other"}', "not a paretoswarm plan"), ("[1]", "a JSON object")],
)
def test_validate_rejects_bad_plan_files_in_one_line(tmp_path, text, words):
    (tmp_path / "p.json").write_text(text)
    result = run_in(tmp_path, "validate", "p.json")
    assert result.returncode == 2 and words in result.stderr
    assert "Traceback" not in result.stderr and len(result.stderr.strip().splitlines()) == 1
