"""The refined flight (paretoswarm.refine): its certificate against dense sampling, its
corridors against the map, its limits, the plan's passing orders, the file format."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import paretoswarm as ps
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from paretoswarm import _core
from paretoswarm.budget import Deadline
from paretoswarm.errors import FormatError
from paretoswarm.examples import example_path
from paretoswarm.execution.adg import build_adg
from paretoswarm.refine import Flight, check_flight, refine
from paretoswarm.scenario import Robot, make_scenario
from paretoswarm.world import World


def sampled_clearance(flight: Flight, radii, steps: int = 4000) -> float:
    t = np.linspace(0, flight.duration, steps)
    p = flight.sample(t)
    unit = np.array([radii[0], radii[0], radii[1]])
    best = np.inf
    for a in range(len(p)):
        for b in range(a + 1, len(p)):
            best = min(best, float(np.sqrt((((p[a] - p[b]) / unit) ** 2).sum(axis=1)).min()))
    return best


def region_clearance(a, b, radii) -> float:
    """Least envelope units between two boxes ((lo, hi) each)."""
    (alo, ahi), (blo, bhi) = a, b
    gaps = np.maximum(0.0, np.maximum(np.subtract(blo, ahi), np.subtract(alo, bhi)))
    return float(np.sqrt(((gaps / np.array([radii[0], radii[0], radii[1]])) ** 2).sum()))


def assert_flight_is_sound(plan, world, flight: Flight) -> None:
    c = flight.certificate
    assert c.holds, c
    assert c.lower <= sampled_clearance(flight, flight.radii) + 1e-9
    v, a, j = flight.limits
    b = flight.stats["bounds"]
    assert b["v"] <= v * (1 + 1e-6) and b["a"] <= a * (1 + 1e-6) and b["j"] <= j * (1 + 1e-6)
    # sampled derivatives stay within the certified bounds
    from paretoswarm.refine.flight import evaluate

    t = np.linspace(0, flight.duration, 2000)
    for pieces in flight.pieces:
        assert np.linalg.norm(evaluate(pieces, t, 1), axis=1).max() <= b["v"] + 1e-9
    # every move inside its region, every hold at its point — a hold of at most 1e-9 s at a
    # visit the flight does not rest at is the timing's rounding, flown where the moves
    # meet (inside both moves' regions, which the move checks cover)
    for r, nodes in enumerate(flight.nodes):
        for kind, _visit, s, e, (lo, hi) in nodes:
            if np.isfinite(e) and e > s and (kind == "move" or e - s > 1e-9):
                tt = np.linspace(s, e, 50)
                q = flight.sample(tt)[r]
                assert np.all(q >= np.array(lo) - 1e-9) and np.all(q <= np.array(hi) + 1e-9)
    # free space: certified by the core's own check on the map
    grid = world.grid
    args = [(0.0, [(d, c.tolist()) for d, c in p]) for p in flight.pieces]
    assert _core.flight_obstacle_contact(grid, list(plan.cell_size), list(plan.origin), args, 0.0) is None
    # the plan's passing orders: for every edge of its action dependency graph (i's move out
    # of a cell done before j's move into a cell near it), i has flown the part of its move
    # next to the cell it leaves before j begins the part of its move next to the cell it
    # enters (moves are flown in parts, each ordered on its own region) — or those two parts
    # keep clear of each other wherever each is flown, so that no order is needed (small
    # drones in large cells cut a shared corner on opposite sides)
    adg = build_adg(plan)

    def parts(r: int, k: int) -> list[tuple]:
        return [n for n in flight.nodes[r] if n[0] == "move" and n[1] == k]

    # A ring's moves (each onto the cell the next one leaves, in one step) keep no order:
    # they start and end together, flown on one clock.
    ring_of = {(r, flight.nodes[r][n][1]): g for g, ring in enumerate(flight.rings) for r, n in ring}
    for before, after in adg.edges:
        i, j = int(adg.robot_of(before)), int(adg.robot_of(after))
        k, m = int(before - adg.move_offset[i]), int(after - adg.move_offset[j])
        first, last = parts(i, k)[0], parts(j, m)[-1]
        if (i, k) in ring_of and ring_of[(i, k)] == ring_of.get((j, m)):
            together = abs(first[2] - parts(j, m)[0][2]) < 1e-9 and abs(parts(i, k)[-1][3] - last[3]) < 1e-9
            assert together, (flight.names[i], k, flight.names[j], m)
            continue
        ordered = first[3] <= last[2] + 1e-9
        assert ordered or region_clearance(first[4], last[4], flight.radii) >= flight.certificate.required - 1e-9
    # and every order the flight keeps holds in its own times
    for (a, na), (bb, nb) in flight.order:
        assert flight.nodes[a][na][3] <= flight.nodes[bb][nb][2] + 1e-9


@pytest.fixture(scope="module")
def doughnut():
    scenario = ps.load_scenario(example_path("doughnut.yaml"))
    plan = ps.plan(scenario)
    return scenario, plan, refine(plan, scenario.world.blocked, deadline=Deadline(60))


def test_the_doughnut_is_refined_smoothly_and_soundly(doughnut):
    scenario, plan, flight = doughnut
    assert any(flight.smoothed)  # short routes whose smooth flight is quicker than legs
    assert_flight_is_sound(plan, scenario.world, flight)
    # no robot waits where the order does not make it: a wait is at a resting visit, and
    # the flight as a whole is no slower than its robots' legs flown one after the other
    assert flight.duration < sum(legs_time(r.route, plan.cell_size) for r in plan.robots)


def legs_time(route, cell_size) -> float:
    """The oracle: ruckig's time-optimal rest-to-rest legs along ``route``'s straight runs."""
    from paretoswarm.execution.timeoptimal import leg_profile

    cell, total, k = np.asarray(cell_size, dtype=float), 0.0, 0
    while k < len(route) - 1:
        d = np.subtract(route[k + 1], route[k])
        end = k + 1
        while end < len(route) - 1 and np.array_equal(np.subtract(route[end + 1], route[end]), d):
            end += 1
        total += leg_profile(float(np.abs(d * cell).sum() * (end - k)), 1.0, 2.0, 10.0).duration
        k = end
    return total


@pytest.mark.parametrize("turns", [0, 3, 30])
def test_a_drone_alone_flies_its_legs_in_ruckigs_time_or_quicker(turns):
    # A staircase of `turns` turns (then a straight run) in an empty room of 0.2 m cells:
    # with more than 40 moves it flies legs, exactly ruckig's time-optimal legs; a shorter
    # route may be smoothed, and then only where that is quicker.
    cells = [(0, 0, 1)]
    for k in range(turns):
        x, y, z = cells[-1]
        cells.append((x + 1, y, z) if k % 2 == 0 else (x, y + 1, z))
    x, y, z = cells[-1]
    cells += [(x + i, y, z) for i in range(1, 12)]
    dims = (max(c[0] for c in cells) + 2, max(c[1] for c in cells) + 2, 3)
    world = World(np.zeros(dims, dtype=bool), cell_size=(0.2, 0.2, 0.2))
    scenario = make_scenario(world, [Robot("cf", cells[0], cells[-1])], robot="crazyflie", metric=True)
    plan = ps.plan(scenario, Deadline(10))
    flight = refine(plan, world.blocked, deadline=Deadline(20))
    assert_flight_is_sound(plan, world, flight)
    oracle = legs_time(plan.robots[0].route, plan.cell_size)
    if len(plan.robots[0].route) - 1 > 40:
        assert not flight.smoothed[0] and flight.duration == pytest.approx(oracle, abs=1e-6)
    else:
        assert flight.duration <= oracle + 1e-6


def test_a_flight_reads_back_as_written_and_bad_fields_are_named(doughnut):
    _, _, flight = doughnut
    data = json.loads(json.dumps(flight.to_json()))
    back = Flight.from_json(data)
    t = np.linspace(0, flight.duration, 64)
    assert np.array_equal(back.sample(t), flight.sample(t))
    assert back.order == flight.order and back.certificate == flight.certificate
    data["robots"][1]["pieces"][0]["x"] = [0.0] * 7
    with pytest.raises(FormatError, match=r"robot 'cf2': pieces\[0\]\.x must be a list of 8 numbers"):
        Flight.from_json(data)
    with pytest.raises(FormatError, match="not a paretoswarm flight"):
        Flight.from_json({"format": "x"})


def test_uploads_hold_at_most_the_limit_and_fly_the_same_flight(doughnut):
    from paretoswarm.refine.flight import evaluate

    _, _, flight = doughnut
    uploads = flight.uploads(8)
    assert len(uploads) > 1 and all(max(len(p) for p in u.pieces) <= 8 for u in uploads)
    for u in uploads:
        t = np.linspace(u.start, u.end, 40)
        got = np.stack([evaluate(p, t - u.start) for p in u.pieces])
        assert np.abs(got - flight.sample(t)).max() < 1e-9


def test_the_certificate_finds_a_collision_that_sampling_confirms():
    line = lambda x0, vx: (4.0, np.array([[x0, vx, 0, 0, 0, 0, 0, 0], [0.0] * 8, [1.0] + [0.0] * 7]))  # noqa: E731
    c = check_flight([[line(0.0, 0.5)], [line(2.0, -0.5)]], (0.15, 0.30))
    assert c["lower"] <= 1e-6 and abs(c["time"] - 2.0) < 1e-3


def test_the_executor_flies_the_doughnut_without_intrusion_under_delays(doughnut):
    from paretoswarm.refine.execute import fly

    scenario, plan, flight = doughnut
    run = fly(flight, seed=3, blocked=scenario.world.blocked, cell_size=plan.cell_size, origin=plan.origin)
    assert run.completed and run.intrusions == 0 and run.obstacle_contacts == 0


@st.composite
def small_scenarios(draw):
    nx, ny, nz = draw(st.integers(4, 6)), draw(st.integers(4, 6)), draw(st.sampled_from([1, 2]))
    blocked = np.zeros((nx, ny, nz), dtype=bool)
    cells = [(x, y, z) for x in range(nx) for y in range(ny) for z in range(nz)]
    for c in draw(st.lists(st.sampled_from(cells), max_size=4, unique=True)):
        blocked[c] = True
    free = [c for c in cells if not blocked[c]]
    n = draw(st.integers(2, 3))
    starts = draw(st.lists(st.sampled_from(free), min_size=n, max_size=n, unique=True))
    goals = draw(st.lists(st.sampled_from(free), min_size=n, max_size=n, unique=True))
    size = draw(st.sampled_from([0.3, 0.5]))
    world = World(blocked, cell_size=(size, size, size))
    assume(all(world.connected(s, g) for s, g in zip(starts, goals, strict=True)))  # four blocks can cut a floor
    model = draw(st.sampled_from(["cell", "strict", "envelope"]))
    robot = draw(st.sampled_from(["crazyflie", "point"]))
    margin = draw(st.sampled_from([None, 0.0, 0.03]))
    robots = [Robot(f"r{k}", s, g) for k, (s, g) in enumerate(zip(starts, goals, strict=True))]
    return make_scenario(world, robots, robot=robot, collision=model, margin=margin, metric=True)


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(small_scenarios())
def test_random_small_plans_refine_soundly(scenario):
    try:
        plan = ps.plan(scenario, Deadline(5))
    except ps.ParetoswarmError:
        return  # no plan for this scenario: nothing to refine
    flight = refine(plan, scenario.world.blocked, deadline=Deadline(20))
    assert_flight_is_sound(plan, scenario.world, flight)


def test_a_plan_carries_its_flight_through_its_file_and_check_certifies_it_again(doughnut, tmp_path):
    from paretoswarm.plan import Plan
    from paretoswarm.refine import certify, flight_of

    scenario, plan, flight = doughnut
    carried = dataclasses.replace(plan, flight=flight.to_json())
    path = carried.save(tmp_path / "plan.json")
    back = Plan.load(path)
    read = flight_of(back)
    assert read.order == flight.order and np.array_equal(read.sample([1.0, 5.0]), flight.sample([1.0, 5.0]))
    assert certify(back, read, scenario.world.blocked).holds
    # a flight moved off its robot's start, or brought into another robot, is refused
    data = json.loads(json.dumps(flight.to_json()))
    data["robots"][0]["pieces"][0]["x"][0] += 0.5
    moved = flight_of(dataclasses.replace(plan, flight=data))
    check = certify(plan, moved, scenario.world.blocked)
    assert not check.holds and check.misplaced == ["cf1"]
    data = json.loads(json.dumps(flight.to_json()))
    data["robots"][1]["pieces"] = data["robots"][0]["pieces"]
    twin = flight_of(dataclasses.replace(plan, flight=data))
    assert certify(plan, twin, scenario.world.blocked).clearance < 1e-6
    data["robots"].reverse()
    with pytest.raises(FormatError, match="not the plan's"):
        flight_of(dataclasses.replace(plan, flight=data))


def test_plan_writes_the_flight_that_check_certifies_and_simulate_flies(tmp_path):
    import subprocess
    import sys

    def run(*args):
        cli = [sys.executable, "-m", "paretoswarm.cli", *args]
        return subprocess.run(cli, capture_output=True, text=True, timeout=300)

    out = tmp_path / "plan.json"
    made = run("plan", str(example_path("doughnut.yaml")), "-o", str(out), "--time-limit", "30")
    assert made.returncode == 0, made.stderr
    assert json.loads(out.read_text())["flight"]["format"] == "paretoswarm.flight/1"
    checked = run("check", str(out))
    assert checked.returncode == 0 and "certified clearance" in checked.stdout, checked.stdout + checked.stderr
    flown = run("simulate", str(out), "--mode", "flight", "--seed", "2")
    assert flown.returncode == 0 and "flight under delays" in flown.stdout, flown.stdout + flown.stderr
    bare = tmp_path / "bare.json"
    assert run("plan", str(example_path("doughnut.yaml")), "-o", str(bare), "--no-smooth").returncode == 0
    assert "flight" not in json.loads(bare.read_text())
    refused = run("simulate", str(bare), "--mode", "flight")
    assert refused.returncode == 2 and "carries no refined flight" in refused.stderr


def test_a_flight_the_time_left_cannot_hold_is_refused_at_once(doughnut, monkeypatch):
    # The legs, the timing and the certificate run to the end once started: the command's
    # time limit holds only if the refinement does not start without the time for them.
    import paretoswarm.refine.carried as carried
    from paretoswarm.errors import LimitReachedError

    scenario, plan, _ = doughnut
    monkeypatch.setattr(carried, "refine", lambda *a, **k: pytest.fail("refined without the time for it"))
    almost_over = Deadline(carried.flight_seconds(len(plan.robots), plan.makespan + 1) / 2)
    with pytest.raises(LimitReachedError, match="needs about"):
        carried.attach(plan, scenario.world.blocked, almost_over)


def test_the_refinement_ends_in_time_for_the_flight_to_be_written(doughnut, monkeypatch):
    # After the refinement the command turns the flight into JSON, validates and writes it
    # (about a second for 500 drones): the refinement's deadline leaves that time.
    import paretoswarm.refine.carried as carried

    scenario, plan, _ = doughnut
    monkeypatch.setattr(carried, "WRITE_SECONDS_PER_ROBOT_STEP", 0.1)
    seen = {}

    def refine(plan, blocked, deadline=None):
        seen["left"] = deadline.left()
        raise KeyboardInterrupt  # nothing more is needed from it

    monkeypatch.setattr(carried, "refine", refine)
    deadline = Deadline(60.0)
    with pytest.raises(KeyboardInterrupt):
        carried.attach(plan, scenario.world.blocked, deadline)
    writing = carried.write_seconds(len(plan.robots), plan.makespan + 1)
    assert writing == pytest.approx(0.1 * len(plan.robots) * (plan.makespan + 1))
    assert deadline.left() - seen["left"] == pytest.approx(writing, abs=0.05)


def test_the_time_kept_for_the_flight_grows_with_the_fleet_within_its_shares(doughnut):
    from paretoswarm.refine import flight_reserve, flight_seconds
    from paretoswarm.refine.carried import FLIGHT_SHARE, FLIGHT_SHARE_MAX

    scenario = doughnut[0]
    assert flight_reserve(scenario, 10.0) == pytest.approx(FLIGHT_SHARE * 10.0)  # four drones need little
    # 400 drones' worth of the doughnut's routes (the reserve reads only the starts and goals)
    crowd = dataclasses.replace(scenario, robots=tuple(scenario.robots) * 100)
    longest = max(sum(abs(a - b) for a, b in zip(r.start, r.goal, strict=True)) for r in crowd.robots)
    need = flight_seconds(400, longest + 10)
    roomy = 4 * need  # a limit that holds the flight within its shares
    assert flight_reserve(crowd, roomy) == pytest.approx(max(FLIGHT_SHARE * roomy, need))
    assert need <= FLIGHT_SHARE_MAX * roomy
    # A limit too short for the flight keeps nothing back: the planner gets all of it.
    assert flight_reserve(crowd, 1.9 * need) == 0.0
    assert flight_reserve(crowd, None) == 0.0  # no limit: nothing to keep back


def test_robots_rotating_round_a_square_fly_together_and_keep_clear_under_delays():
    # Each flies onto the corner the next one leaves, in one step: their synchronized moves
    # keep clear, no order of them does (docs/flight.md, "Robots that rotate"). sw comes in
    # while the others wait; the flight carries the ring, the executor flies it on one clock.

    from paretoswarm.plan import Plan, RobotPlan
    from paretoswarm.refine.execute import fly
    from paretoswarm.refine.flight import Flight

    corners = [(1, 1, 0), (2, 1, 0), (2, 2, 0), (1, 2, 0)]
    names = ["sw", "se", "ne", "nw"]
    schedules = [[corners[k]] * 3 + [corners[(k + 1) % 4]] * 2 for k in range(4)]
    schedules[0] = [(0, 0, 0), (0, 1, 0), (1, 1, 0), (2, 1, 0), (2, 1, 0)]
    robots = [RobotPlan(n, s[0], s[-1], s, 0, s, len(s)) for n, s in zip(names, schedules, strict=True)]
    plan = Plan(None, (0.5, 0.5, 0.5), (0.0, 0.0, 1.0), "cell", 1, 0, 0, robots)
    flight = refine(plan, np.zeros((4, 4, 1), dtype=bool))
    assert [sorted(r for r, _ in ring) for ring in flight.rings] == [[0, 1, 2, 3]]
    assert flight.certificate.lower >= flight.certificate.required - 1e-6
    # the plan file's flight carries the ring
    assert Flight.from_json(json.loads(json.dumps(flight.to_json()))).rings == flight.rings
    for seed in range(5):
        run = fly(flight, seed=seed)
        assert run.completed and run.intrusions == 0, (seed, run)
        assert run.min_clearance > 1.3, (seed, run)  # 1.41 flown on one clock, less the noise
    # Without the ring the robots fly their ring moves on their own clocks and collide: the
    # executor's ring is what keeps them apart.
    unsynchronized = dataclasses.replace(flight, rings=[])
    assert any(fly(unsynchronized, seed=seed).intrusions > 0 for seed in range(5))


@pytest.mark.parametrize("seed", [2, 6, 7])
def test_dense_cell_model_plans_with_rings_refine_soundly_and_fly_clear(seed):
    # Six to ten robots on a 4 x 4 floor, planned by the MAPF planner under the cell model
    # (which keeps classic MAPF's rotations): these instances rotate four robots
    # in one step, two rings at once in two of them, among robots ordered as usual.
    from paretoswarm.refine.execute import fly

    rng = np.random.default_rng(seed)
    cells = [(x, y, 0) for x in range(4) for y in range(4)]
    n = int(rng.integers(6, 11))
    starts = [cells[i] for i in rng.permutation(16)[:n]]
    goals = [cells[i] for i in rng.permutation(16)[:n]]
    world = World(np.zeros((4, 4, 1), dtype=bool), cell_size=(0.5, 0.5, 0.5))
    robots = [Robot(f"r{k}", s, g) for k, (s, g) in enumerate(zip(starts, goals, strict=True))]
    scenario = make_scenario(world, robots, robot="point", collision="cell", margin=0.05, metric=True)
    scenario = dataclasses.replace(scenario, request=dataclasses.replace(scenario.request, solver="mapf"))
    plan = ps.plan(scenario, Deadline(5))
    flight = refine(plan, world.blocked, deadline=Deadline(20))
    assert flight.rings, "the instance no longer rotates: pick another seed"
    assert_flight_is_sound(plan, world, flight)
    for run_seed in range(2):
        run = fly(flight, seed=run_seed)
        assert run.completed and run.intrusions == 0, run


def test_a_flight_whose_ring_does_not_start_together_is_refused_in_one_line():

    from paretoswarm.errors import FormatError
    from paretoswarm.plan import Plan, RobotPlan
    from paretoswarm.refine.flight import Flight

    corners = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]
    robots = [
        RobotPlan(
            f"d{k}",
            corners[k],
            corners[(k + 1) % 4],
            [corners[k], corners[(k + 1) % 4]],
            0,
            [corners[k], corners[(k + 1) % 4]],
            1,
        )
        for k in range(4)
    ]
    plan = Plan(None, (0.5, 0.5, 0.5), (0.0, 0.0, 1.0), "cell", 1, 0, 0, robots)
    data = json.loads(json.dumps(refine(plan, np.zeros((2, 2, 1), dtype=bool)).to_json()))
    assert len(data["rings"]) == 1
    first = data["rings"][0][0]
    data["robots"][first[0]]["nodes"][first[1]]["start"] += 0.5
    data["robots"][first[0]]["nodes"][first[1]]["end"] += 0.5
    with pytest.raises(FormatError, match=r"rings\[0\]: its moves do not start together$"):
        Flight.from_json(data, "p.json: flight")
    data["rings"][0] = [first]
    with pytest.raises(FormatError, match=r"rings\[0\] must list two moves at least$"):
        Flight.from_json(data, "p.json: flight")
    # a ring move no hold follows: the executor could not tell where the ring ends
    data = json.loads(json.dumps(refine(plan, np.zeros((2, 2, 1), dtype=bool)).to_json()))
    first = data["rings"][0][0]
    for node in data["robots"][first[0]]["nodes"][first[1] + 1 :]:
        node["kind"] = "move"
    with pytest.raises(FormatError, match=r"rings\[0\] names a move no hold follows$"):
        Flight.from_json(data, "p.json: flight")


def test_the_cores_robot_numbers_become_names():
    from paretoswarm.refine.flight import with_names

    names = ["cf1", "cf2", "cf3"]
    assert with_names("robot 2 would pass robot 0 resting (node 4 of robot 2)", names) == (
        "robot cf3 would pass robot cf1 resting (node 4 of robot cf3)"
    )
    assert (
        with_names("robots 0, 1 and 2 move in a ring at step 3", names)
        == "robots cf1, cf2, cf3 move in a ring at step 3"
    )
