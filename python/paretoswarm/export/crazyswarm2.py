"""Crazyswarm2 files for a plan: per-drone trajectory CSVs (uav_trajectories format, one
file per upload segment), ``flight.json`` (`flight`), a ``crazyflies.yaml`` whose initial
positions are the drones' distinct take-off spots, and ``fly.py`` for crazyflie_py.

``fly.py`` writes the first upload, takes the drones off one at a time along their checked
legs, then flies the synchronized trajectories back to back — uploads of at most 15 pieces,
half of what the firmware's 4 KB trajectory memory holds, each written into the other half
while the one before flies and started with one broadcast when it ends (`flight.UPLOAD_RUNNER`)
— or, with ``--adg``, the action dependency graph with ``goTo``; then lands them one at a time.
"""

from __future__ import annotations

from pathlib import Path

import yaml

from ..execution.safety import Envelope
from ..execution.trajectory import Limits
from ..output import atomic_folder, atomic_write, relocate
from ..plan import Plan
from .flight import ADG_RUNNER, UPLOAD_RUNNER, Flight, make_flight, write_flight

__all__ = ["crazyflies_config", "write_crazyswarm2"]


def write_crazyswarm2(
    plan: Plan,
    out: Path,
    limits: Limits | None = None,
    height: float | None = None,
    envelope: Envelope | None = None,
    flight: Flight | None = None,
) -> list[Path]:
    """Trajectory CSVs, ``flight.json``, ``crazyflies.yaml`` and ``fly.py`` under ``out``."""
    flight = flight or make_flight(plan, limits, height, envelope)
    with atomic_folder(out) as work:
        written = write_flight(flight, work)
        config = work / "crazyflies.yaml"
        atomic_write(config, yaml.safe_dump(crazyflies_config(flight), sort_keys=False))
        script = work / "fly.py"
        atomic_write(script, FLY_PY.replace("# ADG_RUNNER", ADG_RUNNER).replace("# UPLOAD_RUNNER", UPLOAD_RUNNER))
    return relocate([*written, config, script], work, out)


def crazyflies_config(flight: Flight) -> dict:
    """A Crazyswarm2 ``crazyflies.yaml``: each drone on its own take-off spot."""
    robots = {}
    for k, name in enumerate(flight.names):
        robots[name] = {
            "enabled": True,
            "uri": f"radio://0/80/2M/E7E7E7E7{k + 1:02X}",
            "initial_position": [round(float(v), 4) for v in flight.ground.spots[k]],
            "type": "cf21",
        }
    return {
        "robots": robots,
        "robot_types": {
            "cf21": {
                "motion_capture": {"enabled": True, "marker": "default_single_marker", "dynamics": "default"},
                "big_quad": False,
                "battery": {"voltage_warning": 3.8, "voltage_critical": 3.7},
            }
        },
        "all": {
            "firmware_logging": {"enabled": False},
            "firmware_params": {"commander": {"enHighLevel": 1}, "stabilizer": {"estimator": 2, "controller": 2}},
            "broadcasts": {"num_repeats": 15, "delay_between_repeats_ms": 1},
        },
    }


FLY_PY = '''#!/usr/bin/env python3
"""Fly a paretoswarm plan with Crazyswarm2 (written by `paretoswarm export crazyswarm2`).

    python fly.py          the synchronized trajectories, uploads flown back to back
    python fly.py --adg    the action dependency graph: each drone goTo's its next cells as
                           soon as the drones it depends on have passed

Take-off and landing are one drone at a time along the legs in flight.json (checked when
exported); every drone starts on its own spot (crazyflies.yaml).
"""

import json
import sys
from pathlib import Path

import numpy as np
from crazyflie_py import Crazyswarm
from crazyflie_py.uav_trajectory import Trajectory

HERE = Path(__file__).parent
FLIGHT = json.loads((HERE / "flight.json").read_text())
SPEED = 0.5  # m/s for take-off, landing and the legs between


def leg_time(a, b):
    return max(1.0, float(np.linalg.norm(np.subtract(b, a))) / SPEED)

# ADG_RUNNER
# UPLOAD_RUNNER

def upload_to(cfs, k, trajectory_id, first_piece):
    for name in FLIGHT["names"]:
        traj = Trajectory()
        traj.loadcsv(HERE / "trajectories" / f"{FLIGHT['files'][name]}_{k}.csv")
        cfs[name].uploadTrajectory(trajectory_id, first_piece, traj)


def main():
    swarm = Crazyswarm()
    th = swarm.timeHelper
    cfs = swarm.allcfs.crazyfliesByName
    adg = "--adg" in sys.argv
    if not adg:  # written while the drones take off (Crazyswarm2 uploads asynchronously)
        upload_to(cfs, 0, *FLIGHT["slots"][0])
    for name in FLIGHT["names"]:  # one at a time: up, then along free cells to the start
        path = FLIGHT["up"][name]
        cfs[name].takeoff(targetHeight=path[1][2], duration=leg_time(path[0], path[1]))
        th.sleep(leg_time(path[0], path[1]) + 0.5)
        for a, b in zip(path[1:], path[2:]):
            cfs[name].goTo(np.array(b), 0.0, leg_time(a, b))
            th.sleep(leg_time(a, b) + 0.5)
    if adg:
        run_adg(FLIGHT, lambda n, p, d: cfs[n].goTo(np.array(p), 0.0, d), th.time, th.sleep)
    else:
        late = run_uploads(
            FLIGHT,
            lambda k, i, first: upload_to(cfs, k, i, first),
            lambda i: swarm.allcfs.startTrajectory(i, timescale=1.0, relative=False),
            th.time,
            th.sleep,
        )
        if any(x > 0.05 for x in late):
            print(f"uploads started up to {max(late):.2f} s late: the fleet waited for them")
        th.sleep(0.5)  # the fleet holds the last setpoint, at its goals
    for name in FLIGHT["names"]:  # one at a time: along free cells to the spot, then down
        path = FLIGHT["down"][name]
        for a, b in zip(path[:-2], path[1:-1]):
            cfs[name].goTo(np.array(b), 0.0, leg_time(a, b))
            th.sleep(leg_time(a, b) + 0.5)
        cfs[name].land(targetHeight=0.04, duration=leg_time(path[-2], path[-1]))
        th.sleep(leg_time(path[-2], path[-1]) + 0.5)


if __name__ == "__main__":
    main()
'''
