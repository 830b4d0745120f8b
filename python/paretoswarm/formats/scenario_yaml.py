"""Scenario files: the YAML format (validated by `ScenarioSpec`; ``paretoswarm schema``
prints its JSON schema) and MovingAI ``.scen``/``.3dscen`` with an agent count (the first
N rows, as the MAPF literature does). Every check that fails names the robot and, for YAML,
the file and line.

A YAML scenario's ``fleet:`` says what the robots are (see `paretoswarm.fleet`); the older
``collision:`` section is the same object under its former name (one or the other). Its
``planner:`` section is the request's defaults; flags override them.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from ..errors import FormatError, InvalidInputError
from ..fleet import COLLISION_MODELS, LOCALIZATION, MAX_DYNAMICS, MAX_METRES, ROBOT_KINDS
from ..limits import MAX_ROBOTS, MAX_SCENARIO_BYTES, MAX_TIME_LIMIT
from ..names import name_problem
from ..request import HEURISTICS, OBJECTIVES, SOLVERS, Request
from ..scenario import Robot, Scenario, make_scenario
from ..world import THESIS_Z_RANGE, Cell, World
from ._text import read_text
from .yaml_bounded import load_yaml

#: A number in a scenario: an int or a float written as a number (not "1", not true),
#: finite (not .nan, not .inf).
Number = Annotated[float, Field(strict=True, allow_inf_nan=False)]
Coordinate = Annotated[list[Number], Field(min_length=2, max_length=3)]
#: Metres of the world's placement (cell sizes, origin, room): within `MAX_METRES`.
Metres = Annotated[float, Field(strict=True, ge=-MAX_METRES, le=MAX_METRES, allow_inf_nan=False)]
#: A length of the fleet (radii), above 0 and at most `MAX_METRES`.
Positive = Annotated[float, Field(strict=True, gt=0, le=MAX_METRES, allow_inf_nan=False)]
#: A motion limit (speed, acceleration, jerk), above 0 and at most `MAX_DYNAMICS`.
Limit = Annotated[float, Field(strict=True, gt=0, le=MAX_DYNAMICS, allow_inf_nan=False)]
#: Metres a margin adds, from 0 to `MAX_METRES`.
Extra = Annotated[float, Field(ge=0, le=MAX_METRES, allow_inf_nan=False)]


class RobotSpec(BaseModel):
    """One robot: a unique name, a start and a goal (grid cells, or metres with ``units: m``;
    two values mean z = 0)."""

    model_config = ConfigDict(extra="forbid")
    name: str = Field(min_length=1, max_length=200)
    start: Coordinate
    goal: Coordinate

    @field_validator("name")
    @classmethod
    def _one_rule_for_names(cls, name: str) -> str:
        problem = name_problem(name)
        if problem is not None:
            raise ValueError(f"the robot name {problem}")
        return name


class PlannerSpec(BaseModel):
    """The request's defaults: how candidate paths are made, which planner runs, what it
    optimises, and for how long."""

    model_config = ConfigDict(extra="forbid")
    paths: int = Field(4, ge=1, le=64, description="candidate paths per robot (m in seed §3.5)")
    penalty: float = Field(
        2.0, ge=0, allow_inf_nan=False, description="extra cost per earlier path through a cell (p in seed §3.2)"
    )
    heuristic: Literal[HEURISTICS] = Field("l1", description="A* heuristic: l1 (Manhattan) or l2 (Euclidean)")
    solver: Literal[SOLVERS] = Field("auto", description="planner: " + ", ".join(SOLVERS))
    objective: Literal[(*OBJECTIVES, "sum")] = Field(
        "makespan", description="makespan, sum (of arrivals) or lexicographic"
    )
    priority: list[str] = Field([], description="robots by importance: the Pareto point best for the first, then ...")
    weights: dict[str, Annotated[float, Field(ge=0, allow_inf_nan=False)]] = Field(
        {}, description="weights of arrival times: the Pareto point of least weighted sum"
    )
    seed: int = Field(0, ge=0, le=(1 << 64) - 1, description="seed of the MAPF planner")
    time_limit: float = Field(
        60.0, gt=0, le=MAX_TIME_LIMIT, allow_inf_nan=False, description="seconds for the whole command"
    )


class FleetSpec(BaseModel):
    """What the robots are (`paretoswarm.fleet`); every field defaults by the kind of fleet."""

    model_config = ConfigDict(extra="forbid")
    robot: Literal[ROBOT_KINDS] | None = Field(None, description="crazyflie (drones) or point (robots on cells)")
    model: Literal[COLLISION_MODELS] | None = Field(
        None, description="collision model: cell, strict or envelope [drones: envelope, else cell]"
    )
    radius_xy: Positive | None = Field(None, description="envelope radius in x and y, m [crazyflie 0.15]")
    radius_z: Positive | None = Field(None, description="envelope half-height in z, m (downwash) [crazyflie 0.30]")
    localization: Literal[tuple(LOCALIZATION)] | None = Field(
        None, description="localization system; its 3-sigma error grows the envelope [drones: lighthouse]"
    )
    margin: Extra | None = Field(None, description="metres the envelope grows by, replacing localization + tracking")
    tracking: Extra | None = Field(None, description="the controller's tracking error, m [drones: 0.02]")
    speed: Limit | None = Field(None, description="speed limit, m/s [1.0]")
    acceleration: Limit | None = Field(None, description="acceleration limit, m/s^2 [2.0]")
    jerk: Limit | None = Field(None, description="jerk limit, m/s^3 [10.0]")

    def choices(self) -> dict:
        """The fleet choices of `paretoswarm.scenario.resolve_fleet`."""
        data = self.model_dump(exclude_none=True)
        if "model" in data:
            data["collision"] = data.pop("model")
        return data


class ScenarioSpec(BaseModel):
    """The YAML scenario file. Only ``map`` and ``robots`` are required."""

    model_config = ConfigDict(extra="forbid")
    map: str = Field(description="map file, relative to the scenario file or absolute")
    units: Literal["cells", "m"] = Field("cells", description="units of robot starts and goals")
    cell_size: Metres | Annotated[list[Metres], Field(min_length=3, max_length=3)] | None = Field(
        None, description="metres between cell centres, one number or [x, y, z]; default by map format"
    )
    origin: Annotated[list[Metres], Field(min_length=3, max_length=3)] | None = Field(
        None, description="world position (m) of the centre of cell (0, 0, 0)"
    )
    room: Annotated[list[Metres], Field(min_length=2, max_length=2)] | None = Field(
        None, description="place the map the seed's way: x/y extent in metres, centred on the origin"
    )
    z_range: Annotated[list[Metres], Field(min_length=2, max_length=2)] = Field(
        list(THESIS_Z_RANGE), description="with room: metres spanned by the z-planes"
    )
    robots: list[RobotSpec] = Field(min_length=1, max_length=MAX_ROBOTS)
    planner: PlannerSpec = PlannerSpec()
    fleet: FleetSpec | None = None
    collision: FleetSpec | None = Field(None, description="the former name of fleet (one or the other)")

    @field_validator("cell_size")
    @classmethod
    def _positive(cls, v):
        values = [v] if isinstance(v, float | int) else (v or [])
        if any(x <= 0 for x in values):
            raise ValueError("cell sizes must be positive")
        return v

    @model_validator(mode="after")
    def _one_fleet(self):
        if self.fleet is not None and self.collision is not None:
            raise ValueError("give fleet or collision (its former name), not both")
        return self

    @property
    def metric(self) -> bool:
        """True when the scenario places the world in metres itself."""
        return self.units == "m" or self.cell_size is not None or self.room is not None


def scenario_json_schema() -> dict:
    """The JSON schema of the YAML scenario format."""
    return ScenarioSpec.model_json_schema()


def load_scenario(path: str | Path) -> Scenario:
    """Read and check a YAML scenario file."""
    from . import load_map

    path = Path(path)
    text = read_text(path, MAX_SCENARIO_BYTES, "scenario")
    data, root = load_yaml(text, path)  # bounded while it reads: robots, aliases, depth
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
    try:
        return scenario_from_spec(spec, load_map(map_path), source=str(path), robot_lines=robot_lines)
    except InvalidInputError as e:
        if isinstance(e, FormatError):
            raise
        section = "fleet" if spec.fleet is not None else "collision" if spec.collision is not None else "planner"
        raise FormatError(path, _line_of(root, (section,)), str(e)) from None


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


def request_of(spec: PlannerSpec, given: set[str] | None = None) -> Request:
    """The request a scenario's ``planner:`` section asks for."""
    data = spec.model_dump()
    request = Request().with_options(**{k: v for k, v in data.items() if given is None or k in given})
    return request


def scenario_from_spec(
    spec: ScenarioSpec, world: World, source: str | None = None, robot_lines: list | None = None
) -> Scenario:
    """Resolve a validated spec against its world: transform, robot cells, fleet, request."""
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
    fleet = spec.fleet or spec.collision
    return make_scenario(
        world,
        robots,
        request=request_of(spec.planner, spec.planner.model_fields_set),
        source=source,
        metric=world.format == "thesis" or spec.metric,
        **(fleet.choices() if fleet is not None else {}),
    )


def place_world(world: World, spec: ScenarioSpec) -> World:
    """Apply the spec's room / cell size / origin; seed maps default to the seed's room."""
    if spec.room is not None:
        world = world.with_room(spec.room, spec.z_range)
    if spec.cell_size is not None or spec.origin is not None:
        world = world.with_transform(cell_size=spec.cell_size, origin=spec.origin)
    return world


def _to_cell(world: World, coord, units: str, name: str, what: str, source, line) -> Cell:
    from ..scenario import robot_error

    if len(coord) == 2 and world.dims[2] > 1:
        raise robot_error(
            source, line, name, f"{what} {coord} has 2 coordinates, but the map has {world.dims[2]} planes: give z too"
        )
    values = list(coord) + [0.0] * (3 - len(coord))
    if units == "m":
        cell = tuple(int(v) for v in world.to_cell([values])[0])
    else:
        if any(float(v) != int(v) for v in values):
            raise robot_error(source, line, name, f"{what} {coord} must be whole cell indices (or set units: m)")
        cell = tuple(int(v) for v in values)
    return cell  # type: ignore[return-value]


def scenario_from_movingai(
    map_path: str | Path, scen_path: str | Path, agents: int, request: Request | None = None, **fleet_choices
) -> Scenario:
    """The first ``agents`` rows of a MovingAI ``.scen`` (2D) or ``.3dscen`` on ``map_path``;
    robots are named ``a0``, ``a1``, ..."""
    from . import load_map, read_3dscen, read_movingai_scen

    world = load_map(map_path)
    if not 1 <= agents <= MAX_ROBOTS:
        raise InvalidInputError(f"--agents must be between 1 and {MAX_ROBOTS}, got {agents}")
    if Path(scen_path).suffix.lower() == ".3dscen":
        _, rows = read_3dscen(scen_path, world, agents)
    else:
        rows = read_movingai_scen(scen_path, world, agents)
    if len(rows) < agents:
        raise FormatError(scen_path, None, f"has {len(rows)} queries, fewer than the {agents} agents asked for")
    robots = [Robot(f"a{i}", tuple(r.start), tuple(r.goal), r.line) for i, r in enumerate(rows[:agents])]
    return make_scenario(world, robots, request=request, source=str(scen_path), metric=False, **fleet_choices)
