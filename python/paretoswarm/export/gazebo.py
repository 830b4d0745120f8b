"""A Gazebo world for a plan (seed §2.3): an SDF 1.9 file with the map's
obstacles as static boxes and a spawn pose per robot.

Runs of blocked cells are merged into larger boxes (greedily along x, then y, then z), so
a wall is one box, not hundreds. The room's ring of walls is left out, as the seed's
genMap.py does, when the map has one: a drone arena has no walls to collide with in
simulation, and leaving them out keeps the view clear.

Every named element is unique among its siblings (``gz sdf -k`` checks it: a box's
collision and visual are ``box_k_collision`` and ``box_k_visual``). Each drone is a model
written into the world — a Crazyflie 2.1's body, four rotors and its 27 g of inertia — so
nothing has to resolve (Crazyswarm2 ships a URDF, no SDF model), placed on its take-off spot
(`takeoff`). A 2D map's obstacles are walls standing on the ground, ``WALL_HEIGHT`` tall.
"""

from __future__ import annotations

from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np

from ..errors import InvalidInputError
from ..formats import load_map
from ..formats.thesis_map import without_ring
from ..output import atomic_write
from ..plan import Plan

Box = tuple[tuple[int, int, int], tuple[int, int, int]]  # first and last cell, inclusive
WALL_HEIGHT = 2.0  # metres: a 2D map's walls, above the flight height of its drones
#: Crazyflie 2.1: 92 mm motor to motor, 27 g (Bitcraze's datasheet); inertia of a flat box
CF_SIZE, CF_HEIGHT, CF_MASS = 0.092, 0.029, 0.027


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


def world_sdf(
    plan: Plan, blocked: np.ndarray, name: str = "paretoswarm", spots: np.ndarray | None = None
) -> ET.Element:
    """The world; ``spots`` (metres, per robot) where the drones stand, else their starts."""
    cell = np.asarray(plan.cell_size, dtype=float)
    origin = np.asarray(plan.origin, dtype=float)
    flat = blocked.shape[2] == 1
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
        if flat:  # a wall standing on the ground
            centre[2], size[2] = WALL_HEIGHT / 2, WALL_HEIGHT
        for tag in ("collision", "visual"):
            part = ET.SubElement(link, tag, name=f"box_{k}_{tag}")
            ET.SubElement(part, "pose").text = _fmt([*centre, 0, 0, 0])
            ET.SubElement(ET.SubElement(ET.SubElement(part, "geometry"), "box"), "size").text = _fmt(size)
    taken = {"sun", "ground_plane", "obstacles"}
    for k, r in enumerate(plan.robots):
        pose = spots[k] if spots is not None else origin + np.array(r.start) * cell
        model_name = r.name if r.name not in taken else f"{r.name}_drone"
        taken.add(model_name)
        world.append(crazyflie_model(model_name, pose))
    return sdf


def crazyflie_model(name: str, position) -> ET.Element:
    """A Crazyflie 2.1 as an SDF model: a body box with its inertia and four rotors."""
    model = ET.Element("model", name=name)
    ET.SubElement(model, "pose").text = _fmt([*position, 0, 0, 0])
    link = ET.SubElement(model, "link", name="body")
    inertial = ET.SubElement(link, "inertial")
    ET.SubElement(inertial, "mass").text = f"{CF_MASS}"
    inertia = ET.SubElement(inertial, "inertia")
    side, h = CF_SIZE, CF_HEIGHT
    for axis, value in (("ixx", side**2 + h**2), ("iyy", side**2 + h**2), ("izz", 2 * side**2)):
        ET.SubElement(inertia, axis).text = f"{CF_MASS * value / 12:.6g}"
    for axis in ("ixy", "ixz", "iyz"):
        ET.SubElement(inertia, axis).text = "0"
    for tag in ("collision", "visual"):
        part = ET.SubElement(link, tag, name=f"body_{tag}")
        ET.SubElement(part, "pose").text = _fmt([0, 0, h / 2, 0, 0, 0])
        ET.SubElement(ET.SubElement(ET.SubElement(part, "geometry"), "box"), "size").text = _fmt([side, side, h])
    for k, (dx, dy) in enumerate(((1, 1), (-1, 1), (-1, -1), (1, -1))):
        rotor = ET.SubElement(link, "visual", name=f"rotor_{k}_visual")
        ET.SubElement(rotor, "pose").text = _fmt([dx * side / 2, dy * side / 2, h, 0, 0, 0])
        cylinder = ET.SubElement(ET.SubElement(rotor, "geometry"), "cylinder")
        ET.SubElement(cylinder, "radius").text = "0.023"
        ET.SubElement(cylinder, "length").text = "0.002"
    return model


def write_gazebo(plan: Plan, out: Path) -> list[Path]:
    """``out/world.sdf`` for the plan's map."""
    if not plan.map:
        raise InvalidInputError("the plan names no map, so there is no world to build")
    blocked = load_map(plan.map).blocked
    for r in plan.robots:
        if any(not 0 <= c < n for c, n in zip(r.start, blocked.shape, strict=True)):
            raise InvalidInputError(f"robot {r.name!r} starts at {r.start}, outside the map {plan.map}")
    from .flight import takeoff_plan

    spots = takeoff_plan(plan).spots  # the spots every other export takes off from
    tree = ET.ElementTree(world_sdf(plan, blocked, spots=spots))
    ET.indent(tree)
    path = out / "world.sdf"
    atomic_write(path, '<?xml version="1.0"?>\n' + ET.tostring(tree.getroot(), encoding="unicode") + "\n")
    return [path]
