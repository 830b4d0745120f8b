"""The action dependency graph: its edges against a brute-force oracle, and executions under
random delays that never let two robots conflict or deadlock."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import paretoswarm as ps
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from paretoswarm.examples import example_path
from paretoswarm.execution.adg import build_adg, check_acyclic, conflict_offsets
from paretoswarm.execution.adg_executor import ADGExecutor
from paretoswarm.execution.delays import Delays, run_delayed
from paretoswarm.execution.safety import Envelope
from paretoswarm.fleet import Body, Fleet
from paretoswarm.plan import Plan, RobotPlan
from strategies import small_scenarios


def plan_of(schedules: dict[str, list[tuple]], collision="cell", envelope=None, cell=(1.0, 1.0, 1.0)) -> Plan:
    robots = [RobotPlan(n, s[0], s[-1], list(dict.fromkeys(s)), 0, s, len(s) - 1) for n, s in schedules.items()]
    m = max(len(s) for s in schedules.values()) - 1
    fleet = Fleet(collision, Body("custom", *envelope)) if envelope else collision
    return Plan(None, cell, (0.0, 0.0, 0.0), fleet, m, 0, 0, robots)


def _closure_pairs(adg) -> set[tuple[int, int]]:
    """Every (before, after) pair of global moves implied by the graph (type 1 and 2)."""
    n = adg.moves
    succ = [set() for _ in range(n)]
    for a, b in adg.edges:
        succ[a].add(int(b))
    robot = adg.robot_of(np.arange(n))
    for m in range(n - 1):
        if robot[m] == robot[m + 1]:
            succ[m].add(m + 1)
    out = set()
    for m in range(n):
        stack, seen = [m], set()
        while stack:
            for x in succ[stack.pop()]:
                if x not in seen:
                    seen.add(x)
                    stack.append(x)
        out |= {(m, x) for x in seen}
    return out


def _required_pairs(adg) -> set[tuple[int, int]]:
    """Brute force: for every two visits of conflicting cells by different robots, the
    earlier visitor's move out must precede the later one's move in."""
    offsets = {tuple(o) for o in conflict_offsets(adg.cell_size, adg.radii)}
    visits = []
    for r in range(len(adg.names)):
        starts = adg.plan_start[r]
        for k, c in enumerate(adg.cells[r]):
            arrive = 0 if k == 0 else int(starts[k - 1]) + 1
            leave = int(starts[k]) if k < len(starts) else 10**9
            visits.append((r, k, tuple(c), arrive, leave))
    out = set()
    for ra, ka, ca, _, la in visits:
        for rb, kb, cb, ab, _ in visits:
            if ra != rb and kb > 0 and tuple(np.subtract(cb, ca)) in offsets and la < ab:
                out.add((int(adg.move_offset[ra] + ka), int(adg.move_offset[rb] + kb - 1)))
    return out


def test_edges_imply_exactly_the_orders_the_plan_needs():
    # a corridor: b follows a through the same cells; c crosses it later
    plan = plan_of(
        {
            "a": [(0, 0, 0), (1, 0, 0), (2, 0, 0), (3, 0, 0), (3, 0, 0), (3, 0, 0)],
            "b": [(0, 1, 0), (0, 0, 0), (1, 0, 0), (2, 0, 0), (2, 1, 0), (2, 2, 0)],
            "c": [(1, 2, 0), (1, 2, 0), (1, 2, 0), (1, 1, 0), (1, 0, 0), (1, -1, 0)],
        }
    )
    adg = build_adg(plan)
    required = _required_pairs(adg)
    assert required and required <= _closure_pairs(adg)
    # no edge beyond what is required, and only consecutive visitors become edges
    assert {tuple(map(int, e)) for e in adg.edges} <= required
    assert len(adg.edges) < len(required)


def _drawn_plan(data):
    """A plan of a small random scenario under the cell or a wide envelope model, with the
    model's name; None when the drawn scenario has no plan."""
    scenario = data.draw(small_scenarios())
    if scenario is None:
        return None
    model = data.draw(st.sampled_from(["cell", "envelope"]))
    scenario = scenario.with_fleet(collision=model, radius_xy=1.2, radius_z=0.3)
    try:
        return ps.plan(scenario), model
    except ps.ParetoswarmError:
        return None


@given(st.data())
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_edges_match_the_brute_force_oracle_on_random_plans(data):
    drawn = _drawn_plan(data)
    if drawn is None:
        return
    plan, model = drawn
    adg = build_adg(plan)
    assert _required_pairs(adg) <= _closure_pairs(adg)


def test_envelope_neighbourhood_follows_the_ellipsoid():
    offsets = conflict_offsets((0.2, 0.2, 0.2), (0.15, 0.30))
    assert tuple(offsets[0]) == (0, 0, 0)
    as_set = {tuple(o) for o in offsets}
    assert (0, 0, 1) in as_set and (1, 0, 0) not in as_set and (0, 0, 2) not in as_set
    assert len(conflict_offsets((1, 1, 1), None)) == 1


def test_a_rotation_is_refused_as_a_cycle():
    square = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]
    plan = plan_of({f"r{i}": [square[i], square[(i + 1) % 4]] for i in range(4)})
    with pytest.raises(ps.InvalidInputError, match="cycle"):
        check_acyclic(build_adg(plan))


def test_executor_releases_only_after_the_dependency_is_done():
    plan = plan_of({"a": [(1, 0, 0), (2, 0, 0), (3, 0, 0)], "b": [(0, 0, 0), (1, 0, 0), (2, 0, 0)]})
    ex = ADGExecutor(build_adg(plan))
    assert ex.next_leg(1) is None  # b waits for a to leave (1, 0, 0)
    assert ex.next_leg(0) == 2  # a's straight run of two released moves is one leg
    with pytest.raises(ps.InvalidInputError):
        ex.complete(1)
    ex.complete(0)
    assert ex.next_leg(1) == 1  # b may enter (1, 0, 0), not yet (2, 0, 0)
    ex.complete(0)
    ex.complete(1)
    ex.complete(1)
    assert ex.done


@given(st.data())
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_random_delays_never_make_two_robots_conflict_or_deadlock(data):
    drawn = _drawn_plan(data)
    if drawn is None:
        return
    plan, model = drawn
    try:
        check_acyclic(build_adg(plan))
    except ps.InvalidInputError as e:
        # Under the cell model robots may rotate (a cycle moving in one step, which the MAPF
        # planner does); only a shared clock executes that, and the graph says so.
        assert "cycle" in str(e) and model == "cell"
        return
    rng = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1)))
    delays = Delays(0.5, 1.5, stall_probability=data.draw(st.floats(0, 0.5)), max_stall=3.0)
    # checked on sampled positions: the plan's envelope under the envelope model, else
    # anything closer than 0.9 cells (robots in two different cells never are)
    env = Envelope(1.2, 0.3) if model == "envelope" else Envelope(0.9, 0.9)
    run = run_delayed(plan, "adg", rng, delays=delays, envelope=env, sample_dt=0.01)
    assert not run.deadlock
    assert run.held_conflicts == 0
    assert run.collisions == 0


def test_doughnut_under_delays_adg_is_safe_and_beats_the_protocol():
    plan = ps.plan(ps.load_scenario(example_path("doughnut.yaml")))
    rng = np.random.default_rng(3)
    adg = [run_delayed(plan, "adg", rng) for _ in range(5)]
    protocol = [run_delayed(plan, "protocol", rng) for _ in range(5)]
    assert all(r.collisions == 0 and not r.deadlock for r in adg)
    assert np.mean([r.executed for r in adg]) < np.mean([r.executed for r in protocol])


def test_export_adg_writes_the_documented_json(tmp_path):
    plan_file = tmp_path / "plan.json"
    ps.plan(ps.load_scenario(example_path("doughnut.yaml"))).save(plan_file)
    out = tmp_path / "adg"
    out.mkdir()  # export writes only into a folder that exists
    done = subprocess.run(
        [sys.executable, "-m", "paretoswarm.cli", "export", "adg", str(plan_file), "--out", str(out)],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    data = json.loads((out / "adg.json").read_text())
    assert data["format"] == "paretoswarm.adg/1"
    assert sum(len(r["cells"]) - 1 for r in data["robots"]) == data["moves"]
    assert all(0 <= a < data["moves"] and 0 <= b < data["moves"] for a, b in data["dependencies"])


def test_ros2_adg_executor_sends_goals_only_when_the_dependencies_are_passed():
    from paretoswarm.execution.ros2 import ADGNodeExecutor

    class Fake:
        def __init__(self):
            self.goals: dict[str, list] = {}

        def now(self) -> float:
            return 0.0

        def publish_goal(self, robot, position) -> None:
            self.goals.setdefault(robot, []).append(tuple(float(v) for v in position))

    # b follows a down a corridor: b may enter (1, 0, 0) only once a has passed (2, 0, 0)
    plan = plan_of({"a": [(1, 0, 0), (2, 0, 0), (3, 0, 0)], "b": [(0, 0, 0), (1, 0, 0), (2, 0, 0)]})
    fake = Fake()
    node = ADGNodeExecutor(plan, fake, tolerance=0.1)
    node.start()
    assert fake.goals["a"][-1] == (3.0, 0.0, 0.0)  # a's straight run is one goal
    assert fake.goals["b"][-1] == (0.0, 0.0, 0.0)  # b holds
    node.on_pose("a", (1.5, 0.0, 0.0), 1.0)  # halfway: nothing passed yet
    assert fake.goals["b"][-1] == (0.0, 0.0, 0.0)
    node.on_pose("a", (2.05, 0.02, 0.0), 2.0)
    assert fake.goals["b"][-1] == (1.0, 0.0, 0.0)  # released into the cell a left
    node.on_pose("a", (3.0, 0.0, 0.0), 3.0)
    assert fake.goals["b"][-1] == (2.0, 0.0, 0.0)  # extended: the rest of its run
    node.on_pose("b", (2.0, 0.0, 0.0), 4.0)
    assert node.done


def test_time_optimal_legs_respect_the_limits_and_the_dependency_order():
    from paretoswarm.execution.delays import _run_adg
    from paretoswarm.execution.trajectory import Limits

    plan = ps.plan(ps.load_scenario(example_path("doughnut.yaml")))
    adg = build_adg(plan)
    limits = Limits()
    rng = np.random.default_rng(5)
    motions, held, deadlock = _run_adg(adg, rng, Delays(0.5, 1.5, 0.3, 1.0), limits, 10.0, Envelope())
    assert held == 0 and not deadlock
    dt = 0.002
    t = np.arange(0.0, max(m.end_time for m in motions) + dt, dt)
    cell, origin = np.asarray(plan.cell_size), np.asarray(plan.origin)
    arrive, leave = {}, {}
    for r, m in enumerate(motions):
        p = m.sample(t)
        v = np.linalg.norm(np.diff(p, axis=0), axis=1) / dt
        a = np.linalg.norm(np.diff(p, n=2, axis=0), axis=1) / dt**2
        # speed factors up to 1.5 scale the limits (v * f, a * f^2)
        assert v.max() <= 1.5 * limits.v_max * 1.01 and a.max() <= 1.5**2 * limits.a_max * 1.05
        centres = origin + adg.cells[r] * cell
        for k, c in enumerate(centres):
            # passed at speed: within one sample's travel (at most 1.5 m/s * 2 ms) of the centre
            near = np.flatnonzero(np.linalg.norm(p - c, axis=1) < 0.0032)
            assert near.size, f"{adg.names[r]} never reaches its cell {k}"
            arrive[(r, k)] = t[near[0]]
            leave[(r, k)] = t[near[near >= np.searchsorted(t, arrive[(r, k)])][-1]] if k < len(centres) - 1 else np.inf
    for before, after in adg.edges:
        rb, ra = adg.robot_of(before), adg.robot_of(after)
        kb, ka = before - adg.move_offset[rb], after - adg.move_offset[ra]
        # the later robot leaves its cell only once the earlier one has reached the end of its move
        assert leave[(ra, ka)] >= arrive[(rb, kb + 1)] - 2 * dt
