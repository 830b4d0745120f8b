"""A Gazebo world for a plan (issue #4, seed §2.3): an SDF 1.9 file with the map's
obstacles as static boxes and a spawn pose per robot.

Runs of blocked cells are merged into larger boxes (greedily along x, then y, then z), so
a wall is one box, not hundreds. The room's ring of walls is left out, as the seed's
genMap.py does, when the map has one: a drone arena has no walls to collide with in
simulation, and leaving them out keeps the view clear. Robots are included as
``model://crazyflie`` (the model of crazyflie-simulation; set GZ_SIM_RESOURCE_PATH) at the
centre of their start cell.
"""

from __future__ import annotations

from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np

from ..errors import InvalidInputError
from ..formats import load_map
from ..formats.thesis_map import without_ring
from ..output import atomic_path
from ..plan import Plan

Box = tuple[tuple[int, int, int], tuple[int, int, int]]  # first and last cell, inclusive


def merge_boxes(blocked: np.ndarray) -> list[Box]:
    """Disjoint boxes of cells that together are exactly the blocked cells: each grows
    from its first cell (x fastest) along x, then y, then z while every cell it would add
    is blocked and not yet covered."""
    todo = np.asarray(blocked, dtype=bool).copy()
    nx, ny, nz = todo.shape
    boxes: list[Box] = []
    for z in range(nz):
        for y in range(ny):
            for x in range(nx):
                if not todo[x, y, z]:
                    continue
                x1 = x
                while x1 + 1 < nx and todo[x1 + 1, y, z]:
                    x1 += 1
                y1 = y
                while y1 + 1 < ny and todo[x : x1 + 1, y1 + 1, z].all():
                    y1 += 1
                z1 = z
                while z1 + 1 < nz and todo[x : x1 + 1, y : y1 + 1, z1 + 1].all():
                    z1 += 1
                todo[x : x1 + 1, y : y1 + 1, z : z1 + 1] = False
                boxes.append(((x, y, z), (x1, y1, z1)))
    return boxes


def _fmt(values) -> str:
    return " ".join(f"{float(v):.6g}" for v in values)


def world_sdf(plan: Plan, blocked: np.ndarray, name: str = "paretoswarm") -> ET.Element:
    cell = np.asarray(plan.cell_size, dtype=float)
    origin = np.asarray(plan.origin, dtype=float)
    sdf = ET.Element("sdf", version="1.9")
    world = ET.SubElement(sdf, "world", name=name)
    light = ET.SubElement(world, "light", type="directional", name="sun")
    ET.SubElement(light, "pose").text = "0 0 10 0 0 0"
    ET.SubElement(light, "direction").text = "-0.5 0.1 -0.9"
    ground = ET.SubElement(world, "model", name="ground_plane")
    ET.SubElement(ground, "static").text = "true"
    link = ET.SubElement(ground, "link", name="link")
    for tag in ("collision", "visual"):
        part = ET.SubElement(link, tag, name=tag)
        plane = ET.SubElement(ET.SubElement(part, "geometry"), "plane")
        ET.SubElement(plane, "normal").text = "0 0 1"
        ET.SubElement(plane, "size").text = "100 100"
    obstacles = ET.SubElement(world, "model", name="obstacles")
    ET.SubElement(obstacles, "static").text = "true"
    link = ET.SubElement(obstacles, "link", name="link")
    for k, (lo, hi) in enumerate(merge_boxes(without_ring(blocked))):
        lo_, hi_ = np.array(lo), np.array(hi)
        centre = origin + (lo_ + hi_) / 2 * cell
        size = (hi_ - lo_ + 1) * cell
        for tag in ("collision", "visual"):
            part = ET.SubElement(link, tag, name=f"box_{k}")
            ET.SubElement(part, "pose").text = _fmt([*centre, 0, 0, 0])
            ET.SubElement(ET.SubElement(ET.SubElement(part, "geometry"), "box"), "size").text = _fmt(size)
    for r in plan.robots:
        include = ET.SubElement(world, "include")
        ET.SubElement(include, "uri").text = "model://crazyflie"
        ET.SubElement(include, "name").text = r.name
        ET.SubElement(include, "pose").text = _fmt([*(origin + np.array(r.start) * cell), 0, 0, 0])
    return sdf


def write_gazebo(plan: Plan, out: Path) -> list[Path]:
    """``out/world.sdf`` for the plan's map."""
    if not plan.map:
        raise InvalidInputError("the plan names no map, so there is no world to build")
    blocked = load_map(plan.map).blocked
    for r in plan.robots:
        if any(not 0 <= c < n for c, n in zip(r.start, blocked.shape, strict=True)):
            raise InvalidInputError(f"robot {r.name!r} starts at {r.start}, outside the map {plan.map}")
    tree = ET.ElementTree(world_sdf(plan, blocked))
    ET.indent(tree)
    path = out / "world.sdf"
    with atomic_path(path) as tmp:
        tree.write(tmp, encoding="unicode", xml_declaration=True)
    return [path]
