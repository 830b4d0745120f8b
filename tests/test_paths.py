"""Single-robot search: A* lengths against an independent BFS, alternatives, parallel batch."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import data_file
from hypothesis import given, settings
from hypothesis import strategies as st
from oracles import bfs_distances
from paretoswarm import NoSolutionError, World, _core, candidate_paths, load_map, load_scenario
from paretoswarm.formats import read_3dscen, read_movingai_scen


def assert_path_is_valid(world: World, path, start, goal):
    assert tuple(path[0]) == tuple(start) and tuple(path[-1]) == tuple(goal)
    for a, b in zip(path, path[1:], strict=False):
        assert sum(abs(p - q) for p, q in zip(a, b, strict=True)) == 1, (a, b)
        assert world.is_free(b)


def shortest(world: World, queries, threads=None, heuristic="l1"):
    results = _core.candidate_paths(world.grid, queries, k=1, penalty=0.0, heuristic=heuristic, threads=threads)
    return [r if isinstance(r, tuple) else r[0] for r in results]


@st.composite
def grid_and_queries(draw):
    shape = (draw(st.integers(1, 10)), draw(st.integers(1, 10)), draw(st.integers(1, 3)))
    density = draw(st.floats(0.0, 0.5))
    seed = draw(st.integers(0, 2**32 - 1))
    blocked = np.random.default_rng(seed).random(shape) < density
    free = [tuple(int(v) for v in c) for c in np.argwhere(~blocked)]
    if not free:
        blocked[0, 0, 0] = False
        free = [(0, 0, 0)]
    pairs = draw(st.lists(st.tuples(st.sampled_from(free), st.sampled_from(free)), min_size=1, max_size=8))
    return World(blocked), pairs


@settings(max_examples=150, deadline=None)
@given(grid_and_queries(), st.sampled_from(["l1", "l2"]))
def test_astar_length_equals_bfs_on_random_grids(case, heuristic):
    world, pairs = case
    dist = bfs_distances(world.blocked, [s for s, _ in pairs])
    for i, ((s, g), result) in enumerate(zip(pairs, shortest(world, pairs, heuristic=heuristic), strict=True)):
        d = dist[(i, *g)]
        if d < 0:
            assert result[0] == "NoSolutionError"
        else:
            assert_path_is_valid(world, result, s, g)
            assert len(result) - 1 == d


@pytest.mark.parametrize(
    "name", ["empty-32-32", "maze-32-32-2", "random-32-32-20", "room-32-32-4", "warehouse-10-20-10-2-1"]
)
def test_astar_matches_bfs_on_every_scen_row(name):
    world = load_map(data_file("movingai", f"{name}.map"))
    rows = read_movingai_scen(data_file("movingai", f"{name}-random-1.scen"), world)
    pairs = [(r.start, r.goal) for r in rows]
    dist = bfs_distances(world.blocked, [s for s, _ in pairs])
    for i, ((s, g), path) in enumerate(zip(pairs, shortest(world, pairs), strict=True)):
        assert not isinstance(path, tuple), path
        assert_path_is_valid(world, path, s, g)
        assert len(path) - 1 == dist[(i, *g)], f"row {rows[i].line}"


def test_astar_matches_bfs_on_3d_voxel_rows():
    world = load_map(data_file("movingai", "3d", "Simple.3dmap"))
    _, rows = read_3dscen(data_file("movingai", "3d", "Simple.3dmap.3dscen"), world)
    sample = rows[:: len(rows) // 3][:3]
    pairs = [(r.start, r.goal) for r in sample]
    dist = bfs_distances(world.blocked, [s for s, _ in pairs], chunk=1)
    for i, ((s, g), path) in enumerate(zip(pairs, shortest(world, pairs), strict=True)):
        assert_path_is_valid(world, path, s, g)
        assert len(path) - 1 == dist[(i, *g)]


def test_single_and_multi_thread_agree():
    world = load_map(data_file("movingai", "random-32-32-20.map"))
    rows = read_movingai_scen(data_file("movingai", "random-32-32-20-random-1.scen"), world)
    pairs = [(r.start, r.goal) for r in rows[:100]]
    assert _core.candidate_paths(world.grid, pairs, k=3, threads=1) == _core.candidate_paths(
        world.grid, pairs, k=3, threads=None
    )


def test_alternatives_are_distinct_valid_and_first_is_shortest(fixtures):
    sc = load_scenario(fixtures / "tiny.yaml")
    found = candidate_paths(sc, paths=4, penalty=2)
    for robot in sc.robots:
        paths = found.paths[robot.name]
        assert len({tuple(p) for p in paths}) == len(paths)
        for p in paths:
            assert_path_is_valid(sc.world, p, robot.start, robot.goal)
        dist = bfs_distances(sc.world.blocked, [robot.start])[(0, *robot.goal)]
        assert len(paths[0]) - 1 == dist


def test_penalty_spreads_paths_apart():
    world = World(np.zeros((8, 8, 1), dtype=bool))
    (paths,) = _core.candidate_paths(world.grid, [((0, 0, 0), (7, 7, 0))], k=3, penalty=2.0)
    shared = set(paths[0][1:-1]) & set(paths[1][1:-1])
    assert len(paths) == 3 and len(shared) < len(paths[0]) - 2


def test_unreachable_goal_names_the_robot(tmp_path):
    world = World(np.array([[[False], [True], [False]]]).reshape(1, 3, 1))
    (result,) = _core.candidate_paths(world.grid, [((0, 0, 0), (0, 2, 0))])
    assert result[0] == "NoSolutionError"
    from paretoswarm.scenario import Robot, make_scenario

    with pytest.raises(NoSolutionError, match="robot 'x'"):
        candidate_paths(make_scenario(world, [Robot("x", (0, 0, 0), (0, 2, 0))], check=False))
