"""Every export read the way its consumer reads it: Crazyswarm2's CSV loader
(crazyflie_py/uav_trajectory.py), libMultiRobotPlanning's visualize.py, a rosbag2 read back
with the rosbags library; and every export of one plan describes one flight."""

from __future__ import annotations

import json

import numpy as np
import pytest
from paretoswarm.export import export_plan
from paretoswarm.export.flight import make_flight
from paretoswarm.plan import Plan, RobotPlan


def plan_of(schedules: dict[str, list[tuple]], cell=(0.5, 0.5, 0.5), origin=(0.0, 0.0, 0.5)) -> Plan:
    m = max(len(s) for s in schedules.values()) - 1
    padded = {n: s + [s[-1]] * (m + 1 - len(s)) for n, s in schedules.items()}
    robots = [RobotPlan(n, s[0], s[-1], list(dict.fromkeys(s)), 0, s, m) for n, s in padded.items()]
    return Plan(None, cell, origin, "cell", m, 0, 0, robots)


class CrazyswarmTrajectory:
    """What Crazyswarm2's ``Trajectory.loadcsv`` and ``eval`` do with a file: rows read by
    ``numpy.loadtxt(delimiter=',', skiprows=1)`` (no ``ndmin``: an old release, and a
    one-row file is a vector there), columns 0 the duration, 1-8 x, 9-16 y, 17-24 z, 25-32
    yaw; the first piece whose end is at or after t is evaluated by Horner's rule."""

    def __init__(self, path):
        data = np.loadtxt(path, delimiter=",", skiprows=1)
        self.pieces = [(row[0], row[1:9], row[9:17], row[17:25], row[25:33]) for row in data]
        self.duration = np.sum(data[:, 0])

    def position(self, t: float) -> np.ndarray:
        assert 0 <= t <= self.duration
        start = 0.0
        for duration, *axes in self.pieces:
            if t <= start + duration:
                return np.array([_horner(c, t - start) for c in axes[:3]])
            start += duration
        raise AssertionError(f"t = {t} is past the last piece")


def _horner(coeffs, t: float) -> float:
    value = 0.0
    for c in reversed(coeffs):
        value = value * t + c
    return value


def assert_crazyswarm_reads_the_flight(out, flight):
    """Every trajectory file, read and evaluated by Crazyswarm2's rules, is the flight's
    upload to within 1e-6 m."""
    data = json.loads((out / "flight.json").read_text())
    for r, name in enumerate(flight.names):
        for k, upload in enumerate(flight.uploads):
            loaded = CrazyswarmTrajectory(out / "trajectories" / f"{data['files'][name]}_{k}.csv")
            assert loaded.duration == pytest.approx(upload.end - upload.start, abs=1e-6)
            start = upload.start
            for t in np.linspace(0, loaded.duration - 1e-9, 23):  # its eval sums the durations one by one
                want = flight.positions(np.array([start + t]))[r, 0]
                assert np.abs(loaded.position(t) - want).max() < 1e-6


def test_crazyswarm2_reads_every_file_of_a_fleet_where_a_drone_never_moves(tmp_path):
    zigzag = [(i % 2, 0, 0) for i in range(40)]
    plan = plan_of({"zig": zigzag, "still": [(3, 3, 0)], "hop": [(5, 0, 0), (5, 1, 0)]})
    export_plan("crazyswarm2", plan, tmp_path)
    flight = make_flight(plan)
    assert len(flight.uploads) >= 2  # "still" and "hop" have one-piece stretches in each
    assert_crazyswarm_reads_the_flight(tmp_path, flight)


def test_crazyswarm2_reads_the_oval20_flight(tmp_path, fixtures):
    plan = Plan.load(fixtures / "oval20-6-cell.plan.json")
    export_plan("crazyswarm2", plan, tmp_path)
    assert_crazyswarm_reads_the_flight(tmp_path, make_flight(plan))


def read_bag(bag) -> dict[str, list[tuple[float, np.ndarray]]]:
    """(stamp s, position) per topic, read back with the rosbags library."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    out: dict[str, list] = {}
    with Reader(bag) as reader:
        for connection, _, raw in reader.messages():
            msg = store.deserialize_cdr(raw, connection.msgtype)
            p = msg.pose.position
            stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
            out.setdefault(connection.topic, []).append((stamp, np.array([p.x, p.y, p.z])))
    return out


@pytest.mark.parametrize("height", [None, 1.3])
def test_the_rosbag_replays_what_the_crazyflies_fly_at_their_height(tmp_path, height):
    pytest.importorskip("rosbags", reason="rosbags (the ros extra) is not installed")
    # a ground plan (plane 0 on the floor): straight runs (merged pieces), a turn, a drone
    # that waits throughout, more steps than one upload holds
    run = [(0, min(i, 9), 0) for i in range(12)] + [(min(i, 6), 9, 0) for i in range(1, 30)]
    plan = plan_of({"run": run, "zig": [(4 + i % 2, 0, 0) for i in range(41)], "still": [(8, 4, 0)]}, origin=(0, 0, 0))
    export_plan("crazyswarm2", plan, tmp_path / "cs", height)
    export_plan("rosbag", plan, tmp_path, height)
    flight = make_flight(plan, height=height)
    files = json.loads((tmp_path / "cs" / "flight.json").read_text())["files"]
    starts = np.cumsum([0.0] + [u.end - u.start for u in flight.uploads])
    poses = read_bag(tmp_path / "rosbag")
    assert len(flight.uploads) >= 2
    for name in (r.name for r in plan.robots):
        folder = tmp_path / "cs" / "trajectories"
        uploads = [CrazyswarmTrajectory(folder / f"{files[name]}_{k}.csv") for k in range(len(starts) - 1)]
        for t, p in poses[f"/{name}/pose"]:
            assert p[2] == pytest.approx(height or 1.0)
            k = min(int(np.searchsorted(starts, t, side="right")) - 1, len(uploads) - 1)
            assert np.abs(p - uploads[k].position(min(t - starts[k], uploads[k].duration - 1e-9))).max() < 1e-6


def test_a_height_for_a_3d_plan_is_refused_not_ignored(tmp_path):
    from paretoswarm.errors import InvalidInputError

    plan = plan_of({"a": [(0, 0, 0), (0, 0, 1)], "b": [(2, 2, 1)]})
    for fmt in ("crazyswarm2", "cflib", "rosbag"):
        with pytest.raises(InvalidInputError, match="--height is where a 2D plan flies"):
            export_plan(fmt, plan, tmp_path / fmt, 1.0)


def visualize_reads(instance: dict, schedule: dict) -> int:
    """What libMultiRobotPlanning's example/visualize.py does with an instance and a
    schedule before it draws: every instance agent's name is looked up in the schedule (its
    last state's t gives the length), and every schedule entry in the agents it drew. Returns
    the frames' horizon; a name it cannot find raises KeyError, as there."""
    drawn = {}
    horizon = 0
    for agent in instance["agents"]:
        drawn[agent["name"]] = agent["start"]
        horizon = max(horizon, schedule["schedule"][agent["name"]][-1]["t"])
    for name in schedule["schedule"]:
        drawn[name]  # noqa: B018 - the animation's lookup
    return horizon


def solver_output(instance: dict, paths: list[list[tuple[int, int]]]) -> dict:
    """A schedule as libMultiRobotPlanning's solvers write one: agents named ``agent`` and
    their index in the instance."""
    return {
        "schedule": {f"agent{a}": [{"x": x, "y": y, "t": t} for t, (x, y) in enumerate(p)] for a, p in enumerate(paths)}
    }


def test_libmrp_visualize_reads_our_instance_with_our_schedule_and_with_its_solvers_output(tmp_path):
    import yaml

    plan = plan_of({"d0": [(0, 0, 0), (1, 0, 0)], "a0": [(2, 2, 0), (2, 1, 0), (2, 0, 0)], "cf 3": [(3, 3, 0)]})
    export_plan("libmrp", plan, tmp_path)
    instance = yaml.safe_load((tmp_path / "instance.yaml").read_text())
    ours = yaml.safe_load((tmp_path / "schedule.yaml").read_text())
    assert visualize_reads(instance, ours) == plan.makespan
    # a solver run on our instance names its agents by their index
    paths = [[(a["start"][0], a["start"][1])] for a in instance["agents"]]
    assert visualize_reads(instance, solver_output(instance, paths)) == 0
    names = yaml.safe_load((tmp_path / "names.yaml").read_text())
    assert names == {f"agent{k}": r.name for k, r in enumerate(plan.robots)}


def test_the_bags_messages_are_what_rosbags_serializes():
    pytest.importorskip("rosbags", reason="rosbags (the ros extra) is not installed")
    from paretoswarm.export.rosbag import TYPESTORE, _serialized, pose_messages
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(getattr(Stores, TYPESTORE))
    rng = np.random.default_rng(5)
    times = np.sort(rng.uniform(0, 3000, 50))
    positions = rng.normal(size=(50, 3)) * 10
    for frame in ("world", "a much longer frame name"):
        got = pose_messages(store, frame, times, positions)
        for t, p, raw in zip(times, positions, got, strict=True):
            ns = int(np.rint(t * 1e9))
            assert raw == _serialized(store, frame, ns // 10**9, ns % 10**9, *map(float, p))


def test_the_firmware_flies_the_uploads_in_float32_within_0_1_mm(tmp_path, fixtures):
    # the Crazyflie keeps cflib's packed poly4d pieces (33 little-endian float32 each) and
    # evaluates them in single precision
    pytest.importorskip("cflib", reason="cflib (the crazyflie extra) is not installed")
    import struct

    from paretoswarm.export.cflib_script import poly4d_pieces

    flight = make_flight(Plan.load(fixtures / "oval20-6-cell.plan.json"))
    offset = 0.0
    for upload in flight.uploads:
        for r in range(len(flight.names)):
            times, got, start = [], [], 0.0
            for piece in poly4d_pieces(upload.pieces[r]):
                values = np.array(struct.unpack("<33f", bytes(piece.pack())), dtype=np.float32)
                coeffs, duration = values[:24].reshape(3, 8), values[32]
                tau = np.linspace(0, duration, 9, dtype=np.float32)
                position = np.zeros((len(tau), 3), dtype=np.float32)
                for c in coeffs.T[::-1]:  # Horner's rule in float32
                    position = position * tau[:, None] + c
                times.append(offset + start + tau.astype(float))
                got.append(position)
                start += float(duration)
            want = flight.positions(np.concatenate(times))[r]
            assert np.abs(np.concatenate(got) - want).max() < 1e-4
        offset += upload.end - upload.start
