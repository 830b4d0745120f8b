"""The MAPF planner: paths and timing together on the whole grid (LaCAM* with PIBT, then
large-neighbourhood refinement), in the core.

The core's search stops early enough for what follows it within the command's deadline:
turning the plan into Python data, the independent validator and writing the file, all
in proportion to the plan's cells (robots x steps). How long a cell takes is measured when
the planner starts (`seconds_per_cell`: a few milliseconds of the same kinds of work), so
that on a loaded machine the search leaves more time; once the search knows its plan's
makespan (its progress reports), it stops when the time left — with what the planner kept
back for finishing before the plan's size was known — would not cover that plan. On
warehouse-20-40-10-2-2 the finishing of 10,000 robots x 485 steps takes about 4 s (2 cores,
load 7), the validator about half of it."""

from __future__ import annotations

import json
import time

import numpy as np

from .._core import solve_mapf
from ..budget import Deadline
from ..errors import LimitReachedError
from ..jsonfast import collector_paused
from ..plan import Plan
from ..scenario import Scenario
from .document import plan_document

#: Robot-steps of the measuring workload (about 2 ms on an idle core).
PROBE_CELLS = 2_000
#: What the work after the search costs per robot-step, as a multiple of the measuring
#: workload's cost per cell. Measured on warehouse-20-40-10-2-2 (474-485 steps; 2 cores at
#: load 7, the probe at 0.32 us a cell): the document, the validator, the table and the
#: file took 2.7 times the probe's time per cell for 10,000 robots (4.2 s), 2.9 for 2,000,
#: 4.4 for 1,000 (fixed costs, which `planner.finishing_reserve` covers too). It was 15
#: while the file was written by the standard library and the validator stacked every
#: robot's row anew per window of steps.
FINISHING_FACTOR = 5.0
#: Seconds a command may end past its time limit (the product's promise).
LIMIT_SLACK_S = 0.5


def seconds_per_cell() -> float:
    """Seconds one robot-step of a plan takes now through a conversion, an array and JSON
    text, the kinds of work after the search (the best of three tries)."""
    cells = [(k % 97, k % 89, k % 7) for k in range(PROBE_CELLS)]
    best = float("inf")
    for _ in range(3):
        t = time.perf_counter()
        rows = [tuple(c) for c in cells]
        np.asarray(rows, dtype=np.int64)
        json.dumps([list(c) for c in rows], separators=(",", ":"))
        best = min(best, time.perf_counter() - t)
    return best / PROBE_CELLS


def finishing_seconds(robots: int, makespan: int, per_cell: float) -> float:
    """Seconds the work after the search is expected to take for a plan of ``robots``
    schedules of ``makespan`` + 1 steps."""
    return FINISHING_FACTOR * per_cell * robots * (makespan + 1)


def refuse_if_too_late(deadline: Deadline, kept: float, robots: int, makespan: int, per_cell: float) -> None:
    """`LimitReachedError` when the plan the search returned came so late, or is so long,
    that finishing it would end the command more than `LIMIT_SLACK_S` past its limit (a
    first plan found near the deadline with a makespan of thousands of steps: the search
    stops at once, but the plan's millions of robot-steps must still be checked and
    written). Not asked of a search its caller stopped (Ctrl-C asks for the best so far)."""
    if not deadline.limited:
        return
    need = finishing_seconds(robots, makespan, per_cell)
    left = deadline.left() + kept
    if need > left + LIMIT_SLACK_S:
        raise LimitReachedError(
            f"the best plan was found {deadline.elapsed():.1f} s in, and checking and writing its "
            f"{robots * (makespan + 1):,} robot-steps needs about {need:.1f} s, more than the {left:.1f} s the time "
            "limit leaves (a larger --time-limit gives it)"
        )


def plan_mapf(scenario: Scenario, deadline: Deadline, progress, why: str, kept: float = 0.0) -> Plan:
    """Plan every robot on the whole grid under the fleet's collision model, seeded by the
    request's seed, its improvement minimising the request's objective, within ``deadline``;
    ``kept``: seconds after ``deadline`` the caller keeps for finishing the plan (set aside
    before the plan's size is known: part of the finishing estimate, not more of it)."""
    fleet = scenario.fleet
    request = scenario.request
    robots = len(scenario.robots)
    per_cell = seconds_per_cell() if deadline.limited else 0.0

    out_of_time = []  # set when the search is stopped for the finishing (its cancel is not the caller's)

    def show(phase: str, elapsed: float, nodes: int, makespan: int | None, _soc: int | None) -> bool:
        if makespan is not None and deadline.left() + kept < finishing_seconds(robots, makespan, per_cell):
            out_of_time.append(makespan)
            return True  # the rest of the time is the plan's: stop with the best so far
        return progress is not None and bool(progress(f"mapf: {phase}", nodes, makespan, deadline.elapsed()))

    started = deadline.elapsed()
    # The plan comes back as millions of (x, y, z) tuples (the schedules as they are kept),
    # none in a cycle: the cyclic collector would traverse them again and again meanwhile.
    with collector_paused():
        out = solve_mapf(
            scenario.world.grid,
            [r.start for r in scenario.robots],
            [r.goal for r in scenario.robots],
            collision=fleet.collision,
            envelope=fleet.core_envelope(scenario.world.cell_size),
            stop=deadline.stop,
            seed=request.seed,
            objective="soc" if request.objective == "sum_of_costs" else "makespan",
            progress=show if progress is not None or deadline.limited else None,
        )
    elapsed = deadline.elapsed() - started
    if out_of_time or not deadline.cancelled:
        refuse_if_too_late(deadline, kept, robots, out["makespan"], per_cell)
    robots = [
        (r, None, None, cells, arrival)
        for r, cells, arrival in zip(scenario.robots, out["cells"], out["arrivals"], strict=True)
    ]
    stats = dict(out["stats"])
    return plan_document(
        scenario,
        robots,
        makespan=out["makespan"],
        sum_of_costs=out["sum_of_costs"],
        lower_bound=out["lower_bound_max"],
        bounds=(out["lower_bound_sum"], out["lower_bound_max"]),
        solver={
            "name": "mapf",
            **stats,
            "first_plan_s": stats.get("first_solution_s"),
            "proven_optimal": bool(stats.get("makespan_optimal")),
            "seed": request.seed,
            "time_s": round(elapsed, 6),
            "total_time_s": round(deadline.elapsed(), 6),
        },
        planner={"asked": "mapf" if why == "asked for" else "auto", "ran": "mapf (LaCAM* + PIBT)", "why": why},
    )
