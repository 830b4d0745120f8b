"""The fleet model, the request and the deadline: made once, safe for drones by default,
carried by the plan file, and read back unchanged."""

from __future__ import annotations

import json
import math
import time

import numpy as np
import paretoswarm as ps
import pytest
from paretoswarm.budget import Deadline
from paretoswarm.examples import example_path
from paretoswarm.fleet import CRAZYFLIE, DEFAULT_DRONE_LOCALIZATION, LOCALIZATION, TRACKING_ERROR_M, Fleet, Margin
from paretoswarm.plan import Plan
from paretoswarm.request import Request
from paretoswarm.scenario import Robot, make_scenario, resolve_fleet


def _world(planes: int, cell=None, fmt="memory"):
    blocked = np.zeros((6, 6, planes), dtype=bool)
    kw = {"cell_size": (cell,) * 3} if cell else {}
    return ps.World(blocked, format=fmt, **kw)


def test_drones_get_the_envelope_and_a_margin_by_default():
    seed_map = ps.load_scenario(example_path("doughnut.yaml"))  # the seed's 3D room in metres
    fleet = seed_map.fleet
    assert fleet.drones and fleet.collision == "envelope" and fleet.body == CRAZYFLIE
    assert fleet.margin.localization == DEFAULT_DRONE_LOCALIZATION
    assert fleet.margin.total == pytest.approx(LOCALIZATION["lighthouse"].margin + TRACKING_ERROR_M)
    assert fleet.grown == pytest.approx((0.15 + 2 * fleet.margin.total, 0.30 + 2 * fleet.margin.total))
    assert "3D world in metres" in fleet.why


def test_floors_and_worlds_in_cells_are_robots_on_cells():
    floor = resolve_fleet(_world(1), metric=False)
    voxels = resolve_fleet(_world(3), metric=False)
    for fleet in (floor, voxels):
        assert not fleet.drones and fleet.collision == "cell" and fleet.margin.total == 0
        assert fleet.body.radius_xy == 0.5  # half a 1 m cell: the cell model keeps it clear
    flat_metres = resolve_fleet(_world(1, 0.3), metric=True)
    assert not flat_metres.drones  # a 2D world in metres is a floor
    named = resolve_fleet(_world(1), metric=False, robot="crazyflie")
    assert named.drones and named.collision == "envelope" and named.why == "robot: crazyflie"


def test_every_choice_is_kept_and_bad_ones_are_refused_in_one_line():
    fleet = resolve_fleet(
        _world(3, 0.5), True, collision="strict", localization="mocap", tracking=0.01, speed=0.5, radius_z=0.4
    )
    assert (fleet.collision, fleet.margin.localization, fleet.margin.tracking) == ("strict", "mocap", 0.01)
    assert fleet.dynamics.speed == 0.5 and fleet.body.radius_z == 0.4 and fleet.body.radius_xy == 0.15
    assert resolve_fleet(_world(3, 0.5), True, margin=0.02).margin.total == 0.02
    for bad in ({"collision": "soft"}, {"robot": "tank"}, {"localization": "gps"}, {"margin": -1.0}, {"speed": 0.0}):
        with pytest.raises(ps.InvalidInputError) as e:
            resolve_fleet(_world(3, 0.5), True, **bad)
        assert "\n" not in str(e.value)


def test_the_request_takes_options_once_and_refuses_what_it_cannot_honour():
    r = Request().with_options(solver="mapf", objective="sum", seed=7, time_limit=math.inf, priority=["a"])
    assert (r.solver, r.objective, r.seed, r.time_limit, r.priority) == ("mapf", "sum_of_costs", 7, None, ("a",))
    assert r.given == ("solver", "objective", "seed", "time_limit", "priority")
    assert Request().with_options(solver=None) == Request()  # None leaves an option as it is
    for bad in (
        {"solver": "cbs"},
        {"objective": "speed"},
        {"paths": 0},
        {"seed": -1},
        {"seed": 1 << 64},
        {"time_limit": 0},
        {"time_limit": -math.inf},
        {"weights": {"a": -1.0}},
        {"priority": ["a", "a"]},
        {"colour": "red"},
    ):
        with pytest.raises(ps.InvalidInputError):
            Request().with_options(**bad)


def test_priority_and_weights_must_name_robots_of_the_scenario():
    world = _world(1)
    robots = [Robot("a", (0, 0, 0), (5, 5, 0)), Robot("b", (5, 5, 0), (0, 0, 0))]
    sc = make_scenario(world, robots)
    assert sc.with_request(priority=["b"]).request.priority == ("b",)
    with pytest.raises(ps.InvalidInputError, match="unknown robot 'c'"):
        sc.with_request(weights={"c": 1.0})


def test_a_plan_carries_its_fleet_and_request_and_reads_them_back(tmp_path):
    sc = ps.load_scenario(example_path("doughnut.yaml")).with_fleet(localization="mocap")
    sc = sc.with_request(objective="sum", seed=3)
    p = ps.plan(sc)
    assert p.fleet == sc.fleet and p.request == sc.request
    assert p.collision == "envelope" and p.envelope == sc.fleet.grown
    again = Plan.load(p.save(tmp_path / "plan.json"))
    assert again.fleet == p.fleet and again.request == p.request and again.request.given == p.request.given


def test_plans_of_earlier_formats_get_the_fleet_their_fields_describe(tmp_path):
    old = {
        "format": "paretoswarm.plan/2",
        "map": None,
        "cell_size": [1, 1, 1],
        "origin": [0, 0, 0],
        "collision": "envelope",
        "envelope": [0.25, 0.4],
        "makespan": 0,
        "sum_of_costs": 0,
        "lower_bound": 0,
        "solver": {"margin": 0.1},
        "robots": [{"name": "a", "start": [0, 0, 0], "goal": [0, 0, 0], "schedule": [[0, 0, 0]], "arrival": 0}],
    }
    p = Plan.from_json(old)
    assert p.collision == "envelope" and p.envelope == pytest.approx((0.25, 0.4)) and p.margin == 0.05
    assert p.fleet.body.radius_xy == pytest.approx(0.15) and p.request is None


def test_the_fleet_in_a_plan_file_is_read_field_by_field():
    p = Plan(
        None,
        (1, 1, 1),
        (0, 0, 0),
        "cell",
        0,
        0,
        0,
        [ps.RobotPlan("a", (0, 0, 0), (0, 0, 0), None, None, [(0, 0, 0)], 0)],
    )
    data = json.loads(p.dumps())
    for path, value in (
        (("fleet", "collision"), "soft"),
        (("fleet", "body", "radius_xy"), -1),
        (("fleet", "drones"), 1),
    ):
        bad = {**data, "fleet": {**data["fleet"], "body": dict(data["fleet"]["body"])}}
        target = bad
        for key in path[:-1]:
            target = target[key]
        target[path[-1]] = value
        with pytest.raises(ps.FormatError) as e:
            Plan.from_json(bad)
        assert "fleet" in str(e.value) and "\n" not in str(e.value)


def test_margin_words_name_their_sources():
    assert Margin("lighthouse", 0.02).describe() == "0.08 m (lighthouse 0.06 m + tracking 0.02 m)"
    assert Margin("loco", 0.02, given=0.05).describe() == "0.05 m as given"
    assert Margin().describe() == "none"
    assert Fleet().envelope is None


def test_one_deadline_is_shared_by_its_shares_and_infinity_means_none():
    d = Deadline(10.0)
    assert 9.0 < d.left() <= 10.0 and d.limited
    half = d.share(0.5)
    assert half.left() <= 5.0 + 1e-6 and half.left() < d.left()
    half.cancel()
    assert d.cancelled and d.expired() and d.stop.cancelled
    for none in (None, math.inf):
        unlimited = Deadline(none)
        assert not unlimited.limited and unlimited.left() == math.inf
        assert unlimited.at_most(0.05).left() <= 0.05
    for bad in (0, -1.0, math.nan, -math.inf, 1e12):
        with pytest.raises(ps.InvalidInputError):
            Deadline(bad)
    started = time.perf_counter() - 2.0  # a command that began 2 s ago: the limit counts from then
    assert Deadline(3.0, started).left() < 1.01
