"""A cflib script for a plan: fly the fleet with the Crazyflie's high-level commander,
without ROS.

``out/trajectories/<robot>_<segment>.csv`` and ``flight.json`` are the Crazyswarm2 export's
(`crazyswarm2`); ``out/fly_cflib.py`` writes the first upload into each drone's trajectory
memory as cflib ``Poly4D`` pieces (``write_data_sync``; at most 15, half of what the 4 KB
memory holds), takes the drones off one at a time, then flies the uploads back to back, each
written into the other half while the one before flies (`flight.UPLOAD_RUNNER`) — or, with
``--adg``, flies the dependency graph with ``go_to`` — and lands them one at a time. cflib
is the optional extra ``paretoswarm[crazyflie]``; `poly4d_pieces` builds the memory content
with cflib's own classes (the tests use it).
"""

from __future__ import annotations

from pathlib import Path

from ..errors import InvalidInputError
from ..execution.safety import Envelope
from ..execution.trajectory import Limits
from ..output import atomic_folder, atomic_write, relocate
from ..plan import Plan
from .crazyswarm2 import write_crazyswarm2
from .flight import ADG_RUNNER, UPLOAD_RUNNER, make_flight


def poly4d_pieces(pieces) -> list:
    """(duration, coefficients (3, 8)) pieces as cflib ``Poly4D`` pieces (yaw 0)."""
    try:
        from cflib.crazyflie.mem.trajectory_memory import Poly4D
    except ImportError:
        raise InvalidInputError("cflib is not installed: pip install 'paretoswarm[crazyflie]'") from None
    out = []
    for duration, coeffs in pieces:
        x, y, z = (Poly4D.Poly([float(v) for v in c]) for c in coeffs)
        out.append(Poly4D(float(duration), x, y, z, Poly4D.Poly([0.0] * 8)))
    return out


def write_cflib(
    plan: Plan,
    out: Path,
    limits: Limits | None = None,
    height: float | None = None,
    envelope: Envelope | None = None,
    flight=None,
) -> list[Path]:
    """Trajectory CSVs, ``flight.json`` and ``fly_cflib.py`` under ``out``."""
    flight = flight or make_flight(plan, limits, height, envelope)
    with atomic_folder(out) as work:
        made = write_crazyswarm2(plan, work, flight=flight)
        written = [p for p in made if p.name not in ("fly.py", "crazyflies.yaml")]
        uris = {name: f"radio://0/80/2M/E7E7E7E7{k + 1:02X}" for k, name in enumerate(flight.names)}
        script = work / "fly_cflib.py"
        text = FLY_CFLIB.replace("URIS = {}", f"URIS = {uris!r}").replace("# ADG_RUNNER", ADG_RUNNER)
        atomic_write(script, text.replace("# UPLOAD_RUNNER", UPLOAD_RUNNER))
    return relocate([*written, script], work, out)


FLY_CFLIB = '''#!/usr/bin/env python3
"""Fly a paretoswarm plan with cflib's high-level commander (written by
`paretoswarm export cflib`). Set each drone's radio URI below.

    python fly_cflib.py          the synchronized trajectories, segment by segment
    python fly_cflib.py --adg    the action dependency graph with go_to
"""

import json
import sys
import time
from pathlib import Path

import cflib.crtp
import numpy as np
from cflib.crazyflie.mem import MemoryElement
from cflib.crazyflie.mem.trajectory_memory import Poly4D
from cflib.crazyflie.swarm import CachedCfFactory, Swarm

URIS = {}
HERE = Path(__file__).parent
FLIGHT = json.loads((HERE / "flight.json").read_text())
NAME_OF = {uri: name for name, uri in URIS.items()}
SPEED = 0.5  # m/s for take-off, landing and the legs between
MEMORY_PIECES = 31  # 4096 bytes of trajectory memory, 132 bytes a piece
PIECE_BYTES = 132


def leg_time(a, b):
    return max(1.0, float(np.linalg.norm(np.subtract(b, a))) / SPEED)


def pieces(name, k):
    rows = np.loadtxt(HERE / "trajectories" / f"{FLIGHT['files'][name]}_{k}.csv", delimiter=",", skiprows=1, ndmin=2)
    return [Poly4D(float(r[0]), *(Poly4D.Poly(list(map(float, r[1 + 8 * i : 9 + 8 * i]))) for i in range(4)))
            for r in rows]

# ADG_RUNNER
# UPLOAD_RUNNER

def upload_to(swarm, k, trajectory_id, first_piece):
    def upload(scf):
        trajectory = pieces(NAME_OF[scf.cf.link_uri], k)
        if first_piece + len(trajectory) > MEMORY_PIECES:
            raise RuntimeError(f"{scf.cf.link_uri}: {len(trajectory)} pieces do not fit the memory")
        memory = scf.cf.mem.get_mems(MemoryElement.TYPE_TRAJ)[0]
        memory.trajectory = trajectory
        if not memory.write_data_sync(start_addr=first_piece * PIECE_BYTES):
            raise RuntimeError(f"{scf.cf.link_uri}: the trajectory upload failed")
        # the firmware's offset is in bytes (crazyflie_cpp multiplies the piece offset too)
        scf.cf.high_level_commander.define_trajectory(trajectory_id, first_piece * PIECE_BYTES, len(trajectory))

    swarm.parallel_safe(upload)


def main():
    cflib.crtp.init_drivers()
    with Swarm(URIS.values(), factory=CachedCfFactory(rw_cache="./cache")) as swarm:
        cfs = {NAME_OF[uri]: scf.cf for uri, scf in swarm._cfs.items()}
        adg = "--adg" in sys.argv
        if not adg:
            upload_to(swarm, 0, *FLIGHT["slots"][0])
        for name in FLIGHT["names"]:  # one at a time: up, then along free cells to the start
            path, hlc = FLIGHT["up"][name], cfs[name].high_level_commander
            hlc.takeoff(path[1][2], leg_time(path[0], path[1]))
            time.sleep(leg_time(path[0], path[1]) + 0.5)
            for a, b in zip(path[1:], path[2:]):
                hlc.go_to(*b, 0.0, leg_time(a, b))
                time.sleep(leg_time(a, b) + 0.5)
        if adg:
            run_adg(FLIGHT, lambda n, p, d: cfs[n].high_level_commander.go_to(*p, 0.0, d), time.time, time.sleep)
        else:
            late = run_uploads(
                FLIGHT,
                lambda k, i, first: upload_to(swarm, k, i, first),
                lambda i: swarm.parallel_safe(lambda scf: scf.cf.high_level_commander.start_trajectory(i, 1.0, False)),
                time.time,
                time.sleep,
            )
            if any(x > 0.05 for x in late):
                print(f"uploads started up to {max(late):.2f} s late: the fleet waited for them")
            time.sleep(0.5)  # the fleet holds the last setpoint, at its goals
        for name in FLIGHT["names"]:  # one at a time: along free cells to the spot, then down
            path, hlc = FLIGHT["down"][name], cfs[name].high_level_commander
            for a, b in zip(path[:-2], path[1:-1]):
                hlc.go_to(*b, 0.0, leg_time(a, b))
                time.sleep(leg_time(a, b) + 0.5)
            hlc.land(0.04, leg_time(path[-2], path[-1]))
            time.sleep(leg_time(path[-2], path[-1]) + 0.5)
            hlc.stop()


if __name__ == "__main__":
    main()
'''
