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


def open_floor(side: int, robots: int, seed: int):
    """A ``side`` x ``side`` floor without obstacles and ``robots`` robots at random
    distinct starts and goals."""
    rng = np.random.default_rng(seed)
    world = World(np.zeros((side, side, 1), dtype=bool))
    cells = [(int(c) % side, int(c) // side, 0) for c in rng.choice(side * side, 2 * robots, replace=False)]
    return world, make_scenario(world, [Robot(f"r{k}", cells[k], cells[robots + k]) for k in range(robots)])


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
    world, sc = open_floor(20, 60, seed=4)
    # Every plan seems to need more time than the 30 s limit leaves: the search returns
    # with its first plan instead of refining for 30 s.
    # (The plan is written however late: the test is of the search's stop.)
    monkeypatch.setattr(mapf, "FINISHING_FACTOR", 1e12)
    monkeypatch.setattr(mapf, "LIMIT_SLACK_S", float("inf"))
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


def test_the_seconds_left_for_the_flight_stop_a_search_only_once_it_has_a_plan():
    from paretoswarm.budget import Deadline
    from paretoswarm.planning.planner import leaving

    asked = []
    work = Deadline(5.0)

    def progress(*args):
        return asked.append(args) or False

    stop = leaving(10.0, work, progress)  # all of the time is within the last 10 s
    assert stop("search", 1, None, 0.1) is False and asked  # no plan yet: it goes on
    assert stop("improve", 2, 40, 0.2) is True  # a plan: the rest is the flight's
    assert leaving(1.0, work, progress)("improve", 3, 40, 0.3) is False  # 5 s left of 5
    assert leaving(0.0, work, progress) is progress and leaving(5.0, Deadline.never(), None) is None


def test_a_first_plan_may_use_the_seconds_kept_for_the_flight():
    world, sc = open_floor(16, 40, seed=5)
    # More seconds asked for the flight than the limit has: the first plan is still
    # searched for and written, and no improvement runs past it.
    p = ps.plan(sc, solver="mapf", time_limit=30, after_first=60.0)
    assert validate_plan(p, world.blocked) == []
    assert p.solver["total_time_s"] < 15, p.solver


def test_a_plan_too_long_to_finish_within_the_limit_is_refused_unless_interrupted():
    import pytest
    from paretoswarm.budget import Deadline
    from paretoswarm.errors import LimitReachedError

    per_cell = 1e-6  # 500 drones x 5,000 steps: about 12.5 s of finishing
    with pytest.raises(LimitReachedError, match="robot-steps needs about 12.5 s.*larger --time-limit"):
        mapf.refuse_if_too_late(Deadline(2.0), 0.5, 500, 4999, per_cell)
    mapf.refuse_if_too_late(Deadline(30.0), 0.5, 500, 4999, per_cell)  # time enough
    mapf.refuse_if_too_late(Deadline.never(), 0.0, 500, 4999, per_cell)  # no limit


def test_a_search_stopped_by_its_caller_keeps_its_plan_and_one_stopped_for_time_refuses_a_late_one(monkeypatch):
    import pytest
    from paretoswarm.budget import Deadline
    from paretoswarm.errors import LimitReachedError

    world, sc = open_floor(12, 20, seed=6)
    # A search so short that it may end before any progress report: one more report of
    # its plan after it, as the core makes them (a true answer cancels the stop).
    solve = mapf.solve_mapf

    def solve_and_report(*args, **kwargs):
        out = solve(*args, **kwargs)
        if not kwargs["stop"].cancelled and kwargs["progress"]("improve", 0.0, 1, out["makespan"], None):
            kwargs["stop"].cancel()
        return out

    monkeypatch.setattr(mapf, "solve_mapf", solve_and_report)
    # Ctrl-C (the caller's progress says stop) at the first plan, from when on every plan
    # seems to need forever to finish: the best plan so far is kept.
    monkeypatch.setattr(mapf, "FINISHING_FACTOR", 0.0)

    def interrupt(phase, nodes, makespan, elapsed):
        if makespan is not None:
            monkeypatch.setattr(mapf, "FINISHING_FACTOR", 1e12)
            return True
        return False

    kept = mapf.plan_mapf(sc, Deadline(30.0), interrupt, "asked for")
    assert validate_plan(kept, world.blocked) == [] and mapf.FINISHING_FACTOR == 1e12
    # The planner's own stop for the finishing time: the late plan is refused in one line.
    monkeypatch.setattr(mapf, "FINISHING_FACTOR", 1e12)
    with pytest.raises(LimitReachedError, match="a larger --time-limit gives it"):
        mapf.plan_mapf(sc, Deadline(30.0), None, "asked for")
