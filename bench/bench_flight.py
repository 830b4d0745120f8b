"""From plan to flight: the measurements of the README's "From plan to flight".

1. ``uploads``: every Crazyflie export of the seed's maps (6 drones) and of a 30-agent
   MovingAI plan — pieces per upload against the firmware's 31, segments, take-off spots.
2. ``delays``: executions under random delays (speed factors 0.5-1.5x per move, stalls of up
   to 2 s with probability 0.1) of the waypoint protocol, the synchronized trajectories and
   the action dependency graph, over the seed's maps and a 100-robot MovingAI plan:
   executed against planned time, collisions (pairs inside the envelope, sampled every 20 ms;
   for the ADG also the exact held-cells check), deadlocks.
3. ``noise``: oval20 with 4 drones, planned with the envelope grown for Lighthouse and for
   Loco, flown 100 times in the noisy simulator (protocol and ADG): contacts.
4. ``doughnut``: the doughnut's executed time by protocol, synchronized trajectories and
   ADG with time-optimal (ruckig) legs, without delays.
5. ``adg_build``: building the graph of a 1,000-robot plan.

Run: ``uv run --locked python bench/run.py flight`` (writes bench/results/flight_*.csv).
``FLIGHT_RUNS`` (default 10,000) is the number of delayed executions in all.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np
import paretoswarm as ps
from instances import DATA, THESIS_DRONES, THESIS_MAPS, movingai, nearest_free, thesis
from paretoswarm.examples import example_path
from paretoswarm.execution.adg import build_adg, check_acyclic
from paretoswarm.execution.delays import run_delayed
from paretoswarm.execution.safety import Envelope
from paretoswarm.execution.sim import simulate
from paretoswarm.execution.trajectory import time_parametrize
from paretoswarm.export.flight import make_flight
from paretoswarm.export.pieces import UPLOAD_PIECES
from paretoswarm.fleet import LOCALIZATION as SYSTEMS
from paretoswarm.plan import Plan, RobotPlan
from paretoswarm.request import Request
from paretoswarm.scenario import Robot, make_scenario

SEED_MAPS = ["bump", "empty", "line_bump", "maze", "oval", "oval20", "random20", "small_maze"]
MODES = ("protocol", "trajectory", "adg")


def scaled_thesis(name: str, n: int, paths: int):
    """The thesis drones on a map of any size: their cells (given for 16x27x7) scaled to the
    map's dimensions, then moved to the nearest free cell."""
    world = ps.load_map(THESIS_MAPS / f"{name}.map")
    if tuple(world.dims) == (16, 27, 7):
        return thesis(name, n, paths, collision="cell")
    scale = (np.array(world.dims) - 1) / np.array([15, 26, 6])
    robots, starts, goals = [], set(), set()
    for k, (s, g) in enumerate(THESIS_DRONES[:n]):
        s = nearest_free(world, tuple(int(v) for v in np.rint(np.array(s) * scale)), starts)
        g = nearest_free(world, tuple(int(v) for v in np.rint(np.array(g) * scale)), goals)
        starts.add(s)
        goals.add(g)
        robots.append(Robot(f"d{k}", s, g))
    source = str(THESIS_MAPS / f"{name}.map")
    return make_scenario(world, robots, request=Request(paths=paths), source=source, collision="cell")


def seed_plans() -> dict[str, Plan]:
    """The doughnut and every thesis map with 6 drones (maps that do not plan are skipped and
    listed)."""
    plans = {"doughnut 4": ps.plan(ps.load_scenario(example_path("doughnut.yaml")))}
    for name in SEED_MAPS:
        if not (THESIS_MAPS / f"{name}.map").exists():
            continue
        try:
            plans[f"{name} 6"] = ps.plan(scaled_thesis(name, 6, 4), time_limit=60)
        except (ps.ParetoswarmError, ValueError) as e:  # ValueError: the drones do not fit the map
            print(f"skipped {name} 6 drones: {e}")
    return plans


def movingai_plan(*agents: int, maps=("random-32-32-20", "empty-32-32")) -> tuple[str, Plan] | None:
    """A MovingAI plan of the first of ``agents`` robot counts that plans (prioritized
    planning over 8 candidate paths, a minute at most per try); failures are printed."""
    for n in agents:
        for map_name in maps:
            if not (DATA / "movingai" / f"{map_name}.map").exists():
                continue
            try:
                return f"{map_name} {n}", ps.plan(movingai(map_name, n, 8), solver="pp", time_limit=60)
            except ps.ParetoswarmError as e:
                print(f"{map_name} {n} agents: {e}")
    return None


def uploads(plans: dict[str, Plan]) -> list[dict]:
    rows = []
    for name, plan in plans.items():
        started = time.perf_counter()
        flight = make_flight(plan)
        traj = time_parametrize(plan)
        spots = flight.ground.spots
        rows.append(
            {
                "plan": name,
                "pieces_per_step_max": max(len(traj.pieces(n)) for n in traj.names),
                "pieces_per_upload_max": max(len(p) for u in flight.uploads for p in u.pieces),
                "uploads": len(flight.uploads),
                "upload_limit": UPLOAD_PIECES,  # half the firmware's 31: the next is written while one flies
                "distinct_spots": len({tuple(s) for s in spots.round(6)}) == len(spots),
                "export_s": round(time.perf_counter() - started, 2),
            }
        )
    return rows


def delays(plans: dict[str, Plan], total: int) -> list[dict]:
    """``total`` executions, split evenly over plans and modes (the big plan gets a tenth of
    its share: one run there costs what a hundred small ones do)."""
    weights = {n: (0.1 if len(p.robots) > 20 else 1.0) for n, p in plans.items()}
    scale = total / (len(MODES) * sum(weights.values()))
    rows = []
    for name, plan in plans.items():
        runs = max(1, round(scale * weights[name]))
        adg = build_adg(plan)
        for mode in MODES:
            if mode == "adg":
                try:
                    check_acyclic(adg)
                except ps.InvalidInputError as e:
                    rows.append({"plan": name, "mode": mode, "runs": 0, "planned_s": f"refused: {e}"})
                    continue
            rng = np.random.default_rng(7)
            results = [run_delayed(plan, mode, rng, adg=adg if mode == "adg" else None) for _ in range(runs)]
            executed = np.array([r.executed for r in results])
            rows.append(
                {
                    "plan": name,
                    "mode": mode,
                    "runs": runs,
                    "planned_s": round(results[0].planned, 2),
                    "executed_mean_s": round(float(np.mean(executed[np.isfinite(executed)])), 2),
                    "executed_p95_s": round(float(np.percentile(executed[np.isfinite(executed)], 95)), 2),
                    "runs_with_collision": sum(r.collisions > 0 for r in results),
                    "held_cell_conflicts": sum(r.held_conflicts for r in results) if mode == "adg" else "",
                    "deadlocks": sum(r.deadlock for r in results),
                }
            )
            print(rows[-1], flush=True)
    return rows


def noise(runs: int = 100) -> list[dict]:
    rows = []
    if not (THESIS_MAPS / "oval20.map").exists():
        return rows
    base = thesis("oval20", 4, 4, collision="cell")
    blocked = base.world.blocked
    for system in ("lighthouse", "loco"):
        scenario = base.with_fleet(collision="envelope", localization=system)
        try:
            plan = ps.plan(scenario)
        except ps.ParetoswarmError as e:
            rows.append(
                {
                    "system": system,
                    "mode": "-",
                    "runs": 0,
                    "noise_m": SYSTEMS[system].noise,
                    "margin_m": f"refused: {e}",
                }
            )
            continue
        margin = plan.solver["margin"]
        envelope = Envelope(plan.envelope[0] - margin, plan.envelope[1] - margin)
        for mode in ("protocol", "adg"):
            results = [
                simulate(plan, mode=mode, noise=SYSTEMS[system].noise, seed=s, envelope=envelope, blocked=blocked)
                for s in range(runs)
            ]
            rows.append(
                {
                    "system": system,
                    "mode": mode,
                    "runs": runs,
                    "noise_m": SYSTEMS[system].noise,
                    "margin_m": margin,
                    "runs_with_contact": sum(bool(r.intrusions or r.obstacle_contacts) for r in results),
                    "completed": sum(r.completed for r in results),
                    "time_mean_s": round(float(np.mean([r.completion_time for r in results])), 2),
                }
            )
            print(rows[-1], flush=True)
    return rows


def doughnut() -> list[dict]:
    plan = ps.plan(ps.load_scenario(example_path("doughnut.yaml")))
    from paretoswarm.execution.delays import Delays

    still = Delays(1.0, 1.0, 0.0, 0.0)
    rows = []
    for mode in MODES:
        run = run_delayed(plan, mode, np.random.default_rng(0), delays=still)
        pd = simulate(plan, mode=mode, noise=0.0)
        rows.append(
            {
                "mode": mode,
                "kinematic_s": round(run.executed, 2),
                "simulated_s": round(pd.completion_time, 2),
                "target_s": 12.0 if mode == "adg" else "",
            }
        )
    return rows


def conveyor(robots: int = 1000, steps: int = 100) -> Plan:
    """``robots`` on a ring of 2·robots cells, all moving forward one cell a step, each
    waiting a step at random (when the one ahead of it waits too, never closer than one
    cell): a plan where every cell is visited by many robots in turn."""
    rng = np.random.default_rng(0)
    ring = 2 * robots
    side = ring // 4
    position = np.arange(0, ring, 2)
    history = [position.copy()]
    for _ in range(steps):
        moving = rng.random(robots) < 0.8
        ahead = np.roll(position, -1)
        gap = (ahead - position) % ring
        new = np.where(moving & (gap > 1), (position + 1) % ring, position)
        position = new
        history.append(position.copy())

    def cell(k: int) -> tuple[int, int, int]:
        edge, offset = divmod(int(k), side)
        return [(offset, 0, 0), (side, offset, 0), (side - offset, side, 0), (0, side - offset, 0)][edge]

    plans = []
    for r in range(robots):
        schedule = [cell(h[r]) for h in history]
        plans.append(RobotPlan(f"r{r}", schedule[0], schedule[-1], list(dict.fromkeys(schedule)), 0, schedule, steps))
    return Plan(None, (1.0, 1.0, 1.0), (0.0, 0.0, 0.0), "cell", steps, robots * steps, steps, plans)


def adg_build() -> list[dict]:
    rows = []
    for n in (100, 1000):
        plan = conveyor(n)
        best = np.inf
        for _ in range(3):
            started = time.perf_counter()
            adg = build_adg(plan)
            best = min(best, time.perf_counter() - started)
        rows.append({"robots": n, "moves": adg.moves, "dependencies": len(adg.edges), "build_s": round(best, 3)})
    return rows


def run():
    """The tables, one at a time (each is written as soon as it is measured)."""
    total = int(os.environ.get("FLIGHT_RUNS", "10000"))
    yield "flight_build", adg_build()
    yield "flight_doughnut", doughnut()
    plans = seed_plans()
    small = dict(plans)
    big = movingai_plan(30)
    if big:
        small[big[0]] = big[1]
    yield "flight_uploads", uploads(small)
    yield "flight_noise", noise()
    given = os.environ.get("FLIGHT_BIG_PLAN")  # a plan file of ~100 robots, e.g. from the MAPF planner
    hundred = (f"{Path(given).stem}", Plan.load(given)) if given else movingai_plan(100, 80, 60, maps=("empty-32-32",))
    if hundred:
        plans[hundred[0]] = hundred[1]
    yield "flight_delays", delays(plans, total)


def run_envelope(runs: int = 100):
    """The delay table for envelope-model plans of the 3D seed maps (their 0.2 x 0.231 x
    0.167 m cells are smaller than the Crazyflie's envelope, so cell-model plans of them
    come inside it even when flown exactly on time)."""
    plans = {}
    for name in ("oval20", "random20"):
        if (THESIS_MAPS / f"{name}.map").exists():
            scenario = thesis(name, 6, 4, collision="envelope")
            plans[f"{name} 6 envelope"] = ps.plan(scenario, time_limit=60)
    yield "flight_delays_envelope", delays(plans, runs * len(MODES) * len(plans))
