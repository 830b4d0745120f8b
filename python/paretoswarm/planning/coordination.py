"""The seed's method as a planner: candidate paths per robot, then the best combination's
coordination by branch and bound (seed §3.3–3.5), in the core."""

from __future__ import annotations

from .._core import coordinate
from ..budget import Deadline
from ..plan import Plan
from ..scenario import Scenario
from .document import plan_document
from .paths import candidate_paths


def plan_coordination(scenario: Scenario, solver: str, deadline: Deadline, progress, why: str) -> Plan:
    """Candidate paths (the request's number, penalty and heuristic), then the best
    combination's coordination by ``solver`` under the fleet's collision model, all within
    ``deadline``."""
    found = candidate_paths(scenario, deadline=deadline)
    names = scenario.names
    fleet = scenario.fleet
    started = deadline.elapsed()
    out = coordinate(
        scenario.world.grid,
        [found.paths[n] for n in names],
        names,
        solver=solver,
        collision=fleet.collision,
        envelope=fleet.core_envelope(scenario.world.cell_size),
        stop=deadline.stop,
        progress=progress,
    )
    elapsed = deadline.elapsed() - started
    robots = []
    for r, choice, indices, arrival in zip(
        scenario.robots, out.pop("choice"), out.pop("schedules"), out.pop("arrivals"), strict=True
    ):
        path = found.paths[r.name][choice]
        robots.append((r, path, choice, [path[i] for i in indices], arrival))
    shortest = [len(found.paths[r.name][0]) - 1 for r in scenario.robots]
    ran = "+".join(out.get("solvers_used", [])) or out.get("solver")
    return plan_document(
        scenario,
        robots,
        makespan=out.pop("makespan"),
        sum_of_costs=out.pop("sum_of_costs"),
        lower_bound=max(len(path) - 1 for _, path, *_ in robots),
        bounds=(sum(shortest), max(shortest, default=0)),
        solver={
            "name": solver,
            **out,
            "paths_per_robot": found.k,
            "penalty": found.penalty,
            "heuristic": found.heuristic,
            "time_s": round(elapsed, 6),
            "total_time_s": round(deadline.elapsed(), 6),
        },
        planner={"asked": solver if why == "asked for" else "auto", "ran": f"coordination ({ran})", "why": why},
    )
