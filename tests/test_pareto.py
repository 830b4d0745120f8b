"""Pareto fronts end to end: the front of the seed's doughnut (four drones, one hole: 4!
points), fronts of small robot subsets against a brute-force oracle written here, choosing
a point, retiming a plan to a Pareto-optimal one, the file format and the command line."""

from __future__ import annotations

import dataclasses
import itertools
import json

import paretoswarm as ps
import pytest
from paretoswarm import errors
from paretoswarm.budget import Deadline
from paretoswarm.examples import example_path
from paretoswarm.formats import load_scenario
from paretoswarm.front import FRONT_FORMAT, Front
from paretoswarm.plan import Plan
from paretoswarm.planning import choose_point, pareto_front, pareto_optimal_retime
from paretoswarm.planning import plan as make_plan
from paretoswarm.validate import validate_plan
from paretoswarm.viz.front_plot import plot_front
from test_cli import assert_one_line_error, run


@pytest.fixture(scope="module")
def doughnut():
    """The doughnut under the seed's cell model (the oracles below are of that model)."""
    return load_scenario(example_path("doughnut.yaml")).with_fleet(collision="cell")


@pytest.fixture(scope="module")
def doughnut_front(doughnut):
    return pareto_front(doughnut)


def dominates(a, b) -> bool:
    return all(x <= y for x, y in zip(a, b, strict=True)) and a != b


def oracle_front(paths, strict: bool) -> set[tuple[int, ...]]:
    """Nondominated arrival vectors of robots on ``paths`` (cell lists) with backing up:
    time layers over joint index states, each keeping its nondominated partial arrivals."""
    n = len(paths)
    horizon = 3 * sum(map(len, paths)) + 8
    ends = [len(p) - 1 for p in paths]

    def collide(a, b):
        (a0, a1), (b0, b1) = a, b
        follow = (a1 == b0 and b0 != b1) or (b1 == a0 and a0 != a1)
        return a1 == b1 or (a0 == b1 and a1 == b0) or (strict and follow)

    start = (0,) * n
    layer = {start: {tuple(0 if e == 0 else None for e in ends)}}
    finals = set()
    for t in range(horizon):
        nxt: dict = {}
        for state, labels in layer.items():
            if all(s == e for s, e in zip(state, ends, strict=True)):
                finals |= labels
                continue
            moves = [[x + d for d in (-1, 0, 1) if 0 <= x + d <= e] for x, e in zip(state, ends, strict=True)]
            for to in itertools.product(*moves):
                steps = [(paths[r][state[r]], paths[r][to[r]]) for r in range(n)]
                if any(collide(steps[a], steps[b]) for a in range(n) for b in range(a + 1, n)):
                    continue
                for label in labels:
                    stays = [label[r] is not None and to[r] == state[r] for r in range(n)]
                    new = tuple((label[r] if stays[r] else t + 1) if to[r] == ends[r] else None for r in range(n))
                    here = nxt.setdefault(to, set())
                    le = lambda x, y: all(p is None or q is None or p <= q for p, q in zip(x, y, strict=True))  # noqa: E731
                    if any(le(h, new) for h in here):
                        continue
                    here -= {h for h in here if le(new, h)}
                    here.add(new)
        layer = nxt
    return {a for a in finals if not any(dominates(b, a) for b in finals)}


def check_front(front, scenario):
    for p in front.points:
        assert validate_plan(p.plan, scenario.world.blocked) == []
        assert [r.arrival for r in p.plan.robots] == [p.arrivals[n] for n in front.robots]
    vectors = [tuple(p.arrivals.values()) for p in front.points]
    assert not any(dominates(a, b) for a in vectors for b in vectors)


def test_the_doughnut_front_has_one_point_per_order_through_the_hole(doughnut, doughnut_front):
    front = doughnut_front
    assert front.exact and front.approximations == []
    assert len(front.points) == 24  # 4! orders at the hole
    check_front(front, doughnut)
    for p in front.points:
        assert sorted(p.arrivals.values()) == [18, 19, 20, 21]
        firsts = {(a, b) for _, a, b in p.orders}
        order = sorted(front.robots, key=p.arrivals.get)
        assert all((order[i], order[j]) in firsts for i in range(4) for j in range(i + 1, 4))


@pytest.mark.parametrize(("robots", "strict"), [((0, 1), False), ((0, 2), True), ((1, 3), False)])
def test_fronts_of_robot_pairs_equal_a_brute_force_oracle(doughnut, robots, strict):
    sc = dataclasses.replace(doughnut, robots=[doughnut.robots[i] for i in robots])
    front = pareto_front(sc.with_fleet(collision="strict" if strict else "cell"))
    assert front.exact
    check_front(front, sc)
    paths = [r.path for r in front.points[0].plan.robots]  # the planner's choice
    assert all([r.path for r in p.plan.robots] == paths for p in front.points)
    expected = oracle_front(paths, strict)
    assert {tuple(p.arrivals.values()) for p in front.points} == expected


def test_the_front_over_combinations_is_at_least_as_good(doughnut, doughnut_front):
    sc = dataclasses.replace(doughnut, robots=doughnut.robots[:3])
    fixed = pareto_front(sc)
    union = pareto_front(sc.with_request(paths=3), over_combinations=True)
    # Every combination is searched or skipped (its root weakly dominated by points found).
    assert union.exact and union.stats["combinations_searched"] + union.stats["combinations_skipped"] == 27
    check_front(union, sc)
    for p in fixed.points:
        assert any(all(q.arrivals[n] <= p.arrivals[n] for n in sc.names) for q in union.points)


def test_choosing_a_point(doughnut_front):
    front = doughnut_front
    assert choose_point(front, "makespan").makespan == 21
    assert choose_point(front, "sum").sum_of_costs == 78
    assert choose_point(front, "sum_of_costs") == choose_point(front, "sum")
    lex = choose_point(front, "lexicographic")
    assert [lex.arrivals[n] for n in front.robots] == [18, 19, 20, 21]
    best = choose_point(front, priority=["cf3", "cf1"])
    assert (best.arrivals["cf3"], best.arrivals["cf1"]) == (18, 19)
    heavy = choose_point(front, weights={"cf4": 10.0, "cf2": 1.0})
    assert (heavy.arrivals["cf4"], heavy.arrivals["cf2"]) == (18, 19)
    with pytest.raises(errors.InvalidInputError, match="unknown robot"):
        choose_point(front, priority=["cf9"])
    with pytest.raises(errors.InvalidInputError, match="objective"):
        choose_point(front, "speed")


def test_retiming_a_plan_gives_the_min_sum_point_of_its_makespan(doughnut):
    sc = dataclasses.replace(doughnut, robots=doughnut.robots[:2])
    p = make_plan(sc)
    retimed = pareto_optimal_retime(sc, p)
    assert validate_plan(retimed, sc.world.blocked) == []
    assert retimed.makespan == p.makespan and retimed.sum_of_costs <= p.sum_of_costs
    assert retimed.solver["pareto_optimal"] == "true"
    paths = [r.path for r in retimed.robots]
    front = oracle_front(paths, strict=False)
    assert tuple(r.arrival for r in retimed.robots) in front
    best = min(sum(a) for a in front if max(a) <= p.makespan)
    assert retimed.sum_of_costs == best


def test_the_front_file_and_the_picture(tmp_path, doughnut, doughnut_front):
    written = doughnut_front.save(tmp_path / "front.json")
    data = json.loads(written.read_text())
    assert data["format"] == FRONT_FORMAT and data["exact"] is True and len(data["points"]) == 24
    plan = Plan.from_json(data["points"][5]["plan"])
    assert validate_plan(plan, doughnut.world.blocked) == []
    assert data["points"][5]["arrivals"] == {r.name: r.arrival for r in plan.robots}
    assert plot_front(doughnut_front, tmp_path / "front.png").stat().st_size > 1000
    pair = pareto_front(dataclasses.replace(doughnut, robots=doughnut.robots[:2]))
    assert plot_front(pair, tmp_path / "pair.png", highlight=0).stat().st_size > 1000


def test_the_front_file_reads_back(tmp_path, doughnut_front):
    written = doughnut_front.save(tmp_path / "front.json")
    loaded = Front.load(written)
    assert json.loads(json.dumps(loaded.to_json(written.parent))) == json.loads(written.read_text())
    assert loaded.points[5].orders == doughnut_front.points[5].orders
    assert (
        choose_point(loaded, priority=["cf3", "cf1"]).index
        == choose_point(doughnut_front, priority=["cf3", "cf1"]).index
    )
    with pytest.raises(errors.FormatError, match="not a paretoswarm front"):
        Front.loads(json.dumps(doughnut_front.points[0].plan.to_json()), "plan.json")


def test_the_cap_says_when_it_is_reached(doughnut):
    front = pareto_front(doughnut, max_points=5)
    assert len(front.points) == 5 and not front.exact and front.approximations == ["max_points"]
    check_front(front, doughnut)


def test_the_pareto_command(tmp_path):
    doughnut = str(example_path("doughnut.yaml"))
    result = run("pareto", doughnut, "--collision", "cell", "-o", "front.json", "--plot", "front.png", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "24 points, exact" in result.stdout
    assert json.loads((tmp_path / "front.json").read_text())["format"] == FRONT_FORMAT
    assert (tmp_path / "front.png").stat().st_size > 1000
    capped = run("pareto", str(example_path("doughnut.yaml")), "-o", "f.json", "--max-points", "3", cwd=tmp_path)
    assert capped.returncode == 0 and "approximate (max_points)" in capped.stdout
    bad = run("pareto", str(example_path("doughnut.yaml")), "--max-points", "0", cwd=tmp_path)
    assert_one_line_error(bad, 2, "max-points")


def test_an_interrupt_stops_the_search_and_keeps_its_result():
    import _thread
    import signal
    import threading
    import time

    from paretoswarm.budget import interruptible

    def search(stop):
        deadline = time.monotonic() + 30
        while not stop.cancelled and time.monotonic() < deadline:
            time.sleep(0.01)
        return {"stopped_by_flag": stop.cancelled}

    # Ctrl-C is Python's KeyboardInterrupt here, whatever handler an earlier test of the
    # session left installed (the suite's order must not decide this test).
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        threading.Timer(0.2, _thread.interrupt_main).start()
        stop = Deadline(None).stop
        assert interruptible(lambda: search(stop), stop, "test") == {"stopped_by_flag": True}
    finally:
        signal.signal(signal.SIGINT, previous)


def test_an_interrupt_after_the_callers_handler_took_the_first_quits_at_once():
    import _thread
    import signal
    import threading
    import time

    from paretoswarm.budget import interruptible

    def search(stop):  # would run 30 s more: it ignores the flag
        time.sleep(30)

    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        stop = Deadline(None).stop
        stop.cancel()  # as the command's handler does on the first Ctrl-C
        threading.Timer(0.2, _thread.interrupt_main).start()
        started = time.monotonic()
        with pytest.raises(KeyboardInterrupt):
            interruptible(lambda: search(stop), stop, "test")
        assert time.monotonic() - started < 10, "the second Ctrl-C waited for the search"
    finally:
        signal.signal(signal.SIGINT, previous)


def test_plan_chooses_the_front_point_asked_for():
    sc = ps.load_scenario(example_path("doughnut.yaml"))
    default = ps.plan(sc)
    assert default.solver["pareto_optimal"] in ("true", "unknown")
    first = ps.plan(sc, priority=["cf4", "cf1"])
    front = pareto_front(sc, backing_up=False)
    best_cf4 = min(p.arrivals["cf4"] for p in front.points)
    assert first.robot("cf4").arrival == best_cf4 and first.planner["choice"]["priority"] == ["cf4", "cf1"]
    weighted = ps.plan(sc, weights={"cf2": 10.0})
    assert weighted.robot("cf2").arrival == min(p.arrivals["cf2"] for p in front.points)
    summed = ps.plan(sc, objective="sum")
    assert summed.sum_of_costs == min(p.sum_of_costs for p in front.points)
    for p in (default, first, weighted, summed):
        assert validate_plan(p, sc.world.blocked) == []
    with pytest.raises(ps.InvalidInputError, match="unknown robot"):
        ps.plan(sc, priority=["nobody"])


def test_mapf_plans_say_their_pareto_optimality_is_unknown():
    sc = ps.load_scenario(example_path("doughnut.yaml"))
    assert ps.plan(sc, solver="mapf", time_limit=2).solver["pareto_optimal"] == "unknown"
