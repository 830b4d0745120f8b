"""Every export of a plan that carries a refined flight flies that flight: Crazyswarm2's
files evaluated by its reader's rules, cflib's packed float32 pieces, the rosbag's poses,
Gazebo's spots; a plan without one exports its steps as before. And the pieces of the
adapter (`export/source.py`) against brute force."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from paretoswarm.errors import InvalidInputError
from paretoswarm.execution.safety import Envelope
from paretoswarm.export import export_plan
from paretoswarm.export.flight import REFINED, STEPS, make_flight
from paretoswarm.export.pieces import evaluate, flight_segments, split_piece
from paretoswarm.export.source import closest_windows, step_uploads
from paretoswarm.plan import Plan
from paretoswarm.refine import flight_of
from paretoswarm.refine.flight import Upload, _rest_instants, _shifted
from test_export_consumers import CrazyswarmTrajectory, read_bag


@pytest.fixture(scope="module")
def refined(fixtures_folder) -> Plan:
    return Plan.load(fixtures_folder / "oval20-6-cell-refined.plan.json")


@pytest.fixture(scope="module")
def fixtures_folder():
    from conftest import FIXTURES

    return FIXTURES


def assert_files_fly(out, plan: Plan, lift: float = 0.0) -> None:
    """Every upload file, read and evaluated by Crazyswarm2's rules, is the refined flight
    (raised by ``lift``) to 1e-6 m, from the upload's start; at most 31 pieces, at least 2."""
    flight = flight_of(plan)
    data = json.loads((out / "flight.json").read_text())
    assert data["source"] == REFINED
    assert sum(s["duration"] for s in data["segments"]) == pytest.approx(flight.duration, abs=1e-9)
    for r, name in enumerate(flight.names):
        for k, segment in enumerate(data["segments"]):
            path = out / "trajectories" / f"{data['files'][name]}_{k}.csv"
            loaded = CrazyswarmTrajectory(path)
            assert 2 <= len(loaded.pieces) <= 31
            assert loaded.duration <= segment["duration"] + 1e-9
            for t in np.linspace(0, loaded.duration, 41):
                want = flight.sample(segment["start"] + t)[r] + np.array([0.0, 0.0, lift])
                assert np.abs(loaded.position(t) - want).max() < 1e-6
            # after its last piece the drone holds, as the flight does until the upload ends
            end = flight.sample(segment["start"] + segment["duration"])[r] + np.array([0.0, 0.0, lift])
            assert np.abs(loaded.position(loaded.duration) - end).max() < 1e-6


def test_crazyswarm2_files_fly_the_refined_flight(tmp_path, refined):
    report = export_plan("crazyswarm2", refined, tmp_path)
    assert any(note.startswith(REFINED) for note in report.notes)
    assert_files_fly(tmp_path, refined)


def test_a_2d_plans_refined_flight_is_lifted_to_the_flight_height(tmp_path, fixtures_folder):
    plan = Plan.load(fixtures_folder / "tiny-2d-refined.plan.json")
    assert flight_of(plan) is not None
    export_plan("crazyswarm2", plan, tmp_path, height=1.3)
    assert_files_fly(tmp_path, plan, lift=1.3 - plan.origin[2])


def test_cflib_packs_the_refined_flight_within_0_1_mm(tmp_path, refined):
    pytest.importorskip("cflib", reason="cflib (the crazyflie extra) is not installed")
    import struct

    from paretoswarm.export.cflib_script import poly4d_pieces

    flight, ours = flight_of(refined), make_flight(refined)
    for upload in ours.uploads:
        for r in range(len(flight.names)):
            start = 0.0
            for piece in poly4d_pieces(upload.pieces[r]):
                values = np.array(struct.unpack("<33f", bytes(piece.pack())), dtype=np.float32)
                coeffs, duration = values[:24].reshape(3, 8), values[32]
                tau = np.linspace(0, duration, 9, dtype=np.float32)
                position = np.zeros((len(tau), 3), dtype=np.float32)
                for c in coeffs.T[::-1]:  # Horner's rule in float32, as the firmware
                    position = position * tau[:, None] + c
                want = flight.sample(upload.start + start + tau.astype(float))[r]
                assert np.abs(position - want).max() < 1e-4
                start += float(duration)


def test_the_rosbag_replays_the_refined_flight(tmp_path, refined):
    pytest.importorskip("rosbags", reason="rosbags (the ros extra) is not installed")
    from rosbags.rosbag2 import Reader

    export_plan("rosbag", refined, tmp_path)
    flight = flight_of(refined)
    poses = read_bag(tmp_path / "rosbag")
    for r, name in enumerate(flight.names):
        stamps = np.array([t for t, _ in poses[f"/{name}/pose"]])
        assert stamps[-1] == pytest.approx(flight.duration, abs=0.05)
        got = np.array([p for _, p in poses[f"/{name}/pose"]])
        assert np.abs(got - flight.sample(stamps)[r]).max() < 1e-6
        # the goals: each visit's cell centre when the flight starts its hold there
        holds = [(s, lo) for kind, _v, s, _e, (lo, _hi) in flight.nodes[r] if kind == "hold"]
        goals = poses[f"/{name}/goal"]
        assert [round(t, 6) for t, _ in goals] == [round(s, 6) for s, _ in holds]
        assert np.allclose([p for _, p in goals], [lo for _, lo in holds])
    with Reader(tmp_path / "rosbag") as reader:  # the metadata counts what the bag holds
        for connection in reader.connections:
            assert connection.msgcount == len(poses[connection.topic])
        assert reader.message_count == sum(map(len, poses.values()))


def test_gazebo_spawns_on_the_spots_the_crazyflies_take_off_from(tmp_path, refined):
    from xml.etree import ElementTree as ET

    import yaml

    export_plan("gazebo", refined, tmp_path / "gz")
    export_plan("crazyswarm2", refined, tmp_path / "cs")
    config = yaml.safe_load((tmp_path / "cs" / "crazyflies.yaml").read_text())["robots"]
    world = ET.parse(tmp_path / "gz" / "world.sdf").getroot().find("world")
    for model in world.findall("model"):
        if model.get("name") in config:
            pose = [float(v) for v in model.find("pose").text.split()[:3]]
            assert pose == pytest.approx(config[model.get("name")]["initial_position"], abs=1e-4)


def test_a_plan_without_a_flight_exports_its_steps_as_before(tmp_path, refined):
    plain = dataclasses.replace(refined, flight=None)
    flight = make_flight(plain)
    assert flight.source == STEPS
    steps = step_uploads(flight_segments(flight.traj, Envelope.kept(plain.fleet)), flight.traj.step)
    assert [(u.start, u.end) for u in flight.uploads] == [(u.start, u.end) for u in steps]
    for ours, theirs in zip(flight.uploads, steps, strict=True):
        for a, b in zip(ours.pieces, theirs.pieces, strict=True):
            assert all(d == e and np.array_equal(c, f) for (d, c), (e, f) in zip(a, b, strict=True))
    export_plan("crazyswarm2", plain, tmp_path)
    data = json.loads((tmp_path / "flight.json").read_text())
    assert data["source"] == STEPS and all("first_step" in s for s in data["segments"])


def test_a_refined_flight_that_brings_two_drones_together_is_refused_in_one_line(tmp_path, refined):
    # the second drone flies the first's trajectory from its own start: they meet
    document = json.loads(json.dumps(refined.flight))
    document["robots"][1]["pieces"] = document["robots"][0]["pieces"]
    bad = dataclasses.replace(refined, flight=document)
    with pytest.raises(InvalidInputError, match=r"may come closer than .* envelope units") as caught:
        export_plan("crazyswarm2", bad, tmp_path)
    assert "\n" not in str(caught.value)


def test_a_split_piece_is_the_same_polynomial():
    rng = np.random.default_rng(3)
    for _ in range(20):
        piece = (float(rng.uniform(0.1, 4)), rng.normal(size=(3, 8)))
        t = np.linspace(0, piece[0], 57)
        assert np.abs(evaluate(split_piece(piece), t) - evaluate([piece], t)).max() < 1e-9 * max(
            1, np.abs(evaluate([piece], t)).max()
        )


def test_the_taylor_shift_is_numpys_polynomial_composition():
    rng = np.random.default_rng(4)
    for _ in range(50):
        c, s = rng.normal(size=(3, 8)), float(rng.uniform(-3, 3))
        composed = np.array([np.polynomial.Polynomial(c[k])(np.polynomial.Polynomial([s, 1.0])).coef for k in range(3)])
        assert np.allclose(_shifted(c, s), composed, rtol=1e-12, atol=1e-12)


def test_rest_instants_are_the_brute_force_ones(refined):
    flight = flight_of(refined)
    spans = [
        [(s, e) for kind, _v, s, e, _b in nodes if kind == "hold"] + [(flight.arrival(r), math.inf)]
        for r, nodes in enumerate(flight.nodes)
    ]
    candidates = sorted({s for sp in spans for s, _ in sp} | {e for sp in spans for _, e in sp if math.isfinite(e)})
    brute = [t for t in candidates if all(any(s - 1e-9 <= t <= e + 1e-9 for s, e in sp) for sp in spans)]
    assert _rest_instants(flight) == brute


pieces_strategy = st.lists(
    st.tuples(
        st.floats(0.2, 2.0),
        st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6),
    ),
    min_size=1,
    max_size=3,
)


@settings(max_examples=30, deadline=None)
@given(a=pieces_strategy, b=pieces_strategy, required=st.floats(0.2, 1.5))
def test_closest_windows_never_passes_a_pair_that_comes_closer(a, b, required):
    def pieces(spec, offset):
        out = []
        for d, (c1, c2, c3, x, y, z) in spec:
            coeffs = np.zeros((3, 8))
            coeffs[:, 0] = [x + offset, y, z]
            coeffs[:, 1] = [c1, c2, c3]
            coeffs[:, 3] = [c2 * 0.3, c3 * 0.3, c1 * 0.3]
            out.append((d, coeffs))
        return out

    radii = np.array([0.15, 0.15, 0.3])
    first, second = pieces(a, 0.0), pieces(b, 0.4)
    duration = max(sum(d for d, _ in first), sum(d for d, _ in second))
    upload = Upload(0.0, duration, [first, second], True)
    t = np.linspace(0, duration, 4001)
    sampled = np.linalg.norm((evaluate(first, t) - evaluate(second, t)) / radii, axis=1).min()
    if closest_windows(upload, radii, required) is None:
        assert sampled >= required - 1e-6
    if sampled < required - 1e-3:
        assert closest_windows(upload, radii, required) is not None
