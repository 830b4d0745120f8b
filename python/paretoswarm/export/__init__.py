"""Exports of a plan for the tools around it (issue #4). Each exporter reads only the plan
(and, where it needs one, the map) and writes files into a directory; `EXPORTERS` maps the
CLI's format names to them."""

from __future__ import annotations

from .adg import write_adg
from .cflib_script import write_cflib
from .crazyswarm2 import write_crazyswarm2
from .gazebo import write_gazebo
from .mapf import write_lacam, write_libmrp
from .rosbag import write_rosbag

EXPORTERS = {
    "adg": write_adg,
    "cflib": write_cflib,
    "crazyswarm2": write_crazyswarm2,
    "gazebo": write_gazebo,
    "lacam": write_lacam,
    "libmrp": write_libmrp,
    "rosbag": write_rosbag,
}

__all__ = [
    "EXPORTERS",
    "write_adg",
    "write_cflib",
    "write_crazyswarm2",
    "write_gazebo",
    "write_lacam",
    "write_libmrp",
    "write_rosbag",
]
