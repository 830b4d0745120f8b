"""`plan`: a scenario in, a validated plan out — the planner its request names (``auto``
chooses), then the Pareto point it asks for, within one deadline.

``auto`` uses the fixed-path coordination (the seed's method) for fleets of at most
`AUTO_COORDINATION_MAX_ROBOTS` robots, where it is exact for its paths and takes
milliseconds, and the MAPF planner beyond, where the joint state space of the interacting
groups outgrows it while the MAPF planner's first plan stays fast; and it turns to the
MAPF planner wherever the fixed paths admit no coordination in `AUTO_COORDINATION_SHARE`
of the time.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

from ..budget import Deadline
from ..errors import LimitReachedError, NoSolutionError
from ..front import Front
from ..plan import Plan
from ..request import COORDINATION_SOLVERS
from ..scenario import Scenario
from .coordination import plan_coordination
from .document import require_valid
from .mapf import plan_mapf
from .pareto import DEFAULT_MAX_POINTS, chosen_point, front_of_plan, pareto_optimal_retime

AUTO_COORDINATION_MAX_ROBOTS = 16
#: Share of a front's time the planner may use to choose the paths (when it must plan).
FRONT_PLAN_SHARE = 0.3
AUTO_COORDINATION_SHARE = 0.5
#: Share of the time left that the Pareto step after a fixed-path plan may take, and at
#: most this many seconds: it refines a plan already found, it must not dominate the run.
#: Measured on the seed's maps (bench/bench_seed_hard.py, 4–16 drones, both collision
#: models): every retime that proved or improved anything did so within 0.15 s; those
#: still searching at 0.3 s ran to any cap (1 s tried) without a better plan.
PARETO_SHARE = 0.2
PARETO_MAX_S = 0.3

#: progress(phase, evaluated, best_makespan_or_None, elapsed_s) -> stop?
ProgressFn = Callable[[str, int, int | None, float], bool]


def finishing_reserve(robots: int, deadline: Deadline) -> float:
    """Seconds kept back from the searches for what follows them within the deadline:
    turning the plan into Python data, the independent validator and writing the file
    (measured: about 1 s for 1,000 robots on a 450-step plan); at most a quarter of the
    limit."""
    if not deadline.limited:
        return 0.0
    return min(0.15 + 0.001 * robots, 0.25 * deadline.seconds)


def plan(
    scenario: Scenario,
    deadline: Deadline | None = None,
    progress: ProgressFn | None = None,
    *,
    choose: bool = True,
    after_first: float = 0.0,
    **request_options,
) -> Plan:
    """Plan ``scenario`` under its fleet and request and return a plan that passed the
    independent validator. ``request_options`` (e.g. ``solver="exact"``) are a shorthand
    for ``scenario.with_request(...)``.

    The request's ``solver``: ``auto`` (see the module text); ``exact``, ``lg``, ``lg2``,
    ``pp``, the seed's coordination solvers (candidate paths per robot, the best
    combination by branch and bound); ``mapf``, LaCAM* with PIBT on the whole grid. The
    plan's ``planner`` field says what was asked, what ran and why.

    ``deadline`` (default: the request's time limit from now) holds for the whole call,
    candidate paths, distance tables and validation included; at it the best plan so far is
    returned, or `LimitReachedError` raised when there is none. ``after_first``: seconds at
    the end of ``deadline`` that the search leaves, once it has a plan, for what the caller
    does next (the refined flight); a first plan may use them, as a plan without its
    flight is worth more than none.

    The request's objective: ``makespan`` (the default), ``sum_of_costs`` or
    ``lexicographic``; its ``priority`` and ``weights`` choose among the trade-offs instead.
    With ``choose``, a fixed-path plan is moved to that point of the Pareto front of its
    paths' coordinations; with ``makespan`` it is the coordination of least sum of arrivals
    among those of minimal makespan, so no coordination of these paths dominates it
    (``solver.pareto_optimal``: "true", or "unknown" where the exact search did not finish).
    The MAPF planner's improvement minimises the objective (makespan or sum); a priority,
    weights or the lexicographic objective choose the point on its routes' front.

    ``progress(phase, evaluated, best_makespan_or_None, elapsed_s)`` is called when the first
    plan is found and about every 0.1 s during a long search; returning True stops it with
    the best plan so far."""
    if request_options:
        scenario = scenario.with_request(**request_options)
    request = scenario.request
    deadline = deadline or Deadline(request.time_limit)
    n = len(scenario.robots)
    kept = finishing_reserve(n, deadline)
    work = deadline.keeping(kept)
    result = _search(scenario, work, leaving(after_first, work, progress), kept)
    if choose:
        result = _pareto_step(scenario, result, work.keeping(after_first))
    require_valid(result, scenario)
    return result


def leaving(seconds: float, work: Deadline, progress: ProgressFn | None) -> ProgressFn | None:
    """``progress`` that also stops the search once it has a plan and at most ``seconds``
    of ``work`` are left (``progress`` itself without such seconds)."""
    if seconds <= 0 or not work.limited:
        return progress

    def stop_with_a_plan(phase: str, evaluated: int, best: int | None, elapsed: float) -> bool:
        if best is not None and work.left() <= seconds:
            return True
        return progress is not None and bool(progress(phase, evaluated, best, elapsed))

    return stop_with_a_plan


def _search(scenario: Scenario, work: Deadline, progress, kept: float = 0.0) -> Plan:
    """The planner the request names, or ``auto``'s choice; ``kept``: the seconds after
    ``work`` kept for finishing the plan."""
    solver = scenario.request.solver
    n = len(scenario.robots)
    if solver == "mapf":
        return plan_mapf(scenario, work, progress, "asked for", kept)
    if solver in COORDINATION_SOLVERS:
        return plan_coordination(scenario, solver, work, progress, "asked for")
    if n > AUTO_COORDINATION_MAX_ROBOTS:
        why = f"{n} robots: more than {AUTO_COORDINATION_MAX_ROBOTS}, the MAPF planner's size"
        return plan_mapf(scenario, work, progress, why, kept)
    why = f"{n} robots: at most {AUTO_COORDINATION_MAX_ROBOTS}, the fixed-path coordination's size"
    try:
        return plan_coordination(scenario, "auto", work.share(AUTO_COORDINATION_SHARE), progress, why)
    except (NoSolutionError, LimitReachedError) as failed:
        if work.cancelled:
            raise
        why = f"the fixed paths gave no plan ({failed}); the MAPF planner searches the whole grid"
        try:
            return plan_mapf(scenario, work, progress, why, kept)
        except NoSolutionError as none:
            raise NoSolutionError(f"{failed}; and over the whole grid: {none}") from None


def _pareto_step(scenario: Scenario, result: Plan, work: Deadline) -> Plan:
    """The plan moved to the Pareto point its request asks for (see `plan`)."""
    request = scenario.request
    fixed = all(r.path is not None for r in result.robots)
    if (
        request.priority
        or request.weights
        or request.objective == "lexicographic"
        or (fixed and request.objective == "sum_of_costs")
    ):
        return chosen_point(scenario, result, work)
    if not fixed:  # the MAPF planner minimised the objective itself
        return dataclasses.replace(result, solver={**result.solver, "pareto_optimal": "unknown"})
    retimed = pareto_optimal_retime(scenario, result, work.share(PARETO_SHARE).at_most(PARETO_MAX_S))
    return dataclasses.replace(
        retimed,
        solver={**retimed.solver, "pareto_optimal": _tri(retimed.solver.get("pareto_optimal"))},
        planner=result.planner,
        objective=result.objective,
        lower_bound_sum=result.lower_bound_sum,
        lower_bound_makespan=result.lower_bound_makespan,
    )


def _tri(value) -> str:
    """``pareto_optimal`` as one of "true", "false", "unknown" (one type in every plan, so
    tables of many plans keep one column type)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    return value if value in ("true", "false", "unknown") else "unknown"


def pareto_front(
    scenario: Scenario,
    *,
    deadline: Deadline | None = None,
    max_points: int = DEFAULT_MAX_POINTS,
    over_combinations: bool = False,
    backing_up: bool = True,
    planned: Plan | None = None,
) -> Front:
    """The Pareto front of arrival vectors of ``scenario`` under its fleet and request, on
    the paths of ``planned`` or, without one, of the plan its request makes (with at most
    `FRONT_PLAN_SHARE` of the time): see `pareto.front_of_plan`."""
    deadline = deadline or Deadline(scenario.request.time_limit)
    started = deadline.elapsed()
    if planned is None:
        planned = plan(scenario, deadline=deadline.share(FRONT_PLAN_SHARE), choose=False)
    return front_of_plan(
        scenario,
        planned,
        deadline,
        max_points=max_points,
        over_combinations=over_combinations,
        backing_up=backing_up,
        plan_s=deadline.elapsed() - started,
    )
