"""Crazyswarm2 files for a plan (issue #4): per-robot trajectory CSVs in the
uav_trajectories format, a ``crazyflies.yaml`` and a ``fly.py`` for crazyflie_py.

A CSV row is one piece: its duration, then 8 coefficients (lowest degree first, in the
piece's own time) for each of x, y, z and yaw — the degree-7 pieces of
`paretoswarm.trajectory`, yaw kept at 0. Every robot's trajectory starts at its start cell
at t = 0, so ``fly.py`` takes off to the start height, goes to the start, uploads the
trajectory and starts all of them with one broadcast (``allcfs.startTrajectory``), the
synchronized start the plan needs.

The Crazyflie keeps trajectories in 4 KB of memory, about 31 pieces of this kind; the
exporter says so when a robot needs more (fly it in parts, or with fewer waits).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from ..output import atomic_path, atomic_write, file_names, inside
from ..plan import Plan
from ..trajectory import Limits, Trajectories, time_parametrize

CSV_HEADER = ",".join(["Duration"] + [f"{axis}^{k}" for axis in ("x", "y", "z", "yaw") for k in range(8)])
FIRMWARE_PIECES = 31


def trajectory_rows(traj: Trajectories, name: str) -> np.ndarray:
    """One row per piece: duration, then 32 coefficients (x, y, z, yaw)."""
    rows = []
    for duration, coeffs in traj.pieces(name):
        rows.append(np.concatenate([[duration], coeffs.reshape(-1), np.zeros(8)]))
    return np.array(rows)


def write_crazyswarm2(plan: Plan, out: Path, limits: Limits | None = None) -> list[Path]:
    """``trajectories/<robot>.csv``, ``crazyflies.yaml`` and ``fly.py`` under ``out``."""
    traj = time_parametrize(plan, limits)
    folder = out / "trajectories"
    folder.mkdir(exist_ok=True)
    files = file_names(traj.names, ".csv")  # a robot name is never a path as it is
    written = []
    for name in traj.names:
        path = inside(folder, files[name])
        with atomic_path(path) as tmp:
            np.savetxt(tmp, trajectory_rows(traj, name), delimiter=",", header=CSV_HEADER, comments="", fmt="%.10g")
        written.append(path)
    config = atomic_write(out / "crazyflies.yaml", yaml.safe_dump(crazyflies_config(traj), sort_keys=False))
    script = atomic_write(out / "fly.py", FLY_PY.format(duration=traj.duration, files=files))
    return [*written, config, script]


def too_long(plan: Plan, limits: Limits | None = None) -> list[str]:
    """Robots whose trajectory has more pieces than the firmware's memory holds."""
    traj = time_parametrize(plan, limits)
    return [name for name in traj.names if len(traj.pieces(name)) > FIRMWARE_PIECES]


def crazyflies_config(traj: Trajectories) -> dict:
    """A Crazyswarm2 ``crazyflies.yaml``: each robot on the floor below its start."""
    robots = {}
    for k, name in enumerate(traj.names):
        x, y, _ = (float(v) for v in traj.waypoints[k, 0])
        robots[name] = {
            "enabled": True,
            "uri": f"radio://0/80/2M/E7E7E7E7{k + 1:02X}",
            "initial_position": [round(x, 4), round(y, 4), 0.0],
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

Each drone takes off to the height of its start, goes to its start, and all start their
uploaded trajectories together with one broadcast; then they land where they are.
"""

from pathlib import Path

import numpy as np
from crazyflie_py import Crazyswarm
from crazyflie_py.uav_trajectory import Trajectory

DURATION = {duration!r}  # seconds, the plan's makespan in time
HERE = Path(__file__).parent
FILES = {files!r}  # robot name -> its trajectory file in trajectories/


def main():
    swarm = Crazyswarm()
    time_helper = swarm.timeHelper
    allcfs = swarm.allcfs
    starts = {{}}
    for name, cf in allcfs.crazyfliesByName.items():
        traj = Trajectory()
        traj.loadcsv(HERE / "trajectories" / FILES[name])
        cf.uploadTrajectory(0, 0, traj)
        starts[name] = traj.eval(0.0).pos
    for name, cf in allcfs.crazyfliesByName.items():
        cf.takeoff(targetHeight=float(starts[name][2]), duration=3.0)
    time_helper.sleep(3.5)
    for name, cf in allcfs.crazyfliesByName.items():
        cf.goTo(np.array(starts[name]), 0.0, 3.0)
    time_helper.sleep(3.5)
    allcfs.startTrajectory(0, timescale=1.0)
    time_helper.sleep(DURATION + 1.0)
    allcfs.land(targetHeight=0.04, duration=3.0)
    time_helper.sleep(3.5)


if __name__ == "__main__":
    main()
'''
