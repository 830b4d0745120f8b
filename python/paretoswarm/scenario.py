"""Scenarios: a world, robots with start and goal, planner and collision options.

A scenario comes from a YAML file validated by `ScenarioSpec` (``paretoswarm schema`` prints
its JSON schema), or from a MovingAI ``.scen``/``.3dscen`` and an agent count (its first N
rows, as the MAPF literature does). Every check that fails names the robot and, for YAML,
the file and line.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from ._core import planners
from .errors import FormatError, InvalidInputError, NoSolutionError
from .formats import load_map, read_3dscen, read_movingai_scen
from .formats._text import read_text
from .limits import MAX_ROBOTS, MAX_SCENARIO_BYTES, MAX_TIME_LIMIT
from .world import THESIS_Z_RANGE, Cell, World

#: Planner names, the default first: the core keeps the one list.
PLANNER_NAMES = tuple(name for name, _family, _summary in planners())

#: A number in a scenario: an int or a float written as a number (not "1", not true),
#: finite (not .nan, not .inf).
Number = Annotated[float, Field(strict=True, allow_inf_nan=False)]
Coordinate = Annotated[list[Number], Field(min_length=2, max_length=3)]


class RobotSpec(BaseModel):
    """One robot: a unique name, a start and a goal (grid cells, or metres with ``units: m``;
    two values mean z = 0)."""

    model_config = ConfigDict(extra="forbid")
    name: str = Field(min_length=1, max_length=200)
    start: Coordinate
    goal: Coordinate


class PlannerOptions(BaseModel):
    """How candidate paths are made and the coordination is searched."""

    model_config = ConfigDict(extra="forbid")
    paths: int = Field(4, ge=1, le=64, description="candidate paths per robot (m in seed §3.5)")
    penalty: float = Field(
        2.0, ge=0, allow_inf_nan=False, description="extra cost per earlier path through a cell (p in seed §3.2)"
    )
    heuristic: Literal["l1", "l2"] = Field("l1", description="A* heuristic: l1 (Manhattan) or l2 (Euclidean)")
    solver: Literal[PLANNER_NAMES] = Field("auto", description="planner: " + ", ".join(PLANNER_NAMES))
    time_limit: float = Field(
        60.0, gt=0, le=MAX_TIME_LIMIT, allow_inf_nan=False, description="seconds before the planner gives up"
    )


class CollisionOptions(BaseModel):
    """When two robots conflict: ``cell`` (same cell, or swapping cells), ``strict`` (also
    entering a cell another robot is leaving), ``envelope`` (closer than an ellipsoid)."""

    model_config = ConfigDict(extra="forbid")
    model: Literal["cell", "strict", "envelope"] = "cell"
    radius_xy: float = Field(0.15, gt=0, allow_inf_nan=False, description="envelope radius in x and y, m (Crazyflie)")
    radius_z: float = Field(0.30, gt=0, allow_inf_nan=False, description="envelope half-height in z, m (downwash)")
    localization: Literal["mocap", "lighthouse", "loco"] | None = Field(
        None, description="the fleet's localization system; sets the default margin (execution/localization.py)"
    )
    margin: float | None = Field(
        None,
        ge=0,
        allow_inf_nan=False,
        description="metres the envelope grows by for tracking error [mocap 0.015, lighthouse 0.06, loco 0.30]",
    )

    @property
    def grown_margin(self) -> float:
        """The margin in metres: the given one, else the localization system's, else 0."""
        from .execution.localization import SYSTEMS

        if self.margin is not None:
            return self.margin
        return SYSTEMS[self.localization].margin if self.localization else 0.0


class ScenarioSpec(BaseModel):
    """The YAML scenario file. Only ``map`` and ``robots`` are required."""

    model_config = ConfigDict(extra="forbid")
    map: str = Field(description="map file, relative to the scenario file or absolute")
    units: Literal["cells", "m"] = Field("cells", description="units of robot starts and goals")
    cell_size: Number | Annotated[list[Number], Field(min_length=3, max_length=3)] | None = Field(
        None, description="metres between cell centres, one number or [x, y, z]; default by map format"
    )
    origin: Annotated[list[Number], Field(min_length=3, max_length=3)] | None = Field(
        None, description="world position (m) of the centre of cell (0, 0, 0)"
    )
    room: Annotated[list[Number], Field(min_length=2, max_length=2)] | None = Field(
        None, description="place the map the seed's way: x/y extent in metres, centred on the origin"
    )
    z_range: Annotated[list[Number], Field(min_length=2, max_length=2)] = Field(
        list(THESIS_Z_RANGE), description="with room: metres spanned by the z-planes"
    )
    robots: list[RobotSpec] = Field(min_length=1, max_length=MAX_ROBOTS)
    planner: PlannerOptions = PlannerOptions()
    collision: CollisionOptions = CollisionOptions()

    @field_validator("cell_size")
    @classmethod
    def _positive(cls, v):
        values = [v] if isinstance(v, float | int) else (v or [])
        if any(x <= 0 for x in values):
            raise ValueError("cell sizes must be positive")
        return v


@dataclass(frozen=True)
class Robot:
    name: str
    start: Cell
    goal: Cell
    line: int | None = None


@dataclass(frozen=True)
class Scenario:
    """A resolved scenario: the world with its transform, robots in grid cells, options."""

    world: World
    robots: list[Robot]
    planner: PlannerOptions = field(default_factory=PlannerOptions)
    collision: CollisionOptions = field(default_factory=CollisionOptions)
    source: str | None = None

    @property
    def names(self) -> list[str]:
        return [r.name for r in self.robots]


def scenario_json_schema() -> dict:
    """The JSON schema of the YAML scenario format."""
    return ScenarioSpec.model_json_schema()


def load_scenario(path: str | Path) -> Scenario:
    """Read and check a YAML scenario file."""
    path = Path(path)
    text = read_text(path, MAX_SCENARIO_BYTES, "scenario")
    try:
        data = yaml.safe_load(text)
        root = yaml.compose(text)
    except RecursionError:
        raise FormatError(path, None, "not valid YAML: nested too deeply") from None
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        problem = getattr(e, "problem", None) or str(e).splitlines()[0]
        raise FormatError(path, mark.line + 1 if mark else None, f"not valid YAML: {problem}") from None
    if not isinstance(data, dict):
        raise FormatError(path, 1, "a scenario is a YAML mapping with at least 'map' and 'robots'")
    try:
        spec = ScenarioSpec.model_validate(data)
    except ValidationError as e:
        err = e.errors()[0]
        loc = ".".join(str(p) for p in err["loc"])
        raise FormatError(path, _line_of(root, err["loc"]), f"{loc}: {err['msg']}") from None
    robot_lines = [_line_of(root, ("robots", i)) for i in range(len(spec.robots))]
    map_path = Path(spec.map) if Path(spec.map).is_absolute() else path.parent / spec.map
    return scenario_from_spec(spec, load_map(map_path), source=str(path), robot_lines=robot_lines)


def _line_of(node, loc) -> int | None:
    """1-based line of the YAML node at ``loc`` (keys and list indices), or its nearest parent."""
    line = node.start_mark.line + 1 if node is not None else None
    for key in loc:
        if isinstance(node, yaml.MappingNode):
            node = next((v for k, v in node.value if k.value == key), None)
        elif isinstance(node, yaml.SequenceNode) and isinstance(key, int) and key < len(node.value):
            node = node.value[key]
        else:
            break
        if node is None:
            break
        line = node.start_mark.line + 1
    return line


def scenario_from_spec(
    spec: ScenarioSpec, world: World, source: str | None = None, robot_lines: list | None = None
) -> Scenario:
    """Resolve a validated spec against its world: transform, robot cells, checks."""
    world = place_world(world, spec)
    lines = robot_lines or [None] * len(spec.robots)
    robots = [
        Robot(
            r.name,
            _to_cell(world, r.start, spec.units, r.name, "start", source, line),
            _to_cell(world, r.goal, spec.units, r.name, "goal", source, line),
            line,
        )
        for r, line in zip(spec.robots, lines, strict=True)
    ]
    check_robots(world, robots, source)
    return Scenario(world, robots, spec.planner, spec.collision, source)


def place_world(world: World, spec: ScenarioSpec) -> World:
    """Apply the spec's room / cell size / origin; seed maps default to the seed's room."""
    if spec.room is not None:
        world = world.with_room(spec.room, spec.z_range)
    if spec.cell_size is not None or spec.origin is not None:
        world = world.with_transform(cell_size=spec.cell_size, origin=spec.origin)
    return world


def _to_cell(world: World, coord, units: str, name: str, what: str, source, line) -> Cell:
    if len(coord) == 2 and world.dims[2] > 1:
        raise _robot_error(
            source, line, name, f"{what} {coord} has 2 coordinates, but the map has {world.dims[2]} planes: give z too"
        )
    values = list(coord) + [0.0] * (3 - len(coord))
    if units == "m":
        cell = tuple(int(v) for v in world.to_cell([values])[0])
    else:
        if any(float(v) != int(v) for v in values):
            raise _robot_error(source, line, name, f"{what} {coord} must be whole cell indices (or set units: m)")
        cell = tuple(int(v) for v in values)
    return cell  # type: ignore[return-value]


def _robot_error(source, line, name: str, problem: str, cls=InvalidInputError):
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
            raise _robot_error(source, r.line, r.name, "the name is used by two robots")
        seen[r.name] = r
        for what, cell, taken in (("start", r.start, starts), ("goal", r.goal, goals)):
            if not world.in_bounds(cell):
                raise _robot_error(source, r.line, r.name, f"{what} {cell} is outside the map {world.dims}")
            if not world.is_free(cell):
                raise _robot_error(source, r.line, r.name, f"{what} {cell} is inside an obstacle")
            if cell in taken:
                raise _robot_error(source, r.line, r.name, f"{what} {cell} is also the {what} of {taken[cell].name!r}")
            taken[cell] = r
    for r in robots:
        if not world.connected(r.start, r.goal):
            raise _robot_error(
                source,
                r.line,
                r.name,
                f"goal {r.goal} is not reachable from start {r.start}",
                NoSolutionError,
            )


def scenario_from_movingai(
    map_path: str | Path, scen_path: str | Path, agents: int, planner: PlannerOptions | None = None
) -> Scenario:
    """The first ``agents`` rows of a MovingAI ``.scen`` (2D) or ``.3dscen`` on ``map_path``;
    robots are named ``a0``, ``a1``, ..."""
    world = load_map(map_path)
    if not 1 <= agents <= MAX_ROBOTS:
        raise InvalidInputError(f"--agents must be between 1 and {MAX_ROBOTS}, got {agents}")
    if Path(scen_path).suffix.lower() == ".3dscen":
        _, rows = read_3dscen(scen_path, world)
    else:
        rows = read_movingai_scen(scen_path, world)
    if len(rows) < agents:
        raise FormatError(scen_path, None, f"has {len(rows)} queries, fewer than the {agents} agents asked for")
    robots = [Robot(f"a{i}", tuple(r.start), tuple(r.goal), r.line) for i, r in enumerate(rows[:agents])]
    check_robots(world, robots, str(scen_path))
    return Scenario(world, robots, planner or PlannerOptions(), CollisionOptions(), str(scen_path))
