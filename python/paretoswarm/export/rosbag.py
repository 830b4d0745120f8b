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
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        raise InvalidInputError("rosbags is not installed: pip install 'paretoswarm[ros]'") from None
    store = get_typestore(getattr(Stores, TYPESTORE))
    msgtype = store.types["geometry_msgs/msg/PoseStamped"].__msgtype__
    flight = make_flight(plan, limits, height)
    bag = out / "rosbag"
    times = np.arange(0.0, flight.duration + 1e-9, 1.0 / rate)
    positions = flight.positions(times)
    with atomic_folder(bag, create=False) as work, bulk_writer()(work, version=BAG_VERSION) as writer:
        poses = [writer.add_connection(f"/{name}/pose", msgtype, typestore=store) for name in flight.names]
        goals = [writer.add_connection(f"/{name}/goal", msgtype, typestore=store) for name in flight.names]
        for first in range(0, len(times), CHUNK):
            last = first + CHUNK
            until = times[last] if last < len(times) else np.inf
            batch = [(poses[r], times[first:last], positions[r, first:last]) for r in range(len(flight.names))]
            for r, (stamps, points) in enumerate(flight.goals):
                inside = (stamps >= times[first]) & (stamps < until) if first else stamps < until
                batch.append((goals[r], stamps[inside], points[inside]))
            writer.write_many([(c, _nanoseconds(t), pose_messages(store, frame, t, p)) for c, t, p in batch if len(t)])
    return [bag]


#: pose samples written at a time: every topic's messages of a chunk go in stamp order
CHUNK = 500


def bulk_writer():
    """rosbags' `Writer` with ``write_many``: the messages of many connections (each
    connection, its stamps in ns, its serialized messages), each connection checked once as
    the library's `write` checks it, counted as it counts them, and inserted into its sqlite3
    storage in stamp order (ties in the batch's order; the timestamp index then grows at its
    end) with one ``executemany``. The library's `write` checks the connection against every
    connection of the bag (400 topics for 200 drones) and inserts one row per call: most of a
    big bag's time. The same rows, the same metadata (counts, first and last stamp); without
    the sqlite3 storage (or with compression) the library's own `write`, message by message."""
    from rosbags.rosbag2 import Writer, WriterError
    from rosbags.rosbag2.enums import CompressionMode
    from rosbags.rosbag2.storage_sqlite3 import Sqlite3Writer

    class BulkWriter(Writer):
        def write_many(self, batch: list[tuple]) -> None:
            cursor = getattr(self.storage, "cursor", None)
            fast = isinstance(self.storage, Sqlite3Writer) and cursor is not None
            if not fast or self.compression_mode != CompressionMode.NONE:
                for connection, stamps, messages in batch:
                    for stamp, raw in zip(stamps, messages, strict=True):
                        self.write(connection, stamp, raw)
                return
            ids, stamps, messages = [], [], []
            for connection, times, raws in batch:
                if connection not in self.connections:
                    raise WriterError(f"Tried to write to unknown connection {connection!r}.")
                if len(times) != len(raws):
                    raise WriterError(f"{connection.topic}: {len(times)} stamps for {len(raws)} messages")
                self.counts[connection.id] += len(raws)
                self.min_timestamp = min(self.min_timestamp, min(times))
                self.max_timestamp = max(self.max_timestamp, max(times))
                ids.extend([connection.id] * len(raws))
                stamps.extend(times)
                messages.extend(raws)
            order = np.argsort(np.array(stamps, dtype=np.int64), kind="stable").tolist()
            cursor.executemany(
                "INSERT INTO messages (topic_id, timestamp, data) VALUES(?, ?, ?)",
                [(ids[k], stamps[k], messages[k]) for k in order],
            )

    return BulkWriter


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
