"""The plan document of a planner's result, and the checks every plan passes before it
leaves the planning package: the independent validator under the plan's collision model,
and the walls against the body grown by the fleet's margin."""

from __future__ import annotations

from pathlib import Path

from ..plan import Plan, RobotPlan
from ..scenario import Robot, Scenario
from ..validate import validate_plan
from .walls import check_walls


def plan_document(
    scenario: Scenario,
    robots: list[tuple[Robot, list | None, int | None, list, int]],
    *,
    makespan: int,
    sum_of_costs: int,
    lower_bound: int,
    solver: dict,
    planner: dict,
    bounds: tuple[int | None, int | None],
    objective: str | None = None,
) -> Plan:
    """The plan of ``robots`` as (robot, path or None, path index or None, schedule,
    arrival), carrying the scenario's fleet and request."""
    source = scenario.world.source
    request = scenario.request
    return Plan(
        map=str(Path(source).resolve()) if source else None,
        cell_size=scenario.world.cell_size,
        origin=scenario.world.origin,
        fleet=scenario.fleet,
        makespan=makespan,
        sum_of_costs=sum_of_costs,
        lower_bound=lower_bound,
        robots=[
            RobotPlan(r.name, r.start, r.goal, path, index, schedule, arrival)
            for r, path, index, schedule, arrival in robots
        ],
        solver=solver,
        objective=objective or ("sum_of_costs" if request.objective == "sum_of_costs" else "makespan"),
        lower_bound_sum=bounds[0],
        lower_bound_makespan=bounds[1],
        planner=planner,
        request=request,
    )


def require_valid(plan: Plan, scenario: Scenario, what: str = "the plan") -> None:
    """Refuse a plan whose cells next to a wall cannot hold the grown body (NoSolutionError,
    naming the passage), and raise an internal error for one the validator rejects."""
    if plan.margin > 0:
        check_walls(plan, scenario.world.blocked, plan.margin)
    problems = validate_plan(plan, scenario.world.blocked)
    if problems:
        raise RuntimeError(f"internal error: {what} is not a valid plan: {problems[0]}")
