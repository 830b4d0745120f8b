"""The MAPF planner: paths and timing together on the whole grid (LaCAM* with PIBT, then
large-neighbourhood refinement), in the core."""

from __future__ import annotations

from .._core import solve_mapf
from ..budget import Deadline
from ..plan import Plan
from ..scenario import Scenario
from .document import plan_document


def plan_mapf(scenario: Scenario, deadline: Deadline, progress, why: str) -> Plan:
    """Plan every robot on the whole grid under the fleet's collision model, seeded by the
    request's seed, its improvement minimising the request's objective, within ``deadline``."""
    fleet = scenario.fleet
    request = scenario.request

    def show(phase: str, elapsed: float, nodes: int, makespan: int | None, _soc: int | None) -> bool:
        return bool(progress(f"mapf: {phase}", nodes, makespan, deadline.elapsed()))

    started = deadline.elapsed()
    out = solve_mapf(
        scenario.world.grid,
        [r.start for r in scenario.robots],
        [r.goal for r in scenario.robots],
        collision=fleet.collision,
        envelope=fleet.core_envelope(scenario.world.cell_size),
        stop=deadline.stop,
        seed=request.seed,
        objective="soc" if request.objective == "sum_of_costs" else "makespan",
        progress=show if progress is not None else None,
    )
    elapsed = deadline.elapsed() - started
    robots = [
        (r, None, None, [tuple(c) for c in cells], arrival)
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
