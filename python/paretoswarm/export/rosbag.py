"""A rosbag2 of a plan's flight, for replay in RViz or Foxglove: every robot's pose
(geometry_msgs/msg/PoseStamped on ``/<name>/pose``) at ``rate`` Hz, sampled from the very
pieces the Crazyflie exports upload (`flight.make_flight`, at the same height), the uploads
back to back; and its plan waypoints (on ``/<name>/goal``) at the step times.
Written with the ``rosbags`` library (metadata version 8) (the optional extra ``paretoswarm[ros]``), no ROS
installation needed.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import InvalidInputError
from ..execution.trajectory import Limits
from ..output import atomic_folder
from ..plan import Plan

TYPESTORE = "ROS2_HUMBLE"
#: metadata version 8: read by ROS 2 Humble and Jazzy (Humble cannot read version 9, whose
#: ``offered_qos_profiles`` is a list where Humble expects a string)
BAG_VERSION = 8


def write_rosbag(
    plan: Plan,
    out: Path,
    limits: Limits | None = None,
    rate: float = 20.0,
    frame: str = "world",
    height: float | None = None,
):
    """``out/rosbag/`` (a rosbag2 directory, sqlite3 storage); a 2D plan's poses at
    ``height`` metres (default 1.0 m), as the Crazyflie exports fly it."""
    from .flight import make_flight

    try:
        from rosbags.rosbag2 import Writer
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        raise InvalidInputError("rosbags is not installed: pip install 'paretoswarm[ros]'") from None
    store = get_typestore(getattr(Stores, TYPESTORE))
    types = store.types
    pose_type = types["geometry_msgs/msg/PoseStamped"]

    def message(t: float, position) -> bytes:
        sec = int(t)
        header = types["std_msgs/msg/Header"](
            stamp=types["builtin_interfaces/msg/Time"](sec=sec, nanosec=int(round((t - sec) * 1e9))), frame_id=frame
        )
        pose = types["geometry_msgs/msg/Pose"](
            position=types["geometry_msgs/msg/Point"](x=float(position[0]), y=float(position[1]), z=float(position[2])),
            orientation=types["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
        )
        return store.serialize_cdr(pose_type(header=header, pose=pose), pose_type.__msgtype__)

    flight = make_flight(plan, limits, height)
    traj = flight.traj
    bag = out / "rosbag"
    times = np.arange(0.0, flight.duration + 1e-9, 1.0 / rate)
    positions = flight.positions(times)
    with atomic_folder(bag, create=False) as work, Writer(work, version=BAG_VERSION) as writer:
        for r, name in enumerate(traj.names):
            poses = writer.add_connection(f"/{name}/pose", pose_type.__msgtype__, typestore=store)
            goals = writer.add_connection(f"/{name}/goal", pose_type.__msgtype__, typestore=store)
            for t, p in zip(times, positions[r], strict=True):
                writer.write(poses, int(round(t * 1e9)), message(t, p))
            for t, p in zip(traj.times, traj.waypoints[r], strict=True):
                writer.write(goals, int(round(t * 1e9)), message(t, p))
    return [bag]
