"""The coordination planner against the decentralized force method, measured (issue #6):
``paretoswarm compare SCENARIO... [--random-rooms K] --seeds 20``.

Every scenario is flown by both methods in the same simulator conditions — the same speed
and acceleration limits, the same position noise and seeds, the same envelope — and the
same metrics are counted: success (every robot at its goal within the time limit),
collisions (a pair inside the envelope, or a robot inside an obstacle cell), completion
time, distance flown, and the time spent deciding before take-off (the planner's search;
for the force method its robots' A* paths). The plan is made with the envelope collision
model (the envelope the metric counts) and flown with the seed's waypoint protocol.
"""

from __future__ import annotations

import csv
import dataclasses
import statistics
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import errors
from .api import candidate_paths
from .api import plan as make_plan
from .force import simulate_force
from .output import atomic_path
from .safety import Envelope
from .scenario import PlannerOptions, Robot, Scenario, check_robots
from .sim import simulate
from .world import World


@dataclass(frozen=True)
class Run:
    scenario: str
    method: str
    seed: int
    success: bool
    collisions: int
    completion_time: float
    distance: float
    planning_time: float


def random_room(seed: int, robots: int = 5, dims=(10, 10, 4), density: float = 0.12) -> Scenario:
    """A random 3D room (0.3 m cells, obstacles at ``density``) with ``robots`` drones
    between random distinct free cells of its largest component."""
    rng = np.random.default_rng(seed)
    for _ in range(100):
        world = World(rng.random(dims) < density, cell_size=(0.3, 0.3, 0.3), source=f"random room {seed}")
        labels, sizes = world.components
        if not sizes:
            continue
        cells = np.argwhere(labels == int(np.argmax(sizes)))
        if len(cells) < 2 * robots:
            continue
        pick = rng.permutation(len(cells))
        starts, goals = cells[pick[:robots]], cells[pick[robots : 2 * robots]]
        rs = [
            Robot(f"d{k}", tuple(map(int, s)), tuple(map(int, g)))
            for k, (s, g) in enumerate(zip(starts, goals, strict=True))
        ]
        check_robots(world, rs)
        return Scenario(world, rs, PlannerOptions(paths=4, time_limit=20), source=f"random room {seed}")
    raise errors.InvalidInputError(f"could not draw a random room with seed {seed}")


def compare(scenarios: dict[str, Scenario], seeds: int = 20, noise: float = 0.1) -> list[Run]:
    """Fly every scenario with both methods, ``seeds`` noise seeds each."""
    runs = []
    envelope = Envelope()
    for name, sc in scenarios.items():
        envelope = Envelope(sc.collision.radius_xy, sc.collision.radius_z)
        t0 = time.perf_counter()
        try:
            # Planned with the envelope model, the one that keeps the metric's envelope.
            safe = sc.collision.model_copy(update={"model": "envelope"})
            plan = make_plan(dataclasses.replace(sc, collision=safe))
            plan_time = time.perf_counter() - t0
        except errors.ParetoswarmError:
            plan, plan_time = None, time.perf_counter() - t0
        t0 = time.perf_counter()
        candidate_paths(sc, paths=1)
        force_time = time.perf_counter() - t0
        for seed in range(seeds):
            if plan is None:
                runs.append(Run(name, "plan", seed, False, 0, float("nan"), 0.0, plan_time))
            else:
                r = simulate(plan, noise=noise, seed=seed, envelope=envelope, blocked=sc.world.blocked)
                bad = len(r.intrusions) + len(r.obstacle_contacts)
                distance = sum(r.distance.values())
                runs.append(Run(name, "plan", seed, r.completed, bad, r.completion_time, distance, plan_time))
            f = simulate_force(sc, noise=noise, seed=seed, envelope=envelope)
            bad = len(f.intrusions) + len(f.obstacle_contacts)
            distance = sum(f.distance.values())
            runs.append(Run(name, "force", seed, f.success, bad, f.completion_time, distance, force_time))
    return runs


def summary(runs: list[Run]) -> list[dict]:
    """Per scenario and method: success rate, runs with a collision, mean collisions,
    median completion time of the successful runs, median distance, planning time."""
    rows = []
    keys = sorted({(r.scenario, r.method) for r in runs}, key=lambda k: (k[0], k[1] != "plan"))
    for scenario, method in keys:
        group = [r for r in runs if r.scenario == scenario and r.method == method]
        ok = [r.completion_time for r in group if r.success]
        rows.append(
            {
                "scenario": scenario,
                "method": method,
                "runs": len(group),
                "success": round(sum(r.success for r in group) / len(group), 3),
                "runs_with_collision": round(sum(r.collisions > 0 for r in group) / len(group), 3),
                "collisions_per_run": round(statistics.mean(r.collisions for r in group), 2),
                "completion_s": round(statistics.median(ok), 2) if ok else None,
                "distance_m": round(statistics.median(r.distance for r in group), 2),
                "planning_s": round(group[0].planning_time, 4),
            }
        )
    return rows


def write_csv(rows: list[dict], path: str | Path) -> Path:
    path = Path(path)
    with atomic_path(path) as tmp, tmp.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    return path


def plot_summary(rows: list[dict], path: str | Path) -> Path:
    """Bars per scenario of success rate, runs with a collision and completion time."""
    from .viz.backend import pyplot

    plt = pyplot()
    scenarios = list(dict.fromkeys(r["scenario"] for r in rows))
    fig, axes = plt.subplots(1, 3, figsize=(4 + 1.2 * len(scenarios) * 3, 4), dpi=100)
    x = np.arange(len(scenarios))
    for ax, key, title in zip(
        axes,
        ("success", "runs_with_collision", "completion_s"),
        ("success rate", "runs with a collision", "completion time (s)"),
        strict=True,
    ):
        for k, method in enumerate(("plan", "force")):
            values = [
                next((r[key] or 0 for r in rows if r["scenario"] == s and r["method"] == method), 0) for s in scenarios
            ]
            ax.bar(x + (k - 0.5) * 0.4, values, width=0.4, label=method)
        ax.set_xticks(x, scenarios, rotation=30, ha="right", fontsize=8)
        ax.set_title(title)
    axes[0].legend()
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, bbox_inches="tight")
    plt.close(fig)
    return path
