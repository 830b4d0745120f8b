"""A cflib script for a plan (issue #4): fly the fleet with the Crazyflie's high-level
commander, without ROS.

``out/trajectories/<robot>.csv`` are the Crazyswarm2 CSVs (same pieces); ``out/fly_cflib.py``
reads them, writes each drone's trajectory memory as cflib ``Poly4D`` pieces
(``write_data_sync``), defines trajectory 0 (``define_trajectory``), takes every drone to
its start, starts all trajectories at once and lands. cflib is the optional extra
``paretoswarm[crazyflie]``; `poly4d_pieces` builds the memory content with cflib's own
classes (the tests use it).
"""

from __future__ import annotations

from pathlib import Path

from ..errors import InvalidInputError
from ..output import atomic_write, file_names
from ..plan import Plan
from ..trajectory import Limits, Trajectories, time_parametrize
from .crazyswarm2 import write_crazyswarm2


def poly4d_pieces(traj: Trajectories, name: str) -> list:
    """Robot ``name``'s trajectory as cflib ``Poly4D`` pieces (yaw 0)."""
    try:
        from cflib.crazyflie.mem.trajectory_memory import Poly4D
    except ImportError:
        raise InvalidInputError("cflib is not installed: pip install 'paretoswarm[crazyflie]'") from None
    pieces = []
    for duration, coeffs in traj.pieces(name):
        x, y, z = (Poly4D.Poly([float(v) for v in c]) for c in coeffs)
        pieces.append(Poly4D(float(duration), x, y, z, Poly4D.Poly([0.0] * 8)))
    return pieces


def write_cflib(plan: Plan, out: Path, limits: Limits | None = None) -> list[Path]:
    """``trajectories/<robot>.csv`` and ``fly_cflib.py`` under ``out``."""
    traj = time_parametrize(plan, limits)
    written = [p for p in write_crazyswarm2(plan, out, limits) if p.parent.name == "trajectories"]
    uris = {name: f"radio://0/80/2M/E7E7E7E7{k + 1:02X}" for k, name in enumerate(traj.names)}
    files = file_names(traj.names, ".csv")  # the names write_crazyswarm2 gave the files
    script = atomic_write(out / "fly_cflib.py", FLY_CFLIB.format(uris=uris, duration=traj.duration, files=files))
    return [*written, script]


FLY_CFLIB = '''#!/usr/bin/env python3
"""Fly a paretoswarm plan with cflib's high-level commander (written by
`paretoswarm export cflib`). Set each drone's radio URI below."""

import time
from pathlib import Path

import cflib.crtp
import numpy as np
from cflib.crazyflie.mem import MemoryElement
from cflib.crazyflie.mem.trajectory_memory import Poly4D
from cflib.crazyflie.swarm import CachedCfFactory, Swarm

URIS = {uris!r}
DURATION = {duration!r}  # seconds
HERE = Path(__file__).parent
FILES = {files!r}  # robot name -> its trajectory file in trajectories/
NAME_OF = {{uri: name for name, uri in URIS.items()}}


def pieces(name):
    rows = np.loadtxt(HERE / "trajectories" / FILES[name], delimiter=",", skiprows=1, ndmin=2)
    return [Poly4D(float(r[0]), *(Poly4D.Poly(list(map(float, r[1 + 8 * k : 9 + 8 * k]))) for k in range(4)))
            for r in rows]


def upload(scf):
    trajectory = pieces(NAME_OF[scf.cf.link_uri])
    memory = scf.cf.mem.get_mems(MemoryElement.TYPE_TRAJ)[0]
    memory.trajectory = trajectory
    if not memory.write_data_sync():
        raise RuntimeError(f"{{scf.cf.link_uri}}: the trajectory did not fit or failed to upload")
    scf.cf.high_level_commander.define_trajectory(0, 0, len(trajectory))


def go_to_start(scf):
    first = pieces(NAME_OF[scf.cf.link_uri])[0]
    x, y, z = first.x.values[0], first.y.values[0], first.z.values[0]
    commander = scf.cf.high_level_commander
    commander.takeoff(z, 3.0)
    time.sleep(3.5)
    commander.go_to(x, y, z, 0.0, 3.0)
    time.sleep(3.5)


def start(scf):
    scf.cf.high_level_commander.start_trajectory(0, 1.0, relative_position=False)


def land(scf):
    scf.cf.high_level_commander.land(0.04, 3.0)
    time.sleep(3.5)
    scf.cf.high_level_commander.stop()


def main():
    cflib.crtp.init_drivers()
    with Swarm(URIS.values(), factory=CachedCfFactory(rw_cache="./cache")) as swarm:
        swarm.parallel_safe(upload)
        swarm.parallel_safe(go_to_start)
        swarm.parallel_safe(start)  # as close to simultaneous as cflib's threads allow
        time.sleep(DURATION + 1.0)
        swarm.parallel_safe(land)


if __name__ == "__main__":
    main()
'''
