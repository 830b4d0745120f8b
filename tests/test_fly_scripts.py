"""The flight scripts the exports write (`fly.py` for Crazyswarm2, `fly_cflib.py` for cflib)
run against fakes of their libraries that keep each Crazyflie's trajectory memory and
high-level commander as the firmware does (crazyflie-firmware
``crtp_commander_high_level.c``): 31 pieces of memory, a trajectory defined by where its
pieces start and how many there are, started in absolute or relative coordinates, replaced
by the next start. The clock moves only when a script sleeps, so the commanded flight can be
rebuilt exactly and compared with the exported one."""

from __future__ import annotations

import dataclasses
import json
import runpy
import sys
import types

import numpy as np
import pytest
from paretoswarm.export import export_plan
from paretoswarm.export.flight import UPLOAD_RUNNER, make_flight
from paretoswarm.export.pieces import SLOTS, evaluate
from paretoswarm.fleet import MEMORY_PIECES, PIECE_BYTES, UPLOAD_PIECES
from paretoswarm.plan import Plan


@pytest.fixture(scope="module")
def refined() -> Plan:
    from conftest import FIXTURES

    return Plan.load(FIXTURES / "oval20-6-cell-refined.plan.json")


class Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def time(self) -> float:
        return self.t

    def sleep(self, seconds: float) -> None:
        assert seconds >= 0
        self.t += seconds


class Firmware:
    """One Crazyflie's trajectory memory and the trajectory it flies."""

    def __init__(self, clock: Clock) -> None:
        self.clock = clock
        self.memory: list = [None] * MEMORY_PIECES
        self.defined: dict[int, tuple[int, int]] = {}
        self.flying: tuple[int, int] | None = None  # (first piece, pieces) of the running trajectory
        self.flying_until = -1.0
        self.starts: list[tuple[float, list]] = []  # (time, pieces) of every start

    def write(self, first: int, pieces: list) -> None:
        assert first + len(pieces) <= MEMORY_PIECES, "the upload overflows the trajectory memory"
        if self.flying is not None and self.clock.t < self.flying_until:
            lo, n = self.flying
            assert first + len(pieces) <= lo or first >= lo + n, "an upload overwrites the trajectory in flight"
        self.memory[first : first + len(pieces)] = pieces

    def define(self, trajectory_id: int, first: int, n: int) -> None:
        assert all(p is not None for p in self.memory[first : first + n])
        self.defined[trajectory_id] = (first, n)

    def start(self, trajectory_id: int, relative: bool) -> None:
        assert not relative, "a relative start shifts the upload by the drone's tracking error"
        first, n = self.defined[trajectory_id]
        pieces = list(self.memory[first : first + n])
        self.flying, self.flying_until = (first, n), self.clock.t + sum(d for d, _ in pieces)
        self.starts.append((self.clock.t, pieces))


def csv_pieces(path) -> list:
    rows = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return [(float(r[0]), r[1:25].reshape(3, 8)) for r in rows]


def fake_crazyswarm(clock: Clock, names: list[str]) -> dict[str, types.ModuleType]:
    firmware = {n: Firmware(clock) for n in names}

    class Trajectory:
        def loadcsv(self, path) -> None:
            self.pieces = csv_pieces(path)

    class Cf:
        def __init__(self, name: str) -> None:
            self.fw = firmware[name]

        def takeoff(self, targetHeight, duration):  # noqa: N803 (crazyflie_py's names)
            pass

        def land(self, targetHeight, duration):  # noqa: N803
            pass

        def goTo(self, goal, yaw, duration):  # noqa: N802
            pass

        def uploadTrajectory(self, trajectoryId, pieceOffset, trajectory):  # noqa: N802, N803
            self.fw.write(pieceOffset, trajectory.pieces)
            self.fw.define(trajectoryId, pieceOffset, len(trajectory.pieces))

    class AllCfs:
        crazyfliesByName = {n: Cf(n) for n in names}  # noqa: N815

        def startTrajectory(self, trajectoryId, timescale=1.0, reverse=False, relative=True, groupMask=0):  # noqa: N802, N803
            assert timescale == 1.0 and not reverse
            for fw in firmware.values():
                fw.start(trajectoryId, relative)

    class Crazyswarm:
        def __init__(self) -> None:
            self.timeHelper = types.SimpleNamespace(time=clock.time, sleep=clock.sleep)  # noqa: N815
            self.allcfs = AllCfs()

    root = types.ModuleType("crazyflie_py")
    root.Crazyswarm = Crazyswarm
    trajectory = types.ModuleType("crazyflie_py.uav_trajectory")
    trajectory.Trajectory = Trajectory
    root.firmware = firmware
    return {"crazyflie_py": root, "crazyflie_py.uav_trajectory": trajectory}


def fake_cflib(clock: Clock, uris: dict[str, str], monkeypatch) -> dict[str, Firmware]:
    """cflib's modules as fly_cflib.py uses them; the real Poly4D (cflib is installed)."""
    pytest.importorskip("cflib", reason="cflib (the crazyflie extra) is not installed")
    from cflib.crazyflie.mem.trajectory_memory import Poly4D

    firmware = {uri: Firmware(clock) for uri in uris.values()}

    class Memory:
        def __init__(self, fw: Firmware) -> None:
            self.fw, self.trajectory = fw, []

        def write_data_sync(self, start_addr=0):
            assert start_addr % PIECE_BYTES == 0
            pieces = [(p.duration, np.array([p.x.values, p.y.values, p.z.values])) for p in self.trajectory]
            self.fw.write(start_addr // PIECE_BYTES, pieces)
            return True

    class Commander:
        def __init__(self, fw: Firmware) -> None:
            self.fw = fw

        def takeoff(self, *args):
            pass

        def land(self, *args):
            pass

        def go_to(self, *args):
            pass

        def stop(self):
            pass

        def define_trajectory(self, trajectory_id, offset, n_pieces):
            assert offset % PIECE_BYTES == 0, "the firmware's offset is in bytes"
            self.fw.define(trajectory_id, offset // PIECE_BYTES, n_pieces)

        def start_trajectory(self, trajectory_id, time_scale=1.0, relative=False):
            assert time_scale == 1.0
            self.fw.start(trajectory_id, relative)

    class Scf:
        def __init__(self, uri: str) -> None:
            fw = firmware[uri]
            memory = Memory(fw)
            self.cf = types.SimpleNamespace(
                link_uri=uri,
                high_level_commander=Commander(fw),
                mem=types.SimpleNamespace(get_mems=lambda kind: [memory]),
            )

    class Swarm:
        def __init__(self, uris, factory=None) -> None:
            self._cfs = {uri: Scf(uri) for uri in uris}

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

        def parallel_safe(self, f):
            for scf in self._cfs.values():
                f(scf)

    modules = {
        "cflib": types.ModuleType("cflib"),
        "cflib.crtp": types.SimpleNamespace(init_drivers=lambda: None),
        "cflib.crazyflie.mem": types.SimpleNamespace(MemoryElement=types.SimpleNamespace(TYPE_TRAJ=1)),
        "cflib.crazyflie.mem.trajectory_memory": types.SimpleNamespace(Poly4D=Poly4D),
        "cflib.crazyflie.swarm": types.SimpleNamespace(Swarm=Swarm, CachedCfFactory=lambda **kw: None),
    }
    modules["cflib"].crtp = modules["cflib.crtp"]
    for name, module in modules.items():
        monkeypatch.setitem(sys.modules, name, module)
    monkeypatch.setattr("time.time", clock.time)
    monkeypatch.setattr("time.sleep", clock.sleep)
    return firmware


def fly_with_crazyswarm(script, names: list[str], monkeypatch) -> dict[str, Firmware]:
    """Runs ``script`` (an exported fly.py) against the fake crazyflie_py; its firmware."""
    modules = fake_crazyswarm(Clock(), names)
    for name, module in modules.items():
        monkeypatch.setitem(sys.modules, name, module)
    monkeypatch.setattr(sys, "argv", ["fly.py"])
    runpy.run_path(str(script), run_name="__main__")
    return modules["crazyflie_py"].firmware


def assert_flown_as_exported(flight, firmware: dict[str, Firmware]) -> None:
    """Every drone flies every upload, started the moment the one before ends, from the
    pieces the export wrote (float32 for cflib: 1e-4 m)."""
    for r, fw in enumerate(firmware.values()):
        assert len(fw.starts) == len(flight.uploads)
        t0 = fw.starts[0][0]
        for (at, pieces), upload in zip(fw.starts, flight.uploads, strict=True):
            assert at - t0 == pytest.approx(upload.start, abs=1e-9), "an upload did not start when the last ended"
            ts = np.linspace(0.0, upload.end - upload.start, 50)
            assert np.allclose(evaluate(pieces, ts), evaluate(upload.pieces[r], ts), atol=1e-4)


def test_fly_py_flies_the_uploads_back_to_back_from_both_halves_of_the_memory(tmp_path, refined, monkeypatch):
    flight = make_flight(refined)
    assert len(flight.uploads) > 2 and not all(u.at_rest for u in flight.uploads), "cuts mid-flight to fly on"
    assert all(2 <= len(p) <= UPLOAD_PIECES for u in flight.uploads for p in u.pieces)
    export_plan("crazyswarm2", refined, tmp_path)
    assert json.loads((tmp_path / "flight.json").read_text())["slots"] == [list(s) for s in SLOTS]
    assert_flown_as_exported(flight, fly_with_crazyswarm(tmp_path / "fly.py", flight.names, monkeypatch))


def test_fly_cflib_writes_each_upload_at_its_half_and_defines_it_in_bytes(tmp_path, refined, monkeypatch):
    flight = make_flight(refined)
    export_plan("cflib", refined, tmp_path)
    script = (tmp_path / "fly_cflib.py").read_text()
    uris = {name: f"radio://0/80/2M/E7E7E7E7{k + 1:02X}" for k, name in enumerate(flight.names)}
    assert repr(uris) in script  # the URIs the export wrote
    clock = Clock()
    firmware = fake_cflib(clock, uris, monkeypatch)
    monkeypatch.setattr(sys, "argv", ["fly_cflib.py"])
    runpy.run_path(str(tmp_path / "fly_cflib.py"), run_name="__main__")
    assert_flown_as_exported(flight, {n: firmware[uris[n]] for n in flight.names})


def test_an_upload_written_late_starts_late_and_the_rest_keep_their_durations():
    namespace: dict = {}
    exec(compile(UPLOAD_RUNNER, "upload_runner", "exec"), namespace)  # the code both scripts carry
    clock = Clock()
    durations = [4.0, 1.0, 3.0, 0.5]
    flight = {"slots": [list(s) for s in SLOTS], "segments": [{"duration": d} for d in durations]}
    writing, starts = 2.0, []  # seconds an upload takes to write

    def upload(k, trajectory_id, first):
        assert (trajectory_id, first) == SLOTS[k % 2]
        clock.sleep(writing)

    late = namespace["run_uploads"](flight, upload, lambda i: starts.append((clock.t, i)), clock.time, clock.sleep)
    # upload 1 is written during upload 0's 4 s; upload 2 takes 2 s of upload 1's 1 s, ...
    assert late == pytest.approx([0.0, 1.0, 0.0])
    assert [i for _, i in starts] == [0, 1, 0, 1]
    assert [t for t, _ in starts] == pytest.approx([0.0, 4.0, 6.0, 9.0])
    assert clock.t == pytest.approx(9.5)


def test_a_plan_without_a_flight_flies_its_step_segments_the_same_way(tmp_path, refined, monkeypatch):
    plain = dataclasses.replace(refined, flight=None)
    flight = make_flight(plain)
    export_plan("crazyswarm2", plain, tmp_path)
    assert_flown_as_exported(flight, fly_with_crazyswarm(tmp_path / "fly.py", flight.names, monkeypatch))
