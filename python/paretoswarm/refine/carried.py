"""The flight a plan carries: what ``plan`` refines and writes into the plan file (its
``flight`` field), and what ``check`` certifies again, ``simulate --mode flight`` flies and
every export uploads (docs/flight.md, "What the plan carries").

- `attach` refines a plan within the command's deadline and returns it with its flight
  (or says in one line that the time left cannot hold it; `flight_reserve` is what a
  command keeps back for it);
- `flight_of` reads the flight a plan carries, checked against the plan's robots;
- `certify` checks it independently of how it was made: the least clearance of every pair
  (branch and bound on Bernstein bounds), the fleet's limits, free space, and that each
  robot starts and ends where the plan has it.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .._core import CLEARANCE_RESOLUTION, Grid, flight_bounds, flight_obstacle_contact
from ..budget import Deadline
from ..errors import FormatError, LimitReachedError
from ..plan import Plan
from ..scenario import Scenario
from .flight import Flight, check_flight, evaluate, refine

#: Metres a flight may end off its goal's centre (rounding of its pieces' sums).
ARRIVAL_TOLERANCE = 1e-6


#: What the refinement does to the end once it starts — the legs, the timing over the
#: passing orders, the certificate — grows as robots x robots x steps (the orders and the
#: certificate are of pairs): measured on generated rooms with a deadline too short for any
#: smoothing (which stops at the deadline and is not counted), 0.56 s for 200 drones over
#: 115 steps and 3.2 s for 500 over 124 at load 1.5 on a 2-core machine. Then the command
#: turns the flight into the plan's JSON, validates and writes it: 0.28 s and 1.2 s. The
#: constants are twice those figures (a loaded machine), seconds per robot and plan step,
#: and per robot, robot and plan step; the writing's four times (it cannot stop: on a day
#: the same machine ran 1.7-2x slower, 500 drones' plans ended 1-2 s past a 30 s limit
#: with twice), per robot and plan step:
FLIGHT_SECONDS_PER_ROBOT_STEP = 1.2e-5
FLIGHT_SECONDS_PER_PAIR_STEP = 1.9e-7
WRITE_SECONDS_PER_ROBOT_STEP = 5.0e-5
#: Share of the time limit a command keeps for the flight at least, and at most.
FLIGHT_SHARE, FLIGHT_SHARE_MAX = 0.15, 0.5


def flight_seconds(robots: int, steps: int) -> float:
    """Seconds a command needs, once it has a plan of ``robots`` over ``steps`` steps, for
    the part of its refinement that runs without stopping and for writing the flight
    (`write_seconds`)."""
    unstoppable = (FLIGHT_SECONDS_PER_ROBOT_STEP + FLIGHT_SECONDS_PER_PAIR_STEP * robots) * robots * steps
    return unstoppable + write_seconds(robots, steps)


def write_seconds(robots: int, steps: int) -> float:
    """Seconds kept from the refinement for turning its flight into the plan's JSON,
    validating and writing it."""
    return WRITE_SECONDS_PER_ROBOT_STEP * robots * steps


def flight_reserve(scenario: Scenario, limit: float | None) -> float:
    """Seconds of a ``limit`` (s; None: no limit, nothing kept) a command keeps back from the
    planner for the flight: what `flight_seconds` needs for a plan as long as the longest
    start-goal distance (in moves: no plan is shorter, and the planner's are near it on the
    generated rooms), at least `FLIGHT_SHARE` of the limit. Nothing when that is more than
    `FLIGHT_SHARE_MAX` of it: such a flight would not fit, and the planner gets the whole
    limit (the command says in one line that the flight needs more)."""
    if limit is None or math.isinf(limit):
        return 0.0
    longest = max((sum(abs(a - b) for a, b in zip(r.start, r.goal, strict=True)) for r in scenario.robots), default=0)
    need = flight_seconds(len(scenario.robots), longest + 10)
    return 0.0 if need > FLIGHT_SHARE_MAX * limit else max(FLIGHT_SHARE * limit, need)


def attach(plan: Plan, blocked: np.ndarray, deadline: Deadline | None = None) -> Plan:
    """``plan`` with its refined flight (see `refine`), made within ``deadline`` less the
    time its writing takes (`write_seconds`). Raises `LimitReachedError` at once when what
    is left of ``deadline`` cannot hold the parts of the refinement that run to the end
    and the writing (`flight_seconds`): the time limit holds for the whole command."""
    if deadline is not None and deadline.limited:
        robots, steps = len(plan.robots), plan.makespan + 1
        need = flight_seconds(robots, steps)
        if deadline.left() < need:
            raise LimitReachedError(
                f"{max(deadline.left(), 0.0):.1f} s left of the time limit, and a flight of {robots} robots "
                f"over {steps} steps needs about {need:.1f} s (a larger --time-limit gives it)"
            )
        deadline = deadline.keeping(write_seconds(robots, steps))
    flight = refine(plan, blocked, deadline=deadline)
    return dataclasses.replace(plan, flight=flight.to_json())


def flight_of(plan: Plan, source: str = "<plan>") -> Flight | None:
    """The flight ``plan`` carries (None when it carries none), read field by field; one
    `FormatError` line when it does not belong to the plan's robots."""
    if plan.flight is None:
        return None
    flight = Flight.from_json(plan.flight, f"{source}: flight")
    if flight.names != [r.name for r in plan.robots]:
        raise FormatError(source, None, "flight: its robots are not the plan's, in the plan's order")
    return flight


@dataclass(frozen=True)
class FlightCheck:
    """``clearance``: certified least clearance (units of the grown envelope) and its pair;
    ``required`` what the flight had to keep; ``limits``: certified peaks of speed,
    acceleration and jerk against the fleet's; ``wall``: (robot, time) of a first possible
    wall contact or None; ``misplaced``: robots that do not start or end where the plan has
    them."""

    clearance: float
    pair: tuple[str, str]
    required: float
    peaks: tuple[float, float, float]
    limits: tuple[float, float, float]
    wall: tuple[str, float] | None
    misplaced: list[str]

    @property
    def holds(self) -> bool:
        within = all(p <= lim * (1 + 1e-6) for p, lim in zip(self.peaks, self.limits, strict=True))
        return self.clearance >= self.required - 1e-6 and within and self.wall is None and not self.misplaced


def certify(plan: Plan, flight: Flight, blocked: np.ndarray | None) -> FlightCheck:
    """The independent certificate of ``flight`` for ``plan`` (see the module text);
    ``blocked`` None skips free space (a plan without its map). The clearance required is
    the plan's own: 1, or what its synchronized steps keep where that is less, less the
    certificate's resolution (`CLEARANCE_RESOLUTION`; `check`)."""
    from ..execution.check import check_plan

    pairs = check_plan(plan).pairs
    # the plan's own, less what the certificate resolves: a ring flies as close as the plan
    required = min(1.0, pairs[0].clearance - CLEARANCE_RESOLUTION) if pairs else 1.0
    c = check_flight(flight.pieces, plan.fleet.grown, CLEARANCE_RESOLUTION)
    args = [(0.0, [(float(d), np.asarray(cf, dtype=float).tolist()) for d, cf in p]) for p in flight.pieces]
    peaks = tuple(b[0] for b in flight_bounds(args))
    fleet = plan.fleet.dynamics
    wall = None
    if blocked is not None:
        grid_blocked = np.asarray(blocked, dtype=bool)
        if grid_blocked.ndim == 2:
            grid_blocked = grid_blocked[:, :, None]
        grid = Grid(tuple(int(d) for d in grid_blocked.shape), np.asfortranarray(grid_blocked).tobytes(order="F"))
        contact = flight_obstacle_contact(
            grid, list(plan.cell_size), list(plan.origin), args, float(plan.fleet.margin.total)
        )
        if contact is not None:
            wall = (flight.names[contact[0]], float(contact[2]))
    misplaced = []
    cell, origin = np.asarray(plan.cell_size), np.asarray(plan.origin)
    for r, robot in enumerate(plan.robots):
        ends = evaluate(flight.pieces[r], np.array([0.0, flight.arrival(r)]))
        start, goal = origin + np.asarray(robot.schedule[0]) * cell, origin + np.asarray(robot.schedule[-1]) * cell
        if np.abs(ends[0] - start).max() > ARRIVAL_TOLERANCE or np.abs(ends[1] - goal).max() > ARRIVAL_TOLERANCE:
            misplaced.append(robot.name)
    return FlightCheck(
        float(c["lower"]),
        (flight.names[c["pair"][0]], flight.names[c["pair"][1]]),
        required,
        peaks,
        (fleet.speed, fleet.acceleration, fleet.jerk),
        wall,
        misplaced,
    )
