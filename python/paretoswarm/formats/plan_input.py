"""A plan read back as the scenario it was made for: its map's world, its robots, and the
fleet and request it carries — so that a later command (``pareto PLAN``, ``simulate``)
works on exactly what was planned, never on defaults."""

from __future__ import annotations

from pathlib import Path

from ..errors import FormatError
from ..plan import Plan
from ..request import Request
from ..scenario import Robot, Scenario
from ..world import World


def plan_world(plan: Plan, source: str | Path) -> World:
    """The world of the map ``plan`` names, placed as the plan says (cell size, origin)."""
    from . import load_map

    if plan.map is None:
        raise FormatError(source, None, "the plan names no map")
    world = load_map(plan.map)
    return world.with_transform(cell_size=plan.cell_size, origin=plan.origin)


def scenario_of_plan(plan: Plan, source: str | Path) -> Scenario:
    """The scenario ``plan`` was made for (a plan of format 1 or 2 carries no request: the
    defaults then stand for it)."""
    world = plan_world(plan, source)
    robots = [Robot(r.name, r.start, r.goal) for r in plan.robots]
    request = plan.request if plan.request is not None else Request()
    return Scenario(world, robots, plan.fleet, request, str(source), True, {})
