"""What one run does, through the public API, and what it measures. Runs inside the
isolated child process (`isolate`); returns a flat dict of metrics (numbers, booleans,
strings), never raises for a product outcome: the child maps exceptions to a status.

Fields a solver does not report are simply absent; the table fills them with nulls.
"""

from __future__ import annotations

import json
import math
import time

import numpy as np

from ..budget import Deadline
from ..formats import load_scenario, scenario_from_movingai
from ..planning import candidate_paths
from ..planning import plan as make_plan
from ..scenario import Robot, Scenario, make_scenario


def build_scenario(run: dict) -> Scenario:
    """The run's instance. MovingAI: seed 0 is the first N rows of the scenario file (the
    literature's convention); seed k > 0 a sample of N rows drawn with seed k, in file order."""
    source = run["source"]
    if source == "scenario":
        return load_scenario(run["scenario"])
    if source == "random_room":
        from ..generate import random_room

        return random_room(int(run["room"]))
    agents, seed = int(run["agents"]), int(run["seed"])
    sc = scenario_from_movingai(run["map"], run["scen"], agents if seed == 0 else 1)
    if seed == 0:
        return sc
    from ..formats import read_3dscen, read_movingai_scen

    world = sc.world
    scen = run["scen"]
    rows = read_3dscen(scen, world)[1] if scen.lower().endswith(".3dscen") else read_movingai_scen(scen, world)
    if len(rows) < agents:
        return scenario_from_movingai(run["map"], scen, agents)  # the API's own error
    pick = np.sort(np.random.default_rng(seed).choice(len(rows), agents, replace=False))
    robots = [Robot(f"a{i}", tuple(rows[k].start), tuple(rows[k].goal), rows[k].line) for i, k in enumerate(pick)]
    return make_scenario(world, robots, source=scen, metric=False)


# Seconds of a run's limit kept back from the planner for validation and the metrics.
MARGIN_S = 0.1


def _plan(sc: Scenario, run: dict, deadline: float):
    """The run's plan: its solver and options on the scenario's fleet and request, within
    the run's limit (a ``time.monotonic()`` instant) less `MARGIN_S`."""
    options = json.loads(run["options"])
    collision = "strict" if options.pop("strict", None) else options.pop("collision", None)
    if collision is not None:
        sc = sc.with_fleet(collision=collision)
    sc = sc.with_request(solver=run["solver"], **options)
    started = time.perf_counter()
    budget = Deadline(max(0.01, deadline - time.monotonic() - MARGIN_S))
    plan = make_plan(sc, deadline=budget)
    return plan, time.perf_counter() - started


def plan_metrics(sc: Scenario, plan, planning_s: float) -> dict:
    """Quality and effort of a plan: costs, lower bounds from the robots' shortest paths
    (makespan: the longest; sum of costs: their sum), ratios, the solver's statistics."""
    shortest = candidate_paths(sc, paths=1, threads=1)
    lengths = [len(shortest.paths[n][0]) - 1 for n in sc.names]
    makespan_lb = max(lengths)
    soc_lb = sum(lengths)
    out = {
        "success": True,
        "planning_s": planning_s,
        "makespan": plan.makespan,
        "sum_of_costs": plan.sum_of_costs,
        "makespan_lb": makespan_lb,
        "soc_lb": soc_lb,
        "makespan_ratio": plan.makespan / makespan_lb if makespan_lb else math.nan,
        "soc_ratio": plan.sum_of_costs / soc_lb if soc_lb else math.nan,
    }
    stats = plan.solver
    out["first_solution_s"] = stats.get("first_plan_s", math.nan)
    out["proven_optimal"] = stats.get("proven_optimal")
    for key, value in stats.items():
        if isinstance(value, list | tuple):
            value = "+".join(map(str, value))
        if isinstance(value, bool | int | float | str):
            out[f"solver_{key}"] = value
    return out


def run_plan(run: dict, deadline: float) -> dict:
    sc = build_scenario(run)
    plan, planning_s = _plan(sc, run, deadline)
    return {"robots": len(sc.robots), **plan_metrics(sc, plan, planning_s)}


def _flight_metrics(result, success: bool, prefix: str = "sim_") -> dict:
    return {
        f"{prefix}success": success,
        f"{prefix}completion_s": result.completion_time,
        f"{prefix}min_separation_m": result.min_separation,
        f"{prefix}min_clearance": result.min_clearance,
        f"{prefix}intrusions": len(result.intrusions),
        f"{prefix}obstacle_contacts": len(result.obstacle_contacts),
        f"{prefix}collisions": len(result.intrusions) + len(result.obstacle_contacts),
        f"{prefix}distance_m": float(sum((result.distance or {}).values())),
    }


def run_simulate(run: dict, deadline: float) -> dict:
    """Plan, then fly the plan in the simulator with the run's seed as the noise seed."""
    from ..execution.sim import noise_of, simulate

    sc = build_scenario(run)
    plan, planning_s = _plan(sc, run, deadline)
    noise = noise_of(plan.fleet, None, run["noise"])  # none given: the fleet's localization
    r = simulate(plan, mode=run["mode"], noise=noise, seed=run["seed"], blocked=sc.world.blocked)
    return {"robots": len(sc.robots), **plan_metrics(sc, plan, planning_s), **_flight_metrics(r, r.completed)}


def run_compare(run: dict, deadline: float) -> dict:
    """One flight of the comparison (`paretoswarm.compare`): ``method`` plan is planned with
    the envelope collision model and flown with the waypoint protocol; ``method`` force is
    the decentralized force method on the robots' A* paths (its deciding time: those paths)."""
    from ..baselines.force import simulate_force
    from ..errors import ParetoswarmError
    from ..execution.safety import Envelope
    from ..execution.sim import noise_of, simulate

    sc = build_scenario(run)
    envelope = Envelope.body(sc.fleet)
    # No noise given: the scenario fleet's localization system (what its margin assumes),
    # the same for both methods.
    noise = noise_of(sc.fleet, None, run["noise"])
    out: dict = {"robots": len(sc.robots), "noise_m": noise}
    if run["method"] == "force":
        started = time.perf_counter()
        candidate_paths(sc, paths=1)
        out["planning_s"] = time.perf_counter() - started
        f = simulate_force(sc, noise=noise, seed=run["seed"], envelope=envelope)
        return {**out, "success": True, **_flight_metrics(f, f.success)}
    safe = sc.with_fleet(collision="envelope")
    started = time.perf_counter()
    try:
        plan, _ = _plan(safe, run, deadline)
    except ParetoswarmError as e:
        # No plan: the flight fails, as in the comparison table (a failed run, not an error).
        return {**out, "success": False, "planning_s": time.perf_counter() - started, "sim_success": False,
                "message": f"{type(e).__name__}: {e}"}  # fmt: skip
    out |= plan_metrics(safe, plan, time.perf_counter() - started)
    r = simulate(plan, noise=noise, seed=run["seed"], blocked=sc.world.blocked)
    return {**out, **_flight_metrics(r, r.completed)}


def run_sleep(run: dict, deadline: float) -> dict:
    """Test only: a run that hangs (until the hard limit kills it)."""
    while True:
        time.sleep(1.0)


def run_crash(run: dict, deadline: float) -> dict:
    """Test only: a run whose process dies without a word (as a segfault would)."""
    import os
    import signal

    os.kill(os.getpid(), signal.SIGSEGV)
    return {}


def run_alloc(run: dict, deadline: float) -> dict:
    """Test only: a run that asks for more memory than its limit."""
    hog = bytearray(int(run["memory_limit_mb"] + 256) * 1024 * 1024)
    return {"bytes": len(hog)}


KINDS = {
    "plan": run_plan,
    "simulate": run_simulate,
    "compare": run_compare,
    "_sleep": run_sleep,
    "_crash": run_crash,
    "_alloc": run_alloc,
}
