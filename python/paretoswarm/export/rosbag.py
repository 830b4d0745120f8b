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
    msgtype = store.types["geometry_msgs/msg/PoseStamped"].__msgtype__
    flight = make_flight(plan, limits, height)
    traj = flight.traj
    bag = out / "rosbag"
    times = np.arange(0.0, flight.duration + 1e-9, 1.0 / rate)
    positions = flight.positions(times)
    with atomic_folder(bag, create=False) as work, Writer(work, version=BAG_VERSION) as writer:
        for r, name in enumerate(traj.names):
            poses = writer.add_connection(f"/{name}/pose", msgtype, typestore=store)
            goals = writer.add_connection(f"/{name}/goal", msgtype, typestore=store)
            for connection, stamps, points in ((poses, times, positions[r]), (goals, traj.times, traj.waypoints[r])):
                for stamp, raw in zip(_nanoseconds(stamps), pose_messages(store, frame, stamps, points), strict=True):
                    writer.write(connection, stamp, raw)
    return [bag]


#: values no message carries, to find where the serializer puts each field
_MARKS = {"sec": 0x5EC0DE01, "nanosec": 0x0A05EC02, "x": 1234.56789012345, "y": -2345.6789012345, "z": 3456.7890123456}


def _nanoseconds(times: np.ndarray) -> list[int]:
    return [int(v) for v in np.rint(np.asarray(times) * 1e9).astype(np.int64)]


def pose_messages(store, frame: str, times: np.ndarray, positions: np.ndarray) -> list[bytes]:
    """CDR-serialized PoseStamped messages (identity orientation) at ``times`` (s) and
    ``positions`` (n, 3): rosbags serializes one message, with marker values, and the
    markers' bytes show where each field lies; every message is that one with its own
    stamp and position written there (hundreds of thousands of messages per bag)."""
    template = _serialized(store, frame, **_MARKS)
    where = {key: _offset(template, np.array(value, dtype=_FIELD[key]).tobytes(), key) for key, value in _MARKS.items()}
    count = len(times)
    rows = np.tile(np.frombuffer(template, dtype=np.uint8), (count, 1))
    stamps = np.rint(np.asarray(times, dtype=float) * 1e9).astype(np.int64)
    values = {
        "sec": stamps // 1_000_000_000,
        "nanosec": stamps % 1_000_000_000,
        "x": positions[:, 0],
        "y": positions[:, 1],
        "z": positions[:, 2],
    }
    for key, column in values.items():
        raw = np.ascontiguousarray(column, dtype=_FIELD[key]).view(np.uint8).reshape(count, -1)
        rows[:, where[key] : where[key] + raw.shape[1]] = raw
    return [row.tobytes() for row in rows]


_FIELD = {"sec": "<i4", "nanosec": "<u4", "x": "<f8", "y": "<f8", "z": "<f8"}


def _serialized(store, frame: str, sec: int, nanosec: int, x: float, y: float, z: float) -> bytes:
    types = store.types
    header = types["std_msgs/msg/Header"](
        stamp=types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec), frame_id=frame
    )
    pose = types["geometry_msgs/msg/Pose"](
        position=types["geometry_msgs/msg/Point"](x=x, y=y, z=z),
        orientation=types["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
    )
    msgtype = types["geometry_msgs/msg/PoseStamped"]
    return bytes(store.serialize_cdr(msgtype(header=header, pose=pose), msgtype.__msgtype__))


def _offset(template: bytes, mark: bytes, key: str) -> int:
    at = template.find(mark)
    if at < 0 or template.find(mark, at + 1) >= 0:  # cannot happen: the marks are unique
        raise InvalidInputError(f"the rosbags serializer's PoseStamped layout is unexpected (field {key})")
    return at
