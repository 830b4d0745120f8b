"""Benchmark instances: the thesis's drone runs on its 16x27x7 maps and the first N rows of
MovingAI scenarios.

The thesis's benchmark gives six starts and goals; drones 6 and 7 (for the 8-drone target) and drones
8..15 (for 16 drones) are added here, placed the same way (opposite corners and edges,
crossing the map), so the instances stay reproducible.
"""

from __future__ import annotations

from pathlib import Path

from paretoswarm import load_map
from paretoswarm.formats import scenario_from_movingai
from paretoswarm.request import Request
from paretoswarm.scenario import Robot, Scenario, make_scenario

# The repository's own copy of the benchmark data (tests/data/README.md: source, licence).
DATA = Path(__file__).resolve().parents[1] / "tests" / "data"
THESIS_MAPS = DATA / "thesis-maps"
MOVINGAI = DATA / "movingai"

# (start, goal) per drone; the first six are the benchmark's S[k] -> G[k].
THESIS_DRONES = [
    ((14, 1, 0), (1, 25, 6)),
    ((1, 1, 0), (14, 25, 6)),
    ((1, 25, 6), (14, 1, 0)),
    ((14, 25, 6), (1, 1, 0)),
    ((1, 1, 6), (14, 25, 0)),
    ((14, 1, 6), (1, 25, 0)),
    ((7, 1, 0), (8, 25, 6)),
    ((8, 25, 0), (7, 1, 6)),
    ((1, 5, 3), (14, 21, 3)),
    ((14, 5, 3), (1, 21, 3)),
    ((1, 21, 0), (14, 5, 6)),
    ((14, 21, 0), (1, 5, 6)),
    ((7, 1, 3), (8, 25, 3)),
    ((8, 1, 3), (7, 25, 3)),
    ((7, 25, 0), (8, 1, 6)),
    ((8, 25, 6), (7, 1, 0)),
]


def nearest_free(world, cell, taken):
    """``cell`` or, when it is blocked or taken, the first free untaken cell by L1 distance
    (ties in x, y, z order), so the added drones fit maps with obstacles."""
    for radius in range(sum(world.dims)):
        for dx in range(-radius, radius + 1):
            for dy in range(-(radius - abs(dx)), radius - abs(dx) + 1):
                rz = radius - abs(dx) - abs(dy)
                for dz in sorted({-rz, rz}):
                    c = (cell[0] + dx, cell[1] + dy, cell[2] + dz)
                    if world.in_bounds(c) and world.is_free(c) and c not in taken:
                        return c
    raise ValueError(f"no free cell near {cell}")


def thesis(map_name: str, n: int, paths: int, **fleet) -> Scenario:
    """Drones 0..n-1 of THESIS_DRONES on a thesis map, m = ``paths`` candidates each
    (added drones moved to the nearest free cell where the map blocks them); the fleet as a
    user gets it (drones under the envelope model), or as ``fleet`` chooses."""
    world = load_map(THESIS_MAPS / f"{map_name}.map")
    robots, starts, goals = [], set(), set()
    for k, (s, g) in enumerate(THESIS_DRONES[:n]):
        s, g = nearest_free(world, s, starts), nearest_free(world, g, goals)
        starts.add(s)
        goals.add(g)
        robots.append(Robot(f"d{k}", s, g))
    source = str(THESIS_MAPS / f"{map_name}.map")
    return make_scenario(world, robots, request=Request(paths=paths), source=source, **fleet)


def movingai(map_name: str, agents: int, paths: int = 1) -> Scenario:
    """The first ``agents`` rows of ``MAP-random-1.scen``."""
    return scenario_from_movingai(
        MOVINGAI / f"{map_name}.map", MOVINGAI / f"{map_name}-random-1.scen", agents, Request(paths=paths)
    )
