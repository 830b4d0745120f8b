"""Hypothesis strategies shared by the test modules."""

from __future__ import annotations

import numpy as np
import paretoswarm as ps
from hypothesis import strategies as st
from paretoswarm.request import Request
from paretoswarm.scenario import Robot, make_scenario


@st.composite
def small_scenarios(draw, density: float = 0.2, max_paths: int = 3):
    """2-4 robots with distinct starts and goals in the largest component of a random
    3..6 x 3..6 grid; None when the grid leaves too little room."""
    shape = (draw(st.integers(3, 6)), draw(st.integers(3, 6)), 1)
    blocked = np.random.default_rng(draw(st.integers(0, 2**32 - 1))).random(shape) < density
    world = ps.World(blocked)
    labels, sizes = world.components
    if not sizes:
        return None
    cells = [tuple(int(v) for v in c) for c in np.argwhere(labels == int(np.argmax(sizes)))]
    if len(cells) < 4:
        return None
    n = draw(st.integers(2, min(4, len(cells) // 2)))
    starts = draw(st.permutations(cells))[:n]
    goals = draw(st.permutations(cells))[:n]
    robots = [Robot(f"r{i}", starts[i], goals[i]) for i in range(n)]
    return make_scenario(world, robots, request=Request(paths=draw(st.integers(1, max_paths)), time_limit=10))
