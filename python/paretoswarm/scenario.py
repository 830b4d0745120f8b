"""Scenarios: a world, robots with start and goal, the fleet model and the request.

A `Scenario` is resolved once, where a command starts: `paretoswarm.formats` reads a YAML
scenario or a MovingAI scenario into one, and the command line's flags make a new one with
`Scenario.with_request` / `Scenario.with_fleet`. Every later step reads the scenario's (and
then the plan's) fleet and request; none rebuilds them from defaults.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from .errors import FormatError, InvalidInputError, NoSolutionError
from .fleet import (
    CRAZYFLIE,
    DEFAULT_DRONE_LOCALIZATION,
    TRACKING_ERROR_M,
    Body,
    Dynamics,
    Fleet,
    Margin,
    point_body,
)
from .request import Request, check_robot_names
from .world import Cell, World

#: Fleet choices a scenario or a flag can make (None: the default for the kind of fleet).
FLEET_CHOICES = (
    "robot",
    "collision",
    "radius_xy",
    "radius_z",
    "localization",
    "margin",
    "tracking",
    "speed",
    "acceleration",
    "jerk",
)


@dataclass(frozen=True)
class Robot:
    name: str
    start: Cell
    goal: Cell
    line: int | None = None


@dataclass(frozen=True)
class Scenario:
    """A resolved scenario. ``metric`` is True when the world is placed in metres (the
    seed's maps, or a scenario that gives cell sizes, a room or metres); ``fleet_choices``
    keeps what the scenario and the flags chose, so that a flag re-resolves the fleet."""

    world: World
    robots: list[Robot]
    fleet: Fleet
    request: Request = field(default_factory=Request)
    source: str | None = None
    metric: bool = False
    fleet_choices: dict = field(default_factory=dict)

    @property
    def names(self) -> list[str]:
        return [r.name for r in self.robots]

    def with_request(self, **options) -> Scenario:
        """A copy with these request options (None leaves one as it is), checked here."""
        request = self.request.with_options(**options)
        check_robot_names(request, self.names)
        return replace(self, request=request)

    def with_fleet(self, **choices) -> Scenario:
        """A copy whose fleet is resolved again with these choices (None leaves one)."""
        merged = {**self.fleet_choices, **{k: v for k, v in choices.items() if v is not None}}
        return replace(self, fleet=resolve_fleet(self.world, self.metric, **merged), fleet_choices=merged)

    def with_world(self, world: World) -> Scenario:
        """A copy on ``world`` (e.g. other cell sizes), the fleet resolved for it, the
        robots checked against it."""
        check_robots(world, self.robots, self.source)
        fleet = resolve_fleet(world, True, **self.fleet_choices)
        return replace(self, world=world, fleet=fleet, metric=True)


def make_scenario(
    world: World,
    robots: list[Robot],
    *,
    request: Request | None = None,
    source: str | None = None,
    metric: bool | None = None,
    check: bool = True,
    **fleet_choices,
) -> Scenario:
    """A checked scenario on ``world``; the fleet from ``fleet_choices`` (see `resolve_fleet`)."""
    if check:
        check_robots(world, robots, source)
    metric = world.format == "thesis" if metric is None else metric
    choices = {k: v for k, v in fleet_choices.items() if v is not None}
    fleet = resolve_fleet(world, metric, **choices)
    request = request or Request()
    check_robot_names(request, [r.name for r in robots])
    return Scenario(world, robots, fleet, request, source, metric, choices)


def is_drone_world(world: World, metric: bool) -> bool:
    """A 3D world in metres: the fleet flies, so its defaults are the drones'."""
    return metric and world.dims[2] > 1


def resolve_fleet(
    world: World,
    metric: bool,
    *,
    robot: str | None = None,
    collision: str | None = None,
    radius_xy: float | None = None,
    radius_z: float | None = None,
    localization: str | None = None,
    margin: float | None = None,
    tracking: float | None = None,
    speed: float | None = None,
    acceleration: float | None = None,
    jerk: float | None = None,
) -> Fleet:
    """The fleet of these choices on ``world`` (module text of `paretoswarm.fleet`):
    drones when ``robot`` is ``crazyflie`` or the world is 3D in metres, unless ``robot``
    is ``point``; their defaults the envelope model, a Crazyflie's body, the Lighthouse
    margin and the tracking error; otherwise the cell model, a body of half a cell and no
    margin. ``why`` records the reason in words."""
    if robot not in (None, "crazyflie", "point"):
        raise InvalidInputError(f"unknown robot {robot!r} (expected crazyflie or point)")
    drones = robot == "crazyflie" or (robot is None and is_drone_world(world, metric))
    if drones:
        why = "robot: crazyflie" if robot == "crazyflie" else "a 3D world in metres: drones"
        base = CRAZYFLIE
        collision = collision or "envelope"
        system = localization or DEFAULT_DRONE_LOCALIZATION
        tracking = TRACKING_ERROR_M if tracking is None else tracking
    else:
        why = "robot: point" if robot == "point" else "a floor or a world in cells: robots on cells"
        base = point_body(world.cell_size)
        collision = collision or "cell"
        system = localization
        tracking = 0.0 if tracking is None else tracking
    body = base
    if radius_xy is not None or radius_z is not None:
        body = Body("custom", radius_xy or base.radius_xy, radius_z or base.radius_z)
    dynamics = Dynamics(
        **{k: v for k, v in (("speed", speed), ("acceleration", acceleration), ("jerk", jerk)) if v is not None}
    )
    return Fleet(collision, body, Margin(system, tracking, margin), dynamics, drones, why)


def robot_error(source, line, name: str, problem: str, cls=InvalidInputError) -> Exception:
    """The error for a robot's problem, naming the file and line when known."""
    message = f"robot {name!r}: {problem}"
    if cls is InvalidInputError and source is not None:
        return FormatError(source, line, message)
    return cls(f"{source}: {message}" if source else message)


def check_robots(world: World, robots: list[Robot], source: str | None = None) -> None:
    """Raise on the first problem: duplicate name, start/goal outside the map or in an
    obstacle, two robots sharing a start or a goal, a goal not reachable from its start."""
    seen: dict[str, Robot] = {}
    starts: dict[Cell, Robot] = {}
    goals: dict[Cell, Robot] = {}
    for r in robots:
        if r.name in seen:
            raise robot_error(source, r.line, r.name, "the name is used by two robots")
        seen[r.name] = r
        for what, cell, taken in (("start", r.start, starts), ("goal", r.goal, goals)):
            if not world.in_bounds(cell):
                raise robot_error(source, r.line, r.name, f"{what} {cell} is outside the map {world.dims}")
            if not world.is_free(cell):
                raise robot_error(source, r.line, r.name, f"{what} {cell} is inside an obstacle")
            if cell in taken:
                raise robot_error(source, r.line, r.name, f"{what} {cell} is also the {what} of {taken[cell].name!r}")
            taken[cell] = r
    for r in robots:
        if not world.connected(r.start, r.goal):
            raise robot_error(
                source,
                r.line,
                r.name,
                f"goal {r.goal} is not reachable from start {r.start}",
                NoSolutionError,
            )
