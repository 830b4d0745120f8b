"""The MAPF planner's share of the deadline: the command's time counts from the process's
start, and the search leaves the time the work after it needs (measured per robot-step
when the planner starts)."""

from __future__ import annotations

import subprocess
import sys
import time

import numpy as np
import paretoswarm as ps
from paretoswarm.budget import process_started
from paretoswarm.generate import cluttered_room
from paretoswarm.planning import mapf
from paretoswarm.scenario import Robot, make_scenario
from paretoswarm.validate import validate_plan
from paretoswarm.world import World


def test_process_started_counts_a_commands_start_up_and_not_a_test_process_age():
    # Inside this test process (not the command line) the time counts from now.
    before = time.perf_counter()
    assert before <= process_started() <= time.perf_counter()
    # The command line's process that slept before asking sees that sleep (10 ms ticks).
    code = (
        "import sys, time; sys.argv = ['/usr/bin/paretoswarm']; time.sleep(0.3); "
        "from paretoswarm.budget import process_started as p; print(time.perf_counter() - p())"
    )
    age = float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout)
    assert 0.29 <= age < 60


def test_finishing_time_grows_with_the_plan_and_the_measured_cost():
    per_cell = mapf.seconds_per_cell()
    assert 0 < per_cell < 1e-3
    small = mapf.finishing_seconds(100, 50, per_cell)
    assert mapf.finishing_seconds(200, 50, per_cell) == 2 * small
    assert mapf.finishing_seconds(100, 101, per_cell) == 2 * small
    assert mapf.finishing_seconds(100, 50, 2 * per_cell) == 2 * small


def test_a_search_whose_plan_would_not_leave_time_to_finish_stops_at_its_first_plan(monkeypatch):
    rng = np.random.default_rng(4)
    side, robots = 20, 60
    world = World(np.zeros((side, side, 1), dtype=bool))
    cells = [(int(c) % side, int(c) // side, 0) for c in rng.choice(side * side, 2 * robots, replace=False)]
    sc = make_scenario(world, [Robot(f"r{k}", cells[k], cells[robots + k]) for k in range(robots)])
    # Every plan seems to need more time than the 30 s limit leaves: the search returns
    # with its first plan instead of refining for 30 s.
    monkeypatch.setattr(mapf, "FINISHING_FACTOR", 1e12)
    p = ps.plan(sc, solver="mapf", objective="sum_of_costs", time_limit=30)
    assert validate_plan(p, world.blocked) == []
    assert p.solver["total_time_s"] < 15, p.solver


def test_generated_rooms_place_the_default_drones_outside_each_others_envelope():
    for seed in (0, 1):
        sc = cluttered_room(120, seed=seed)
        rxy, rz = sc.fleet.grown
        cell = np.asarray(sc.world.cell_size)
        for ends in ([r.start for r in sc.robots], [r.goal for r in sc.robots]):
            at = np.asarray(ends, dtype=float) * cell
            d = at[:, None, :] - at[None, :, :]
            inside = (d[..., 0] / rxy) ** 2 + (d[..., 1] / rxy) ** 2 + (d[..., 2] / rz) ** 2 < 1
            assert inside.sum() == len(ends), "only each drone itself"
