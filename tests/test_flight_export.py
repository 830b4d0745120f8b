"""Crazyflie exports within the hardware's limits: trajectory memory, take-off spots, flight
height, and the dependency-graph runner the scripts carry."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import paretoswarm as ps
import pytest
import yaml
from paretoswarm.errors import InvalidInputError
from paretoswarm.examples import example_path
from paretoswarm.execution.safety import Envelope
from paretoswarm.execution.trajectory import time_parametrize
from paretoswarm.export import write_cflib, write_crazyswarm2
from paretoswarm.export.flight import ADG_RUNNER, make_flight
from paretoswarm.export.pieces import MAX_RUN, evaluate, flight_segments
from paretoswarm.export.takeoff import SPOT_SPACING, plan_ground
from paretoswarm.fleet import MEMORY_PIECES
from paretoswarm.plan import Plan, RobotPlan


@pytest.fixture(scope="module")
def doughnut_plan():
    return ps.plan(ps.load_scenario(example_path("doughnut.yaml")))


def plan_of(schedules: dict[str, list[tuple]], cell=(0.5, 0.5, 0.5), origin=(0.0, 0.0, 0.5)) -> Plan:
    robots = [RobotPlan(n, s[0], s[-1], list(dict.fromkeys(s)), 0, s, len(s) - 1) for n, s in schedules.items()]
    m = max(len(s) for s in schedules.values()) - 1
    return Plan(None, cell, origin, "cell", m, 0, 0, robots)


def csv_pieces(path) -> list[tuple[float, np.ndarray]]:
    rows = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    assert rows.shape[1] == 1 + 4 * 8
    assert np.all(rows[:, 25:] == 0)  # yaw stays 0
    return [(r[0], r[1:25].reshape(3, 8)) for r in rows]


def test_a_straight_run_is_one_piece_and_a_zigzag_is_cut_into_uploads_that_fit(tmp_path):
    zigzag = [(i % 2, 0, 0) for i in range(2 * MEMORY_PIECES + 5)]
    straight = [(4, min(i, 40), 0) for i in range(len(zigzag))]
    plan = plan_of({"zig": zigzag, "run": straight})
    write_crazyswarm2(plan, tmp_path)
    flight = json.loads((tmp_path / "flight.json").read_text())
    assert len(flight["segments"]) >= 3
    traj = time_parametrize(plan)
    for name in ("zig", "run"):
        start = 0.0
        for k, seg in enumerate(flight["segments"]):
            pieces = csv_pieces(tmp_path / "trajectories" / f"{name}_{k}.csv")
            assert len(pieces) <= MEMORY_PIECES
            assert sum(d for d, _ in pieces) == pytest.approx(seg["duration"])
            # each upload ends on the plan's waypoint of its last step (the fleet hovers there)
            end = evaluate(pieces, np.array([seg["duration"]]))[0]
            assert end == pytest.approx(traj.waypoints[traj.index(name), seg["last_step"]], abs=1e-6)
            start += seg["duration"]
        assert start == pytest.approx(traj.duration)
    # the 40-move run: pieces of at most MAX_RUN moves, plus a cut and the wait per upload
    runs = sum(len(csv_pieces(p)) for p in (tmp_path / "trajectories").glob("run_*.csv"))
    assert runs <= -(-40 // MAX_RUN) + 2 * len(flight["segments"])


def test_merged_pieces_keep_the_doughnut_out_of_the_envelope_and_within_the_limits(doughnut_plan):
    traj = time_parametrize(doughnut_plan)
    (segment,) = flight_segments(traj, Envelope.kept(doughnut_plan.fleet))
    t = np.linspace(0, traj.duration, 20_001)
    p = np.stack([evaluate(pieces, t) for pieces in segment.pieces])
    assert p[:, -1] == pytest.approx(traj.waypoints[:, -1])
    for a in range(len(p)):
        for b in range(a + 1, len(p)):
            assert np.min(np.linalg.norm((p[a] - p[b]) / Envelope.kept(doughnut_plan.fleet).radii, axis=1)) >= 1.0
    dt = t[1] - t[0]
    assert np.linalg.norm(np.diff(p, axis=1), axis=2).max() / dt <= traj.limits.v_max * 1.001
    assert max(len(x) for x in segment.pieces) < max(len(traj.pieces(n)) for n in traj.names)


def test_stacked_drones_take_off_from_distinct_spots(tmp_path, doughnut_plan):
    write_crazyswarm2(doughnut_plan, tmp_path)
    config = yaml.safe_load((tmp_path / "crazyflies.yaml").read_text())
    spots = np.array([r["initial_position"] for r in config["robots"].values()])
    assert np.all(spots[:, 2] == 0)
    for a in range(len(spots)):
        for b in range(a + 1, len(spots)):
            assert np.linalg.norm(spots[a, :2] - spots[b, :2]) >= Envelope().radius_xy
    flight = json.loads((tmp_path / "flight.json").read_text())
    traj = time_parametrize(doughnut_plan)
    for k, name in enumerate(traj.names):
        up, down = np.array(flight["up"][name]), np.array(flight["down"][name])
        assert up[0] == pytest.approx(spots[k]) and up[-1] == pytest.approx(traj.waypoints[k, 0])
        assert down[0] == pytest.approx(traj.waypoints[k, -1]) and down[-1][2] == 0
        assert np.all(np.abs(np.diff(up, axis=0)).astype(bool).sum(axis=1) == 1)  # axis-aligned legs


def test_take_off_and_landing_spots_are_at_least_0_3_m_apart_whatever_the_envelope(tmp_path):
    # the seed's point robots on 0.2 m cells: their envelope would allow spots a cell apart;
    # three stacked drones and a neighbour take off, and land stacked elsewhere
    schedules = {
        "low": [(2, 2, 0), (2, 3, 0), (2, 4, 0), (2, 4, 0), (2, 4, 0)],
        "mid": [(2, 2, 1), (2, 2, 1), (2, 3, 1), (2, 4, 1), (2, 4, 1)],
        "top": [(2, 2, 2), (2, 2, 2), (2, 2, 2), (2, 3, 2), (2, 4, 2)],
        "side": [(3, 2, 0), (4, 2, 0), (4, 3, 0), (4, 3, 0), (4, 3, 0)],
    }
    plan = plan_of(schedules, cell=(0.2, 0.2, 0.2), origin=(0.0, 0.0, 0.4))
    flight = make_flight(plan)
    assert Envelope.kept(plan.fleet).radius_xy < 0.3
    for spots in (flight.ground.spots, flight.ground.landing):
        gaps = np.linalg.norm(spots[:, None] - spots[None], axis=2) + np.diag(np.full(len(spots), np.inf))
        assert gaps.min() >= SPOT_SPACING - 1e-9
    write_crazyswarm2(plan, tmp_path)
    config = yaml.safe_load((tmp_path / "crazyflies.yaml").read_text())
    written = np.array([r["initial_position"] for r in config["robots"].values()])
    assert written == pytest.approx(flight.ground.spots, abs=1e-4)


def test_a_room_too_small_for_the_spots_is_refused_in_one_line():
    # a 1 x 2 column of 0.2 m cells holds one spot 0.3 m from any other, not two
    blocked = np.zeros((1, 2, 2), dtype=bool)
    plan = plan_of({"a": [(0, 0, 1)], "b": [(0, 1, 1)]}, cell=(0.2, 0.2, 0.2), origin=(0.0, 0.0, 0.4))
    with pytest.raises(InvalidInputError, match="room cannot hold") as e:
        plan_ground(plan, blocked, Envelope.kept(plan.fleet))
    assert "\n" not in str(e.value)


def test_a_2d_plan_flies_at_a_height_not_on_the_floor(tmp_path, fixtures):
    plan = ps.plan(ps.scenario_from_movingai(fixtures / "tiny-movingai.map", fixtures / "tiny.scen", 2))
    plan.save(tmp_path / "p.json")
    cmd = [sys.executable, "-m", "paretoswarm.cli", "export", "crazyswarm2", str(tmp_path / "p.json")]
    (tmp_path / "cs").mkdir()  # export writes only into a folder that exists
    done = subprocess.run([*cmd, "--out", str(tmp_path / "cs"), "--height", "1.2"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "2D plan: flown at 1.20 m" in done.stdout
    flight = json.loads((tmp_path / "cs" / "flight.json").read_text())
    for name, up in flight["up"].items():
        assert up[1][2] == pytest.approx(1.2)  # take-off target height
        z = evaluate(csv_pieces(tmp_path / "cs" / "trajectories" / f"{name}_0.csv"), np.linspace(0, 1, 5))[:, 2]
        assert z == pytest.approx(1.2)


def test_cells_below_the_floor_are_refused_in_one_line(tmp_path):
    plan = plan_of({"a": [(0, 0, 1), (0, 1, 1)]}, origin=(0.0, 0.0, -2.0))
    plan.save(tmp_path / "p.json")
    cmd = [sys.executable, "-m", "paretoswarm.cli", "export", "cflib", str(tmp_path / "p.json")]
    (tmp_path / "cf").mkdir()
    done = subprocess.run([*cmd, "--out", str(tmp_path / "cf")], capture_output=True, text=True)
    assert done.returncode == 2 and "below the floor" in done.stderr and "Traceback" not in done.stderr
    assert not (tmp_path / "cf" / "flight.json").exists()


def test_cflib_memory_of_every_upload_fits_4096_bytes(tmp_path, doughnut_plan):
    import py_compile

    pytest.importorskip("cflib", reason="cflib (the crazyflie extra) is not installed")
    from paretoswarm.export.cflib_script import poly4d_pieces

    write_cflib(doughnut_plan, tmp_path)
    py_compile.compile(str(tmp_path / "fly_cflib.py"), doraise=True)
    for path in (tmp_path / "trajectories").glob("*.csv"):
        memory = poly4d_pieces(csv_pieces(path))
        data = b"".join(bytes(p.pack()) for p in memory)
        assert len(data) == 132 * len(memory) <= 4096


def test_the_scripts_adg_runner_flies_every_drone_home_in_dependency_order(tmp_path, doughnut_plan):
    write_crazyswarm2(doughnut_plan, tmp_path)
    flight = json.loads((tmp_path / "flight.json").read_text())
    namespace: dict = {}
    exec(compile(ADG_RUNNER, "adg_runner", "exec"), namespace)  # the code fly.py carries
    clock = [0.0]
    commands: list[tuple[float, str, list, float]] = []
    namespace["run_adg"](
        flight,
        lambda n, p, d: commands.append((clock[0], n, p, d)),
        lambda: clock[0],
        lambda dt: clock.__setitem__(0, clock[0] + dt),
    )
    robots = {r["name"]: r for r in flight["adg"]["robots"]}
    for name, r in robots.items():
        mine = [c for c in commands if c[1] == name]
        assert mine[-1][2] == pytest.approx(r["positions"][-1])  # home
        for (t0, _, _, d), (t1, _, _, _) in zip(mine, mine[1:], strict=False):
            assert t1 >= t0 + d - 1e-9  # one goTo at a time, each finished first
    # the commanded positions (the commander's degree-7 goTo) never bring two drones inside
    # the envelope
    from paretoswarm.execution.trajectory import profile

    horizon = max(t + d for t, _, _, d in commands) + 0.1
    ts = np.arange(0, horizon, 0.01)
    pos = {}
    for name, r in robots.items():
        p = np.repeat(np.array([r["positions"][0]]), len(ts), axis=0)
        last = np.array(r["positions"][0])
        for t0, _, target, d in (c for c in commands if c[1] == name):
            sel = ts >= t0
            frac = profile(np.clip((ts[sel] - t0) / d, 0, 1))[:, None]
            p[sel] = last + (np.array(target) - last) * frac
            last = np.array(target)
        pos[name] = p
    names = list(pos)
    for a in range(len(names)):
        for b in range(a + 1, len(names)):
            assert np.min(np.linalg.norm((pos[names[a]] - pos[names[b]]) / Envelope().radii, axis=1)) >= 1.0
