"""Time parametrization and continuous-time safety."""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import numpy as np
import paretoswarm as ps
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from paretoswarm.examples import example_path
from paretoswarm.execution.safety import Envelope, cell_model_is_safe, intrusions, pair_clearances
from paretoswarm.execution.trajectory import PEAK_ACCELERATION, PEAK_SPEED, Limits, profile, time_parametrize
from paretoswarm.fleet import Body, Fleet
from paretoswarm.plan import Plan, RobotPlan
from paretoswarm.validate import validate_plan
from strategies import small_scenarios


@pytest.fixture(scope="module")
def doughnut_plan():
    return ps.plan(ps.load_scenario(example_path("doughnut.yaml")))


def two_robot_plan(a_cells, b_cells, cell_size=(0.2, 0.2, 0.2), collision="cell") -> Plan:
    robots = [
        RobotPlan(name, cells[0], cells[-1], list(dict.fromkeys(cells)), 0, cells, len(cells) - 1)
        for name, cells in (("a", a_cells), ("b", b_cells))
    ]
    makespan = len(a_cells) - 1
    return Plan(None, cell_size, (0.0, 0.0, 0.0), collision, makespan, 2 * makespan, makespan, robots)


def test_profile_peaks_are_the_documented_constants():
    tau = np.linspace(0, 1, 200_001)
    s = profile(tau)
    v = np.gradient(s, tau)
    a = np.gradient(v, tau)
    assert s[0] == 0 and s[-1] == pytest.approx(1)
    assert v.max() == pytest.approx(PEAK_SPEED, rel=1e-6)
    assert np.abs(a).max() == pytest.approx(PEAK_ACCELERATION, rel=1e-4)
    assert np.all(np.diff(s) >= -1e-12)  # increasing (up to rounding near tau = 1)


def test_trajectories_meet_the_waypoints_and_the_limits(doughnut_plan):
    limits = Limits(v_max=0.8, a_max=1.5)
    traj = time_parametrize(doughnut_plan, limits)
    at_steps = traj.positions(traj.times)
    assert np.allclose(at_steps, traj.waypoints)
    t = np.linspace(0, traj.duration, 40_001)
    p = traj.positions(t)
    dt = t[1] - t[0]
    v = np.linalg.norm(np.diff(p, axis=1), axis=2) / dt
    acc = np.abs(np.diff(p, n=2, axis=1)).max(axis=2) / dt**2
    assert v.max() <= limits.v_max * 1.001
    assert acc.max() <= limits.a_max * 1.01
    # one axis moves at a time, so the tightest limit is met exactly by the largest cells
    assert v.max() >= 0.9 * limits.v_max or acc.max() >= 0.9 * limits.a_max


def test_pieces_are_degree_7_and_reproduce_the_trajectory(doughnut_plan):
    traj = time_parametrize(doughnut_plan)
    for name in traj.names:
        start = 0.0
        end_value = None
        for duration, coeffs in traj.pieces(name):
            assert coeffs.shape == (3, 8)
            ts = np.linspace(0, duration, 17)
            got = np.stack([np.polynomial.polynomial.polyval(ts, c) for c in coeffs], axis=1)
            want = traj.positions(start + ts)[traj.index(name)]
            assert np.allclose(got, want, atol=1e-9)
            if end_value is not None:
                assert np.allclose(got[0], end_value, atol=1e-12)  # continuous at boundaries
            end_value = got[-1]
            start += duration
        assert start == pytest.approx(traj.duration)


def test_a_step_below_the_limits_is_a_one_line_error(doughnut_plan):
    with pytest.raises(ps.InvalidInputError, match="too short"):
        time_parametrize(doughnut_plan, step=0.01)
    with pytest.raises(ps.InvalidInputError, match="positive"):
        Limits(v_max=0)


def test_a_right_angle_follow_is_a_near_miss_on_small_cells():
    # a enters (1, 0) as b leaves it upwards: at mid-step they are half a cell apart on two axes
    plan = two_robot_plan([(0, 0, 0), (1, 0, 0)], [(1, 0, 0), (1, 1, 0)])
    traj = time_parametrize(plan)
    envelope = Envelope(radius_xy=0.15, radius_z=0.01)
    (c,) = intrusions(traj, envelope)
    assert c.clearance == pytest.approx(np.hypot(0.1, 0.1) / 0.15)
    assert c.time == pytest.approx(traj.step / 2)
    assert not cell_model_is_safe(plan.cell_size, envelope)
    assert cell_model_is_safe(plan.cell_size, envelope, strict=True)
    wide = dataclasses.replace(plan, cell_size=(0.25, 0.25, 0.25))
    assert intrusions(time_parametrize(wide), envelope) == []
    assert cell_model_is_safe(wide.cell_size, envelope)


def test_downwash_flags_a_drone_right_above_another():
    plan = two_robot_plan([(0, 0, 0), (0, 0, 0)], [(0, 0, 1), (0, 0, 1)], cell_size=(0.2, 0.2, 0.167))
    (c,) = intrusions(time_parametrize(plan), Envelope(0.15, 0.30))
    assert c.distance == pytest.approx(0.167)


def sampled_clearance(traj, envelope, a, b):
    t = np.linspace(0, traj.duration, max(2, int(traj.duration / traj.step) * 400 + 1))
    p = traj.positions(t)
    d = (p[a] - p[b]) / envelope.radii
    return float(np.sqrt((d**2).sum(axis=1)).min())


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    small_scenarios(density=0.1, max_paths=2),
    st.tuples(*(st.floats(0.08, 0.4) for _ in range(3))),
)
def test_closed_form_clearance_is_the_sampled_minimum(sc, cell_size):
    if sc is None:
        return
    try:
        plan = ps.plan(sc, solver="lg2")
    except ps.NoSolutionError:
        return
    plan = dataclasses.replace(plan, cell_size=cell_size)
    traj = time_parametrize(plan)
    envelope = Envelope(0.15, 0.30)
    found = {(c.a, c.b): c.clearance for c in pair_clearances(traj, envelope)}
    n = len(traj.names)
    for a in range(n):
        for b in range(a + 1, n):
            sampled = sampled_clearance(traj, envelope, a, b)
            exact = found.get((traj.names[a], traj.names[b]))
            if exact is None:
                assert sampled >= 2.0 - 1e-9, "a close pair was missed"
            else:
                assert exact <= sampled + 1e-9
                assert sampled <= exact + 1e-3 * (1 + exact)
    if cell_model_is_safe(cell_size, envelope):
        assert intrusions(traj, envelope) == [], "the documented safe cell size was not safe"


def test_cli_check_passes_a_safe_plan_and_fails_a_near_miss(tmp_path, doughnut_plan):
    good = tmp_path / "good.json"
    doughnut_plan.save(good)
    run = [sys.executable, "-m", "paretoswarm.cli", "check"]
    ok = subprocess.run([*run, str(good)], capture_output=True, text=True, timeout=60)
    assert ok.returncode == 0, ok.stderr
    assert "no pair comes inside the envelope" in ok.stdout
    bad = tmp_path / "bad.json"
    body = Fleet("cell", Body("custom", 0.15, 0.05))  # the check reads the plan's own body
    two_robot_plan([(0, 0, 0), (1, 0, 0)], [(1, 0, 0), (1, 1, 0)], collision=body).save(bad)
    fail = subprocess.run([*run, str(bad)], capture_output=True, text=True, timeout=60)
    assert fail.returncode == 1
    assert "a and b come within 0.141 m" in fail.stderr and "Traceback" not in fail.stderr


def plan_2d(fixtures):
    sc = ps.scenario_from_movingai(fixtures / "tiny-movingai.map", fixtures / "tiny.scen", 2)
    return ps.plan(sc, solver="exact")


def test_lacam_export_reads_back_as_the_schedules(tmp_path, fixtures):
    from paretoswarm.export import write_lacam

    plan = plan_2d(fixtures)
    (path,) = write_lacam(plan, tmp_path)
    lines = path.read_text().splitlines()
    header = dict(line.split("=", 1) for line in lines[: lines.index("solution=")])
    assert int(header["agents"]) == len(plan.robots)
    assert int(header["makespan"]) == plan.makespan and int(header["soc"]) == plan.sum_of_costs
    steps = lines[lines.index("solution=") + 1 :]
    assert len(steps) == plan.makespan + 1
    for t, line in enumerate(steps):
        stamp, cells = line.split(":", 1)
        assert int(stamp) == t
        xy = [tuple(map(int, c.strip("()").split(","))) for c in cells.rstrip(",").split("),(")]
        assert xy == [r.schedule[t][:2] for r in plan.robots]


def test_libmrp_export_reads_back_as_the_schedules(tmp_path, fixtures, doughnut_plan):
    import yaml
    from paretoswarm.export import write_libmrp

    for plan, width in ((plan_2d(fixtures), None), (doughnut_plan, 10)):
        path, instance, names = write_libmrp(plan, tmp_path)
        data = yaml.safe_load(path.read_text())
        assert data["statistics"] == {"cost": plan.sum_of_costs, "makespan": plan.makespan}
        ours = yaml.safe_load(names.read_text())  # libMRP's names (agent0, ...) to the plan's
        assert list(ours.values()) == [r.name for r in plan.robots]
        for k, r in enumerate(plan.robots):
            states = data["schedule"][f"agent{k}"]
            assert [s["t"] for s in states] == list(range(r.arrival + 1))
            # a 3D plan's z-planes lie side by side, x' = x + z * (nx + 1)
            want = [(c[0] + (c[2] * width if width else 0), c[1]) for c in r.schedule[: r.arrival + 1]]
            assert [(s["x"], s["y"]) for s in states] == want
        setup = yaml.safe_load(instance.read_text())
        assert [a["name"] for a in setup["agents"]] == list(ours)
        obstacles = {tuple(o) for o in setup["map"]["obstacles"]}
        for t in range(plan.makespan + 1):  # libMRP's own reading: no two robots on one 2D cell, none on a wall
            cells = [(s[min(t, len(s) - 1)]["x"], s[min(t, len(s) - 1)]["y"]) for s in data["schedule"].values()]
            assert len(set(cells)) == len(cells) and not set(cells) & obstacles
            assert all(
                0 <= x < setup["map"]["dimensions"][0] and 0 <= y < setup["map"]["dimensions"][1] for x, y in cells
            )


def test_lacam_refuses_a_3d_plan_in_one_line(tmp_path, doughnut_plan):
    doughnut_plan.save(tmp_path / "p.json")
    cmd = [sys.executable, "-m", "paretoswarm.cli", "export", "lacam", str(tmp_path / "p.json"), "--out", str(tmp_path)]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert result.returncode == 2 and "lacam format is 2D" in result.stderr and "Traceback" not in result.stderr


@settings(max_examples=80, deadline=None)
@given(st.integers(0, 2**32 - 1), st.tuples(st.integers(1, 7), st.integers(1, 7), st.integers(1, 4)))
def test_merged_boxes_cover_exactly_the_blocked_cells(seed, shape):
    from paretoswarm.export.gazebo import merge_boxes

    blocked = np.random.default_rng(seed).random(shape) < 0.5
    covered = np.zeros(shape, dtype=int)
    for lo, hi in merge_boxes(blocked):
        covered[lo[0] : hi[0] + 1, lo[1] : hi[1] + 1, lo[2] : hi[2] + 1] += 1
    assert np.array_equal(covered, blocked.astype(int))  # every blocked cell once, nothing else


def boxes_of(sdf_path):
    from xml.etree import ElementTree as ET

    world = ET.parse(sdf_path).getroot().find("world")
    link = world.find("model[@name='obstacles']/link")
    boxes = []
    for collision in link.findall("collision"):
        pose = np.array(collision.find("pose").text.split(), dtype=float)[:3]
        size = np.array(collision.find("geometry/box/size").text.split(), dtype=float)
        boxes.append((pose, size))
    assert len(link.findall("visual")) == len(boxes)
    spawns = {
        m.get("name"): np.array(m.find("pose").text.split(), dtype=float)[:3]
        for m in world.findall("model")
        if m.get("name") not in ("ground_plane", "obstacles")
    }
    return boxes, spawns


def assert_sibling_names_unique(element) -> None:
    """libsdformat's rule (``gz sdf -k``): named children of one element have distinct
    names, plugins exempt."""
    names = [c.get("name") for c in element if c.get("name") is not None and c.tag != "plugin"]
    assert len(names) == len(set(names)), f"<{element.tag}> has children sharing a name"
    for child in element:
        assert_sibling_names_unique(child)


def test_gazebo_world_rebuilds_the_map_without_its_ring(tmp_path, doughnut_plan):
    from paretoswarm.export import write_gazebo
    from paretoswarm.formats.thesis_map import without_ring

    (path,) = write_gazebo(doughnut_plan, tmp_path)
    boxes, spawns = boxes_of(path)
    blocked = ps.load_map(doughnut_plan.map).blocked
    cell, origin = np.array(doughnut_plan.cell_size), np.array(doughnut_plan.origin)
    rebuilt = np.zeros(blocked.shape, dtype=int)
    for centre, size in boxes:
        lo = np.rint((centre - size / 2 - origin) / cell + 0.5).astype(int)
        hi = np.rint((centre + size / 2 - origin) / cell - 0.5).astype(int)
        rebuilt[lo[0] : hi[0] + 1, lo[1] : hi[1] + 1, lo[2] : hi[2] + 1] += 1
    assert np.array_equal(rebuilt, without_ring(blocked).astype(int))
    assert not rebuilt[0].any() and not rebuilt[:, 0].any()  # the ring is left out
    assert len(boxes) <= 8  # a wall with a hole is a handful of boxes, not one per cell
    from xml.etree import ElementTree as ET

    root = ET.parse(path).getroot()
    assert_sibling_names_unique(root)
    assert root.find(".//include") is None and "model://" not in path.read_text()  # nothing to resolve
    spots = np.array([spawns[r.name] for r in doughnut_plan.robots])
    assert np.all(spots[:, 2] == 0)  # on the floor, each on its own spot
    assert len({tuple(s) for s in spots}) == len(spots)


def test_gazebo_stands_a_2d_maps_walls_on_the_ground(tmp_path, fixtures):
    from paretoswarm.export import write_gazebo

    plan = plan_2d(fixtures)
    (path,) = write_gazebo(plan, tmp_path)
    boxes, _ = boxes_of(path)
    assert boxes
    for centre, size in boxes:
        assert centre[2] - size[2] / 2 == pytest.approx(0.0)


def test_gazebo_needs_the_plan_map(tmp_path):
    plan = two_robot_plan([(0, 0, 0), (1, 0, 0)], [(3, 3, 0), (3, 3, 0)])
    plan.save(tmp_path / "p.json")
    cmd = [
        sys.executable,
        "-m",
        "paretoswarm.cli",
        "export",
        "gazebo",
        str(tmp_path / "p.json"),
        "--out",
        str(tmp_path),
    ]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert result.returncode == 2 and "names no map" in result.stderr and "Traceback" not in result.stderr


def test_protocol_counts_only_fresh_reports_within_the_euclidean_tolerance():
    from paretoswarm.execution.protocol import WaypointProtocol

    waypoints = np.array([[[0, 0, 1], [1, 0, 1]], [[0, 2, 1], [1, 2, 1]]], dtype=float)
    protocol = WaypointProtocol(waypoints, tolerance=0.15)
    sent = protocol.send(1.0)
    sent[:] = 99.0  # the caller's copy: the protocol's setpoints do not alias it
    assert protocol.setpoints()[0, 0] == 0.0
    assert not protocol.report(0, [0, 0, 1], stamp=0.5)  # measured before the send: stale
    assert not protocol.report(1, [0, 2, 1], stamp=1.0)  # at the send instant: still stale
    assert not protocol.report(0, [0.3, 0, 1], stamp=1.1)  # 0.3 m off (0.09 squared < 0.15)
    assert not protocol.report(0, [0.12, 0, 1], stamp=1.2)  # within: robot 0 has reached
    assert protocol.k == 0
    assert protocol.report(1, [0, 2.1, 1], stamp=1.3)  # the last one in: advance
    assert protocol.k == 1 and protocol.advances == [1.3]
    protocol.send(1.3)
    assert not protocol.report(0, [1, 0, 1], stamp=1.3)
    assert protocol.report(0, [1, 0, 1], stamp=1.4) is False and not protocol.done
    protocol.report(1, [1, 2, 1], stamp=1.5)
    assert protocol.done


def test_simulated_protocol_never_advances_early(doughnut_plan):
    from paretoswarm.execution.sim import simulate

    exact = simulate(doughnut_plan, noise=0.0)
    assert exact.completed and exact.advances == doughnut_plan.makespan and exact.intrusions == []
    noisy = simulate(doughnut_plan, noise=0.1, seed=3)
    assert noisy.completed and noisy.advances == doughnut_plan.makespan
    assert noisy.min_separation > 0.2  # 0.375 m cells, 10 cm noise: still apart


def test_simulated_trajectory_following_ends_on_time(doughnut_plan):
    from paretoswarm.execution.sim import simulate

    traj = time_parametrize(doughnut_plan)
    result = simulate(doughnut_plan, mode="trajectory", noise=0.0)
    assert result.completed and result.completion_time == pytest.approx(traj.duration, abs=0.05)
    # without noise the drones track the plan closely: the same closest approach, give or take
    p = traj.positions(np.linspace(0, traj.duration, 20_001))
    planned = min(np.linalg.norm(p[a] - p[b], axis=1).min() for a in range(4) for b in range(a + 1, 4))
    assert abs(result.min_separation - planned) < 0.1


def test_simulation_reports_a_near_miss():
    from paretoswarm.execution.sim import simulate

    plan = two_robot_plan([(0, 0, 0), (1, 0, 0)], [(1, 0, 0), (1, 1, 0)])
    result = simulate(plan, mode="trajectory", noise=0.0, envelope=Envelope(0.15, 0.01))
    assert [(a, b) for a, b, _, _ in result.intrusions] == [("a", "b")]


def test_cli_simulate_plans_a_scenario_first(fixtures):
    cmd = [sys.executable, "-m", "paretoswarm.cli", "simulate", str(fixtures / "tiny.yaml"), "--noise", "0"]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert "completed in" in result.stdout and "Traceback" not in result.stderr


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    small_scenarios(density=0.1, max_paths=2),
    st.tuples(st.floats(0.1, 0.4), st.floats(0.1, 0.4)),
    st.sampled_from(["exact", "lg", "lg2", "auto"]),
)
def test_envelope_model_plans_pass_the_safety_check_by_construction(sc, cell_xy, solver):
    if sc is None:
        return
    world = sc.world.with_transform(cell_size=[cell_xy[0], cell_xy[1], 0.2])
    sc = sc.with_world(world).with_fleet(robot="crazyflie", margin=0.0)
    try:
        plan = ps.plan(sc, solver=solver)
    except ps.NoSolutionError:
        return
    assert plan.collision == "envelope" and plan.envelope == (0.15, 0.30)
    assert intrusions(time_parametrize(plan), Envelope(*plan.envelope)) == []
    assert validate_plan(plan, sc.world.blocked) == []


def test_envelope_plans_round_trip_and_check_uses_their_radii(tmp_path, doughnut_plan):
    sc = ps.load_scenario(example_path("doughnut.yaml"))
    sc = sc.with_fleet(collision="envelope", radius_xy=0.2, radius_z=0.45, margin=0.0)
    plan = ps.plan(sc)
    plan.save(tmp_path / "p.json")
    again = Plan.load(tmp_path / "p.json")
    assert again.envelope == (0.2, 0.45) and again.collision == "envelope"
    cmd = [sys.executable, "-m", "paretoswarm.cli", "check", str(tmp_path / "p.json")]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert result.returncode == 0 and "no pair comes inside the envelope" in result.stdout
    assert intrusions(time_parametrize(again), Envelope(0.2, 0.45)) == []
    assert "envelope" not in doughnut_plan.to_json()  # cell-model plans do not carry it


class FakeTransport:
    """Records the goals the executor publishes; the test drives the clock."""

    def __init__(self) -> None:
        self.clock = 0.0
        self.goals: dict[str, list] = {}

    def now(self) -> float:
        return self.clock

    def publish_goal(self, robot, position) -> None:
        self.goals.setdefault(robot, []).append(tuple(float(v) for v in position))


def test_ros2_executor_advances_only_on_fresh_reports_within_tolerance(doughnut_plan):
    from paretoswarm.execution.ros2 import WaypointExecutor

    transport = FakeTransport()
    executor = WaypointExecutor(doughnut_plan, transport, tolerance=0.15)
    traj = time_parametrize(doughnut_plan)
    executor.start()
    assert {n: g[-1] for n, g in transport.goals.items()} == {
        n: tuple(traj.waypoints[k, 0]) for k, n in enumerate(traj.names)
    }
    advances = 0
    for k in range(1, traj.waypoints.shape[1]):
        stale = transport.clock - 0.5  # measured before the current waypoint was sent
        transport.clock += 1.0
        for r, name in enumerate(traj.names):
            executor.on_pose(name, traj.waypoints[r, k - 1], stale)
        assert executor.waypoint == k - 1, "a stale report advanced the fleet"
        for r, name in enumerate(traj.names[:-1]):
            executor.on_pose(name, traj.waypoints[r, k - 1] + [0.1, 0.0, 0.0], transport.clock + 0.1)
        assert executor.waypoint == k - 1, "advanced before the last robot reported"
        executor.on_pose("stranger", (0, 0, 0), transport.clock + 0.1)  # ignored
        last = len(traj.names) - 1
        executor.on_pose(traj.names[last], traj.waypoints[last, k - 1] + [0.0, 0.2, 0.0], transport.clock + 0.2)
        assert executor.waypoint == k - 1, "0.2 m off counted as within 0.15 m"
        transport.clock += 0.3  # the executor sends the next waypoint at this time
        executor.on_pose(traj.names[last], traj.waypoints[last, k - 1], transport.clock)
        assert executor.waypoint == k
        advances += 1
        assert transport.goals[traj.names[0]][-1] == tuple(traj.waypoints[0, k])
    for r, name in enumerate(traj.names):
        executor.on_pose(name, traj.waypoints[r, -1], transport.clock + 1.0)
    assert executor.done and advances == doughnut_plan.makespan


def test_ros2_command_without_rclpy_is_a_one_line_error(tmp_path, doughnut_plan):
    doughnut_plan.save(tmp_path / "p.json")
    result = subprocess.run(
        [sys.executable, "-m", "paretoswarm.cli", "ros2", str(tmp_path / "p.json")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    try:
        import rclpy  # noqa: F401
    except ImportError:
        assert result.returncode == 2 and "rclpy is not available" in result.stderr
        assert "Traceback" not in result.stderr


def test_rosbag_export_reads_back_as_the_trajectory(tmp_path, doughnut_plan):
    pytest.importorskip("rosbags", reason="rosbags (the ros extra) is not installed")
    from paretoswarm.export import write_rosbag
    from paretoswarm.export.flight import make_flight
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    (bag,) = write_rosbag(doughnut_plan, tmp_path, rate=10.0)
    store = get_typestore(Stores.ROS2_HUMBLE)
    traj = time_parametrize(doughnut_plan)
    flight = make_flight(doughnut_plan)  # the poses are what the Crazyflies fly
    seen = {}
    with Reader(bag) as reader:
        topics = {c.topic for c in reader.connections}
        assert topics == {f"/{n}/{kind}" for n in traj.names for kind in ("pose", "goal")}
        for connection, timestamp, raw in reader.messages():
            msg = store.deserialize_cdr(raw, connection.msgtype)
            name, kind = connection.topic.strip("/").split("/")
            t = timestamp * 1e-9
            assert msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9 == pytest.approx(t, abs=1e-6)
            p = np.array([msg.pose.position.x, msg.pose.position.y, msg.pose.position.z])
            want = flight.positions(np.array([t])) if kind == "pose" else traj.positions(t)
            assert p == pytest.approx(want[traj.index(name), 0], abs=1e-6)
            seen[kind] = seen.get(kind, 0) + 1
    assert seen["goal"] == len(traj.names) * traj.waypoints.shape[1]
    assert seen["pose"] >= len(traj.names) * int(flight.duration * 10)


def test_rosbag_metadata_is_what_ros2_humble_reads(tmp_path, doughnut_plan):
    # Humble's metadata reader knows versions up to 8, and there offered_qos_profiles is a
    # YAML string (version 9 made it a list, which Humble cannot read)
    pytest.importorskip("rosbags", reason="rosbags (the ros extra) is not installed")
    import yaml
    from paretoswarm.export import write_rosbag

    (bag,) = write_rosbag(doughnut_plan, tmp_path, rate=2.0)
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["version"] == 8
    for topic in info["topics_with_message_count"]:
        assert isinstance(topic["topic_metadata"]["offered_qos_profiles"], str)


def test_gazebo_rejects_a_plan_that_does_not_fit_its_map(tmp_path, doughnut_plan):
    from paretoswarm.export import write_gazebo

    robot = dataclasses.replace(doughnut_plan.robots[0], start=(99, 0, 0))
    wrong = dataclasses.replace(doughnut_plan, robots=[robot, *doughnut_plan.robots[1:]])
    with pytest.raises(ps.InvalidInputError, match="outside the map"):
        write_gazebo(wrong, tmp_path)


def test_an_unknown_robot_name_is_a_clear_error(doughnut_plan):
    with pytest.raises(ps.InvalidInputError, match="no robot named 'nobody'"):
        time_parametrize(doughnut_plan).pieces("nobody")


def gif_frames(path):
    from PIL import Image

    im = Image.open(path)
    frames = []
    for k in range(im.n_frames):
        im.seek(k)
        frames.append(np.asarray(im.convert("RGB"), dtype=float))
    return frames


def test_render_writes_a_moving_non_blank_gif(tmp_path, doughnut_plan):
    from paretoswarm.viz import render_plan

    blocked = ps.load_map(doughnut_plan.map).blocked
    report = render_plan(doughnut_plan, blocked, tmp_path / "plan.gif", frames_per_step=2, size=(320, 240))
    frames = gif_frames(report.path)
    assert len(frames) == report.frames == 2 * doughnut_plan.makespan + 1
    assert frames[0].shape == (240, 320, 3)
    assert all(f.std() > 5 for f in frames)  # not blank
    assert np.abs(frames[0] - frames[-1]).mean() > 0.5  # the robots moved


def test_render_draws_2d_maps_from_above_and_caps_frames(tmp_path, fixtures, monkeypatch):
    from paretoswarm.viz import render, render_plan

    plan = plan_2d(fixtures)
    monkeypatch.setattr(render, "MAX_FRAMES", 3)
    report = render_plan(plan, ps.load_map(plan.map).blocked, tmp_path / "flat.gif", size=(200, 160))
    assert report.frames == 3 and any("capped" in n for n in report.notes)
    assert len(gif_frames(report.path)) == 3
    with pytest.raises(ps.InvalidInputError, match="animations are .gif or .mp4"):
        render_plan(plan, ps.load_map(plan.map).blocked, tmp_path / "flat.png")
