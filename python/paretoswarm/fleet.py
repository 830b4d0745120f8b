"""The fleet model: what the robots are, how close they may come, how fast they fly, and
which collision model the planner keeps — made once where a command starts (from the
scenario and the flags), written into the plan file, and read from there by every later
command (`check`, `simulate`, `export`, `view`, ...). Nothing below rebuilds it from defaults.

- ``body``: the envelope of two robots' displacement, the axis-aligned ellipsoid
  ((Δx² + Δy²)/r_xy² + Δz²/r_z² < 1 intrudes) Crazyswarm uses; a Crazyflie's is
  0.15 m × 0.30 m (the height for downwash). Robots that are not drones get a body of half
  a cell, which the cell model keeps clear (its closest approach is 0.71 of a cell).
- ``margin``: metres a robot may be off where it is meant to be: the localization system's
  error (three standard deviations of its noise, `LOCALIZATION`) plus the controller's
  tracking error (`TRACKING_ERROR_M`, measured in this simulator), or one number the
  scenario gives. Two robots may each be off by it, in opposite directions: the envelope of
  their displacement grows by twice the margin (`Fleet.grown`); a robot and a wall by once.
- ``dynamics``: speed, acceleration and jerk limits (a Crazyflie flown indoors).
- ``collision``: ``cell`` (no two robots in a cell, no swaps), ``strict`` (also no
  entering a cell another robot leaves) or ``envelope`` (no two robots inside the body
  grown by the margin, at any moment of a step).

Drones by default: a scenario that names ``robot: crazyflie``, or a 3D world in metres
(the seed's maps, or a scenario that gives cell sizes, a room or metres), plans under the
envelope model with the Lighthouse margin (`DEFAULT_DRONE_LOCALIZATION`) plus the tracking
error. Everything else (MovingAI floors and voxel maps in cells) plans under the cell model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from .errors import InvalidInputError

COLLISION_MODELS = ("cell", "strict", "envelope")
#: The longest length, metres, a scenario, a plan or a flag may give (cell sizes, radii,
#: margins, noise, heights, origins): ten kilometres, beyond any site these fleets fly in,
#: and small enough that the squares and sums of such lengths in the validator and the
#: simulator stay finite (1e308 m overflowed into inf and NaN warnings).
MAX_METRES = 1e4
#: The largest speed (m/s), acceleration (m/s²) or jerk (m/s³) limit, for the same reason.
MAX_DYNAMICS = 1e6


def _number(value) -> bool:
    """An int or a float, not a bool (JSON's true is no number of metres)."""
    return type(value) in (int, float)


@dataclass(frozen=True)
class Localization:
    """A localization system: σ of a position reading per axis, and the margin (3σ, rounded)."""

    name: str
    noise: float  #: metres, standard deviation per axis
    margin: float  #: metres


#: Localization systems Crazyflie fleets fly with:
#: mocap (Vicon, OptiTrack): σ 0.005 m — Preiss et al., "Crazyswarm", ICRA 2017;
#: lighthouse (SteamVR base stations): σ 0.02 m — Taffanel et al., "Lighthouse positioning
#: system: dataset, accuracy, and precision for UAV research", 2021;
#: loco (ultra-wideband): σ 0.10 m — Bitcraze's Loco Positioning System documentation.
LOCALIZATION = {
    "mocap": Localization("mocap", 0.005, 0.015),
    "lighthouse": Localization("lighthouse", 0.02, 0.06),
    "loco": Localization("loco", 0.10, 0.30),
}
#: What a drone fleet is assumed to fly with when its scenario names no system: the most
#: common system of Crazyflie labs without motion capture, and the tightest one whose
#: margin still fits the seed's 0.2 m cells next to walls.
DEFAULT_DRONE_LOCALIZATION = "lighthouse"
#: Metres a drone strays from its setpoint while tracking a plan in this project's
#: simulator (feed-forward PD control, default limits), the worst case over the seed's maps
#: and every execution mode, rounded up; `tests/test_fleet.py` measures it again.
TRACKING_ERROR_M = 0.02


@dataclass(frozen=True)
class Body:
    """The envelope of two such robots' displacement, metres."""

    name: str
    radius_xy: float
    radius_z: float

    def __post_init__(self) -> None:
        for what, value in (("radius_xy", self.radius_xy), ("radius_z", self.radius_z)):
            if not (_number(value) and math.isfinite(value) and 0 < value <= MAX_METRES):
                raise InvalidInputError(
                    f"the body's {what} must be a positive number of metres up to {MAX_METRES:g}, got {value}"
                )


CRAZYFLIE = Body("crazyflie", 0.15, 0.30)
ROBOT_KINDS = ("crazyflie", "point")

#: The Crazyflie's trajectory memory (the firmware's high-level commander): 4096 bytes, a
#: poly4d piece of degree 7 in 132 of them, so 31 pieces. An upload takes at most half of
#: it, so that the next one is written into the other half while one flies and starts the
#: moment it ends (export.pieces.SLOTS), instead of stopping the fleet to write it.
TRAJECTORY_MEMORY_BYTES = 4096
PIECE_BYTES = 132
MEMORY_PIECES = TRAJECTORY_MEMORY_BYTES // PIECE_BYTES  # 31
UPLOAD_PIECES = MEMORY_PIECES // 2  # 15


def point_body(cell_size) -> Body:
    """A robot that is not a drone: half the smallest cell on every axis."""
    r = 0.5 * min(float(c) for c in cell_size)
    return Body("point", r, r)


@dataclass(frozen=True)
class Margin:
    """Metres the body grows by, and where they come from."""

    localization: str | None = None  #: the system's name, or None
    tracking: float = 0.0  #: the controller's tracking error allowance
    given: float | None = None  #: one number the scenario or a flag gave; replaces the sum

    def __post_init__(self) -> None:
        if self.localization is not None and self.localization not in LOCALIZATION:
            raise InvalidInputError(
                f"unknown localization system {self.localization!r} (expected {', '.join(LOCALIZATION)})"
            )
        for what, value in (("tracking", self.tracking), ("margin", self.given)):
            if value is not None and not (_number(value) and math.isfinite(value) and 0 <= value <= MAX_METRES):
                raise InvalidInputError(f"the {what} must be a number of metres from 0 to {MAX_METRES:g}, got {value}")

    @property
    def localization_margin(self) -> float:
        return LOCALIZATION[self.localization].margin if self.localization else 0.0

    @property
    def total(self) -> float:
        """The metres the envelope grows by."""
        if self.given is not None:
            return float(self.given)
        return round(self.localization_margin + self.tracking, 6)

    @property
    def noise(self) -> float:
        """σ (metres) of the localization system this margin assumes (0 without one)."""
        return LOCALIZATION[self.localization].noise if self.localization else 0.0

    def describe(self) -> str:
        if self.given is not None:
            return f"{self.given:g} m as given"
        parts = [f"{self.localization} {self.localization_margin:g} m"] if self.localization else []
        parts += [f"tracking {self.tracking:g} m"] if self.tracking else []
        return f"{self.total:g} m (" + " + ".join(parts) + ")" if parts else "none"


@dataclass(frozen=True)
class Dynamics:
    """Limits on the robots' motion: m/s, m/s², m/s³."""

    speed: float = 1.0
    acceleration: float = 2.0
    jerk: float = 10.0

    def __post_init__(self) -> None:
        for what in ("speed", "acceleration", "jerk"):
            value = getattr(self, what)
            if not (_number(value) and math.isfinite(value) and 0 < value <= MAX_DYNAMICS):
                raise InvalidInputError(
                    f"the {what} limit must be a positive number up to {MAX_DYNAMICS:g}, got {value}"
                )


@dataclass(frozen=True)
class Fleet:
    """One model of the fleet (see the module text). ``why`` says how its defaults were
    chosen, in words for the plan file and the command line."""

    collision: str = "cell"
    body: Body = field(default_factory=lambda: Body("point", 0.5, 0.5))
    margin: Margin = field(default_factory=Margin)
    dynamics: Dynamics = field(default_factory=Dynamics)
    drones: bool = False
    why: str = ""

    def __post_init__(self) -> None:
        if self.collision not in COLLISION_MODELS:
            raise InvalidInputError(
                f"unknown collision model {self.collision!r} (expected {', '.join(COLLISION_MODELS)})"
            )

    @property
    def grown(self) -> tuple[float, float]:
        """(radius_xy, radius_z) of the displacement envelope a plan keeps clear: the body
        grown by twice the margin, since each of the two robots may be off by it."""
        m = 2 * self.margin.total
        return (round(self.body.radius_xy + m, 9), round(self.body.radius_z + m, 9))

    @property
    def envelope(self) -> tuple[float, float] | None:
        """The grown envelope under the envelope model, else None (the planners' cells)."""
        return self.grown if self.collision == "envelope" else None

    def core_envelope(self, cell_size) -> tuple | None:
        """The core's envelope argument ((cell size xyz), (radii xyz)) under the envelope
        model, else None: the one place the planners' collision value is made."""
        if self.collision != "envelope":
            return None
        rxy, rz = self.grown
        return (tuple(float(c) for c in cell_size), (rxy, rxy, rz))

    def with_collision(self, collision: str, why: str) -> Fleet:
        return replace(self, collision=collision, why=why)

    def to_json(self) -> dict:
        return {
            "collision": self.collision,
            "drones": self.drones,
            "body": {"name": self.body.name, "radius_xy": self.body.radius_xy, "radius_z": self.body.radius_z},
            "margin": {
                "localization": self.margin.localization,
                "tracking": self.margin.tracking,
                "given": self.margin.given,
                "total": self.margin.total,
            },
            "dynamics": {
                "speed": self.dynamics.speed,
                "acceleration": self.dynamics.acceleration,
                "jerk": self.dynamics.jerk,
            },
            "why": self.why,
        }


def drone_fleet(collision: str = "envelope", localization: str | None = DEFAULT_DRONE_LOCALIZATION, **kw) -> Fleet:
    """A Crazyflie fleet with the safe defaults (see the module text)."""
    margin = kw.pop("margin", None) or Margin(localization, TRACKING_ERROR_M)
    return Fleet(collision=collision, body=kw.pop("body", CRAZYFLIE), margin=margin, drones=True, **kw)


def cell_fleet(collision: str = "cell", cell_size=(1.0, 1.0, 1.0), **kw) -> Fleet:
    """A fleet of robots that are not drones, on cells of ``cell_size`` metres."""
    return Fleet(collision=collision, body=kw.pop("body", point_body(cell_size)), **kw)


def fleet_from_json(data, fail) -> Fleet:
    """The fleet of a plan file's ``fleet`` object; ``fail(problem)`` raises for the first
    bad field (the plan reader's one-line errors)."""
    if not isinstance(data, dict):
        fail("fleet must be an object")

    def part(key: str) -> dict:
        value = data.get(key)
        if not isinstance(value, dict):
            fail(f"fleet.{key} must be an object")
        return value

    body, margin, dynamics = part("body"), part("margin"), part("dynamics")
    try:
        return Fleet(
            collision=data.get("collision"),
            body=Body(str(body.get("name", "custom"))[:40], body.get("radius_xy"), body.get("radius_z")),
            margin=Margin(margin.get("localization"), margin.get("tracking", 0.0), margin.get("given")),
            dynamics=Dynamics(dynamics.get("speed"), dynamics.get("acceleration"), dynamics.get("jerk")),
            drones=_flag(data.get("drones", False), fail),
            why=str(data.get("why", ""))[:500],
        )
    except InvalidInputError as e:
        fail(f"fleet: {e}")


def _flag(value, fail) -> bool:
    if not isinstance(value, bool):
        fail(f"fleet.drones must be true or false, got {value!r}"[:120])
    return value
