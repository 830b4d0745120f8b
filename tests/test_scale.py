"""One `plan` for every fleet size: auto's choice, MAPF plans through the independent
validator under every collision model, the time limit for the whole call, determinism."""

from __future__ import annotations

import time

import numpy as np
import paretoswarm as ps
import pytest
from paretoswarm.errors import LimitReachedError, NoSolutionError
from paretoswarm.request import Request
from paretoswarm.scenario import Robot, Scenario, make_scenario
from paretoswarm.validate import validate_plan
from paretoswarm.world import World


def random_scenario(
    side: int, robots: int, density: float, seed: int, planes: int = 1, collision: str = "cell", cell: float = 1.0
) -> Scenario:
    """A random map with `robots` robots on distinct free start and goal cells."""
    rng = np.random.default_rng(seed)
    blocked = rng.random((side, side, planes)) < density
    free = np.argwhere(~blocked)
    picks = rng.choice(len(free), size=2 * robots, replace=False)
    cells = [tuple(int(v) for v in free[k]) for k in picks]
    world = World(blocked, cell_size=(cell, cell, cell))
    bots = [Robot(f"r{i}", cells[i], cells[robots + i]) for i in range(robots)]
    return make_scenario(world, bots, collision=collision, radius_xy=0.15, radius_z=0.3)


def solvable_random_scenario(side, robots, density, seed, **kw) -> Scenario:
    for s in range(seed, seed + 50):
        sc = random_scenario(side, robots, density, s, **kw)
        try:
            ps.candidate_paths(sc, paths=1)
        except NoSolutionError:
            continue
        return sc
    raise AssertionError("no connected random instance")


def test_auto_coordinates_small_fleets_and_plans_large_ones_with_mapf():
    small = solvable_random_scenario(12, 4, 0.1, 1)
    large = solvable_random_scenario(24, 40, 0.1, 2)
    p_small = ps.plan(small, time_limit=10)
    p_large = ps.plan(large, time_limit=10)
    assert p_small.planner["ran"].startswith("coordination")
    assert p_small.robots[0].path is not None
    assert p_large.planner["ran"].startswith("mapf") and "more than" in p_large.planner["why"]
    assert all(r.path is None and r.path_index is None for r in p_large.robots)
    for p, sc in ((p_small, small), (p_large, large)):
        assert validate_plan(p, sc.world.blocked) == []
        assert p.lower_bound_makespan <= p.makespan and p.lower_bound_sum <= p.sum_of_costs


def test_auto_turns_to_mapf_where_fixed_paths_admit_no_coordination():
    # A corridor with one side pocket: two robots swap ends. Their only candidate paths run
    # along the corridor, which no timing can coordinate; stepping into the pocket can.
    blocked = np.ones((5, 2, 1), dtype=bool)
    blocked[:, 0, 0] = False
    blocked[2, 1, 0] = False
    world = World(blocked)
    robots = [Robot("a", (0, 0, 0), (4, 0, 0)), Robot("b", (4, 0, 0), (0, 0, 0))]
    sc = make_scenario(world, robots, request=Request(paths=1))
    with pytest.raises(NoSolutionError):
        ps.plan(sc, solver="exact", time_limit=5)
    p = ps.plan(sc, time_limit=5)
    assert p.planner["ran"].startswith("mapf") and "fixed paths gave no plan" in p.planner["why"]
    assert validate_plan(p, world.blocked) == []
    assert any((2, 1, 0) in r.schedule for r in p.robots), "someone steps aside into the pocket"


@pytest.mark.parametrize("collision", ["cell", "strict", "envelope"])
def test_mapf_plans_validate_under_every_collision_model(collision):
    for seed in range(6):
        sc = solvable_random_scenario(10, 12, 0.15, 10 * seed, planes=3, collision=collision, cell=0.2)
        try:
            p = ps.plan(sc, solver="mapf", time_limit=5, seed=seed)
        except NoSolutionError:  # unreachable goals, or starts inside each other's envelope
            continue
        assert p.collision == collision
        assert validate_plan(p, sc.world.blocked) == [], (collision, seed)


def test_mapf_is_deterministic_for_a_seed():
    # Without a deadline the search runs to exhaustion: the same work, so the same plan.
    # (Under a deadline an anytime search returns what it reached; docs/mapf.md, `--seed`.)
    from paretoswarm import _core

    sc = solvable_random_scenario(8, 6, 0.1, 5)
    starts, goals = [r.start for r in sc.robots], [r.goal for r in sc.robots]
    runs = [_core.solve_mapf(sc.world.grid, starts, goals, stop=None, refine=False, seed=3) for _ in range(2)]
    assert runs[0]["stats"]["exhausted"] and runs[0]["cells"] == runs[1]["cells"]
    a = ps.plan(sc, solver="mapf", time_limit=5, seed=3)
    b = ps.plan(sc, solver="mapf", time_limit=5, seed=3)
    assert [r.schedule for r in a.robots] == [r.schedule for r in b.robots]


def test_the_time_limit_holds_for_a_large_instance():
    sc = solvable_random_scenario(64, 600, 0.1, 7)
    started = time.perf_counter()
    try:
        p = ps.plan(sc, time_limit=1.0)
        assert validate_plan(p, sc.world.blocked) == []
    except LimitReachedError:
        pass
    assert time.perf_counter() - started <= 1.5


def test_a_stop_request_returns_the_best_plan_so_far_or_says_there_is_none():
    sc = solvable_random_scenario(40, 200, 0.1, 9)
    started = time.perf_counter()
    try:
        p = ps.plan(sc, solver="mapf", time_limit=30, progress=lambda *_: time.perf_counter() - started > 0.3)
        assert validate_plan(p, sc.world.blocked) == []
    except LimitReachedError as e:
        assert "stopped" in str(e)
    assert time.perf_counter() - started < 5
