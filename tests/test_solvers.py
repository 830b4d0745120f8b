"""The coordination solvers side by side, the seed's instances, progress and stopping."""

from __future__ import annotations

import subprocess
import sys

import paretoswarm as ps
import pytest
from conftest import data_file
from hypothesis import HealthCheck, given, settings
from paretoswarm.request import Request
from paretoswarm.scenario import Robot, Scenario, make_scenario
from paretoswarm.validate import validate_plan
from strategies import small_scenarios

# The benchmark's drone instances on the seed's maps: drone k goes from S[k] to G[k] (the
# last two added the same way, as bench/instances.py does, for the 8-drone target).
S = [(14, 1, 0), (1, 1, 0), (1, 25, 6), (14, 25, 6), (1, 1, 6), (14, 1, 6), (7, 1, 0), (8, 25, 0)]
G = [(1, 25, 6), (14, 25, 6), (14, 1, 0), (1, 1, 0), (14, 25, 0), (1, 25, 0), (8, 25, 6), (7, 1, 6)]


def thesis(map_name: str, n: int, paths: int = 4) -> Scenario:
    world = ps.load_map(data_file("thesis-maps", f"{map_name}.map"))
    robots = [Robot(f"d{k}", S[k], G[k]) for k in range(n)]
    # The seed's model: robots on cells (its drones' cells are thinner than their downwash).
    return make_scenario(world, robots, request=Request(paths=paths, time_limit=30), robot="point")


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(small_scenarios(density=0.15, max_paths=1))
def test_no_solver_beats_exact_and_all_plans_validate(sc):
    if sc is None:
        return
    try:
        best = ps.plan(sc, solver="exact")
    except ps.NoSolutionError:
        for solver in ("lg", "lg2", "pp"):
            with pytest.raises(ps.NoSolutionError):
                ps.plan(sc, solver=solver)
        return
    assert best.solver["proven_optimal"]
    for solver in ("lg", "lg2", "pp", "auto"):
        try:
            p = ps.plan(sc, solver=solver)
        except ps.NoSolutionError:
            assert solver != "auto", "auto must find what exact finds"
            continue
        assert validate_plan(p, sc.world.blocked) == []
        assert p.makespan >= best.makespan, f"{solver} beat exact"
        if solver == "auto":
            assert p.makespan == best.makespan


def test_thesis_random20_six_drones_reach_the_lower_bound():
    p = ps.plan(thesis("random20", 6))
    assert p.makespan == 43 and p.solver["proven_optimal"]  # the reference needed 9.5 s
    assert p.solver["first_plan_s"] < 5


def test_thesis_oval20_four_drones_beat_the_reference_and_are_proven():
    sc = thesis("oval20", 4)
    p = ps.plan(sc, solver="exact")
    assert p.makespan <= 48 and p.solver["proven_optimal"]  # the reference's pruning gave 50
    assert validate_plan(p, sc.world.blocked) == []


@pytest.mark.parametrize("n", [6, 8])
def test_thesis_oval20_drones_through_the_one_hole_are_proven_minimal(n):
    # Five drones cross the hole one way and the rest the other: the queue with change-over
    # times bounds every combination by 49, the optimum (the unit queue saw only 47).
    p = ps.plan(thesis("oval20", n), solver="auto")
    assert p.makespan == 49 and p.solver["proven_optimal"]
    assert p.solver["lower_bound_all_combinations"] == 49 and p.solver["combinations_total"] == 4**n


def test_thesis_oval20_swapping_drones_are_explained():
    # Drones 0 and 2 swap start and goal: on shortest paths they meet head on.
    with pytest.raises(ps.NoSolutionError, match="d0 and d2 cannot be coordinated"):
        ps.plan(thesis("oval20", 3, paths=1), solver="exact")
    # auto then plans on the whole grid, where one of them steps aside
    plan = ps.plan(thesis("oval20", 3, paths=1), time_limit=4)
    assert plan.planner["ran"].startswith("mapf") and "d0 and d2 cannot be coordinated" in plan.planner["why"]


def test_a_progress_callback_that_stops_ends_the_search():
    calls = []

    def stop(phase, evaluated, best, elapsed):
        calls.append((phase, evaluated, best, elapsed))
        return True

    sc = thesis("oval20", 6)
    try:
        p = ps.plan(sc, solver="exact", progress=stop)
        assert validate_plan(p, sc.world.blocked) == []
    except ps.LimitReachedError as e:
        assert "stopped before a plan was found" in str(e)
    assert calls and calls[0][0] in ("lg2/pp", "exact")


def swapping_through_the_hole(n: int, **fleet) -> Scenario:
    """n drones on both faces of oval20 (y = 1 and y = 25), each to the mirror cell on the
    other face: every path passes the wall's one hole (bench/bench_seed_hard.py's cases)."""
    low = [(1, 0), (13, 6), (13, 0), (1, 6), (5, 0), (9, 6), (9, 0), (5, 6)]
    high = [(3, 0), (11, 6), (11, 0), (3, 6), (7, 0), (7, 6), (1, 3), (13, 3)]
    robots = []
    for k in range(n):
        (x, z), y, other = (low[k // 2], 1, 25) if k % 2 == 0 else (high[k // 2], 25, 1)
        robots.append(Robot(f"d{k}", (x, y, z), (14 - x, other, 6 - z)))
    world = ps.load_map(data_file("thesis-maps", "oval20.map"))
    return make_scenario(world, robots, request=Request(paths=4), **fleet)


@pytest.mark.parametrize("fleet", [{}, {"collision": "cell"}])
def test_stopping_at_the_first_report_keeps_the_quick_plan(fleet):
    # The first plan, of the first candidates, comes before the pair tables (a second of
    # work for these twelve drones under the envelope): stopping there keeps it.
    sc = swapping_through_the_hole(12, **fleet)
    calls = []

    def stop(*report):
        calls.append(report)
        return True

    p = ps.plan(sc, progress=stop)
    assert validate_plan(p, sc.world.blocked) == []
    assert len(calls) == 1 and calls[0][1] == 1 and calls[0][2] >= p.makespan  # one evaluated, its makespan
    assert p.solver["combinations_evaluated"] == 1 and p.solver["pair_searches"] == 0
    assert not p.solver["proven_optimal"] and p.solver["lower_bound_all_combinations"] <= p.makespan
    assert p.planner["ran"].startswith("coordination")


def test_an_exception_in_the_progress_callback_propagates():
    def boom(*_):
        raise KeyError("stop here")

    with pytest.raises(KeyError, match="stop here"):
        ps.plan(thesis("oval20", 6), solver="exact", progress=boom)


def test_a_tiny_time_limit_gives_the_best_plan_or_a_clear_error():
    sc = thesis("oval20", 6)
    try:
        p = ps.plan(sc, solver="exact", time_limit=0.05)
        assert validate_plan(p, sc.world.blocked) == []
    except ps.LimitReachedError as e:
        assert "time limit" in str(e)


@pytest.mark.parametrize("solver", ["lg", "lg2", "pp", "exact", "auto"])
def test_cli_plans_with_every_solver(tmp_path, fixtures, solver):
    out = tmp_path / "plan.json"
    cmd = [sys.executable, "-m", "paretoswarm.cli", "plan", str(fixtures / "tiny.yaml"), "-o", str(out)]
    result = subprocess.run([*cmd, "--solver", solver], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    plan = ps.Plan.load(out)
    assert plan.solver["name"] == solver
    assert validate_plan(plan, ps.load_map(plan.map).blocked) == []
