"""Map and scenario file formats: the seed's ``.map``, MovingAI 2D ``.map``/``.scen``,
MovingAI 3D ``.3dmap``/``.3dscen`` and the YAML scenario. Every reader raises `FormatError`
naming file and line.

The readers are imported when first used (PEP 562): a command that reads a map or a plan
does not import the scenario reader (pydantic, PyYAML) nor the planning types behind it.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from .._lazy import lazy_attributes
from ..errors import FormatError
from ..limits import MAX_MAP_BYTES
from ._text import read_bytes

if TYPE_CHECKING:
    from ..world import World
    from .movingai import read_movingai_map, read_movingai_scen, write_movingai_map
    from .plan_input import plan_world, scenario_of_plan
    from .scenario_yaml import load_scenario, scenario_from_movingai, scenario_json_schema
    from .thesis_map import read_thesis_map, write_thesis_map
    from .voxel3d import read_3dmap, read_3dscen, write_3dmap

#: Where each lazily imported name lives.
_WHERE = {
    "read_movingai_map": ".movingai",
    "read_movingai_scen": ".movingai",
    "write_movingai_map": ".movingai",
    "plan_world": ".plan_input",
    "scenario_of_plan": ".plan_input",
    "load_scenario": ".scenario_yaml",
    "scenario_from_movingai": ".scenario_yaml",
    "scenario_json_schema": ".scenario_yaml",
    "read_thesis_map": ".thesis_map",
    "write_thesis_map": ".thesis_map",
    "read_3dmap": ".voxel3d",
    "read_3dscen": ".voxel3d",
    "write_3dmap": ".voxel3d",
}


__getattr__, __dir__ = lazy_attributes(__name__, _WHERE, globals())


def _named(name: str):
    """The module's ``name``, imported if it is not yet (a test may have replaced it)."""
    return globals()[name] if name in globals() else __getattr__(name)


__all__ = [
    "detect_map_format",
    "load_map",
    "load_scenario",
    "plan_world",
    "read_3dmap",
    "read_3dscen",
    "read_movingai_map",
    "read_movingai_scen",
    "read_thesis_map",
    "save_map",
    "scenario_from_movingai",
    "scenario_json_schema",
    "scenario_of_plan",
    "write_3dmap",
    "write_movingai_map",
    "write_thesis_map",
]

MAP_FORMATS = ("thesis", "movingai", "3dmap")


def detect_map_format(path: str | Path) -> str:
    """``thesis``, ``movingai`` or ``3dmap``: by suffix, and for ``.map`` by the first line
    (MovingAI maps start with ``type``)."""
    path = Path(path)
    if path.suffix.lower() == ".3dmap":
        return "3dmap"
    head = read_bytes(path, MAX_MAP_BYTES, "map", head=4096)  # refuses /dev/zero, folders, huge files
    first = next((line for line in head.decode("utf-8", "replace").splitlines() if line.strip()), None)
    if first is None:
        raise FormatError(path, None, "the file is empty")
    return "movingai" if first.split()[0].lower() == "type" else "thesis"


def load_map(path: str | Path) -> World:
    """Read any supported map file into a `World`."""
    kind = detect_map_format(path)
    reader = {"thesis": "read_thesis_map", "movingai": "read_movingai_map", "3dmap": "read_3dmap"}[kind]
    return _named(reader)(path)


def save_map(world: World, path: str | Path, fmt: str) -> None:
    """Write ``world`` in format ``fmt`` (one of `MAP_FORMATS`)."""
    writer = {"thesis": "write_thesis_map", "movingai": "write_movingai_map", "3dmap": "write_3dmap"}.get(fmt)
    if writer is None:
        raise FormatError(path, None, f"unknown map format {fmt!r} (expected one of {', '.join(MAP_FORMATS)})")
    _named(writer)(world, path)
