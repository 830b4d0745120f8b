"""The flight executor (paretoswarm.refine.execute): its all-robots-at-once evaluation and
order against robot-by-robot oracles, where the delay model draws, a flight on time."""

from __future__ import annotations

import numpy as np
import paretoswarm as ps
import pytest
from paretoswarm.budget import Deadline
from paretoswarm.refine import refine
from paretoswarm.refine.execute import _Clocks, _Rests, _Stacked, fly, leg_starts
from paretoswarm.refine.flight import evaluate
from paretoswarm.scenario import Robot, make_scenario
from paretoswarm.world import World


@pytest.fixture(scope="module")
def crossing():
    """Three drones crossing a small room with a pillar: turns, waits and orders."""
    blocked = np.zeros((6, 6, 1), dtype=bool)
    blocked[2, 2, 0] = True
    world = World(blocked, cell_size=(0.5, 0.5, 0.5))
    robots = [Robot("a", (0, 0, 0), (5, 5, 0)), Robot("b", (5, 5, 0), (0, 1, 0)), Robot("c", (0, 5, 0), (5, 0, 0))]
    scenario = make_scenario(world, robots, robot="crazyflie", metric=True)
    plan = ps.plan(scenario, Deadline(10))
    return scenario, plan, refine(plan, scenario.world.blocked, deadline=Deadline(20))


@pytest.fixture(scope="module")
def waiting():
    """Three drones through one crossing between four pillars: one rests at its start."""
    blocked = np.zeros((5, 5, 1), dtype=bool)
    blocked[1, 1, 0] = blocked[3, 1, 0] = blocked[1, 3, 0] = blocked[3, 3, 0] = True
    world = World(blocked, cell_size=(0.5, 0.5, 0.5))
    robots = [Robot("a", (0, 2, 0), (4, 2, 0)), Robot("b", (2, 0, 0), (2, 4, 0)), Robot("c", (4, 2, 0), (0, 2, 0))]
    scenario = make_scenario(world, robots, robot="crazyflie", metric=True)
    plan = ps.plan(scenario, Deadline(10))
    return scenario, plan, refine(plan, scenario.world.blocked, deadline=Deadline(20))


def test_all_robots_at_once_evaluate_as_each_alone(crossing):
    _, _, flight = crossing
    stacked = _Stacked(flight)
    rng = np.random.default_rng(0)
    for _ in range(50):
        tau = rng.uniform(-0.5, flight.duration + 1.0, len(flight.names))
        got = stacked.at(tau)
        for derivative in range(3):
            want = np.stack([evaluate(flight.pieces[r], tau[r : r + 1], derivative)[0] for r in range(len(tau))])
            inside = (tau >= 0) & (tau <= [flight.arrival(r) for r in range(len(tau))])
            # outside the flight the robots rest: the positions are its ends, the
            # derivatives of the end pieces are 0 there up to rounding
            assert np.abs(got[derivative][inside] - want[inside]).max(initial=0) < 1e-9
            if derivative == 0:
                assert np.abs(got[0] - want).max() < 1e-9


def test_the_order_as_clock_limits_matches_edge_by_edge(crossing):
    _, _, flight = crossing
    assert flight.order, "the crossing must order some regions"
    clocks = _Clocks(flight)
    rng = np.random.default_rng(1)
    for _ in range(200):
        tau = rng.uniform(0, flight.duration, len(flight.names))
        want = np.full(len(tau), np.inf)
        for (a, na), (b, nb) in flight.order:
            if tau[a] < flight.nodes[a][na][3] - 1e-9:
                want[b] = min(want[b], flight.nodes[b][nb][2])
        assert np.array_equal(clocks.both(tau)[0], want)


def test_delays_are_drawn_once_per_straight_run(crossing):
    _, plan, flight = crossing
    for r, robot in enumerate(plan.robots):
        route = robot.route
        turns = sum(
            1
            for k in range(1, len(route) - 1)
            if not np.array_equal(np.subtract(route[k + 1], route[k]), np.subtract(route[k], route[k - 1]))
        )
        rests = sum(1 for kind, _v, s, e, _b in flight.nodes[r][2:-1:2] if kind == "hold" and e - s > 1e-9)
        starts = leg_starts(flight, r)
        assert len(starts) >= turns + 1 and len(starts) <= turns + rests + 1
        assert np.all(np.diff(starts) > 0)


def test_on_time_without_noise_the_flight_takes_its_nominal_time(crossing):
    scenario, plan, flight = crossing
    run = fly(
        flight, delays=None, noise=0.0, blocked=scenario.world.blocked, cell_size=plan.cell_size, origin=plan.origin
    )
    assert run.completed and run.intrusions == 0 and run.obstacle_contacts == 0
    # a clock at rest takes its rate at once, and a limit where the flight rests needs no
    # braking: on time it is flown in its own time, to the tick
    assert flight.duration - 0.05 <= run.completion_time <= flight.duration + 0.05


def test_skipping_rests_moves_no_robot_and_passes_no_limit(waiting):
    """Oracle, robot by robot: a clock inside a rest goes to the rest's end or its limit,
    whichever is first; the position is the same there (a rest is a fixed point)."""
    _, _, flight = waiting
    rests, stacked = _Rests(flight), _Stacked(flight)
    spans = [
        [(s, e) for kind, _v, s, e, _b in nodes if kind == "hold" and 1e-9 < e - s < np.inf] for nodes in flight.nodes
    ]
    assert any(spans), "a drone must rest"
    rng = np.random.default_rng(3)
    moved = 0
    for _ in range(200):
        tau = rng.uniform(0, flight.duration, len(flight.names))
        limit = np.where(rng.random(len(tau)) < 0.5, np.inf, tau + rng.uniform(0, 2.0, len(tau)))
        got = rests.skip(tau, limit)
        for r, t in enumerate(tau):
            want = next((max(t, min(e, limit[r])) for s, e in spans[r] if s <= t < e), t)
            assert got[r] == want
        moved += int(np.sum(got > tau))
        assert np.abs(stacked.at(got)[0] - stacked.at(tau)[0]).max() < 1e-9
    assert moved > 0


def test_delayed_flights_skip_rests_and_keep_out_of_the_envelope(waiting):
    scenario, plan, flight = waiting
    for seed in range(3):
        run = fly(flight, seed=seed, blocked=scenario.world.blocked, cell_size=plan.cell_size, origin=plan.origin)
        assert run.completed and run.intrusions == 0 and run.obstacle_contacts == 0


def test_limits_to_brake_for_are_those_where_the_flight_moves(crossing):
    """Oracle, edge by edge: of the limits a robot may not pass yet, it brakes only for the
    ones where its own flight moves (robot by robot evaluation of the speed there)."""
    _, _, flight = crossing
    clocks = _Clocks(flight)
    speed = {}
    for (_a, _na), (b, nb) in flight.order:
        start = flight.nodes[b][nb][2]
        speed[(b, nb)] = float(np.linalg.norm(evaluate(flight.pieces[b], np.array([start]), 1)[0]))
    assert any(s > 1e-3 for s in speed.values()) and any(s < 1e-9 for s in speed.values())
    rng = np.random.default_rng(4)
    for _ in range(200):
        tau = rng.uniform(0, flight.duration, len(flight.names))
        want_all, want_moving = np.full(len(tau), np.inf), np.full(len(tau), np.inf)
        for (a, na), (b, nb) in flight.order:
            if tau[a] < flight.nodes[a][na][3] - 1e-9:
                want_all[b] = min(want_all[b], flight.nodes[b][nb][2])
                if speed[(b, nb)] > 1e-6:
                    want_moving[b] = min(want_moving[b], flight.nodes[b][nb][2])
        got_all, got_moving = clocks.both(tau)
        assert np.array_equal(got_all, want_all) and np.array_equal(got_moving, want_moving)
