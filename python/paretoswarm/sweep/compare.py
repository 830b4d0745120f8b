"""The coordination planner against the decentralized force method, measured:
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
import statistics
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ParetoswarmError
from ..formats import load_scenario
from ..output import atomic_path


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


def scenario_instance(path: str | Path) -> dict:
    """A scenario file as a comparison instance (checked here, so bad input fails at once)."""
    load_scenario(path)
    return {"source": "scenario", "scenario": str(Path(path).resolve())}


def room_instance(seed: int) -> dict:
    """`random_room` ``seed`` as a comparison instance."""
    return {"source": "random_room", "room": seed}


def compare(
    instances: dict[str, dict], seeds: int = 20, noise: float | None = None, time_limit: float = 60.0, workers=None
) -> list[Run]:
    """Fly every instance (`scenario_instance`, `room_instance`) with both methods, ``seeds``
    noise seeds each, at σ = ``noise`` metres (None: what each scenario's fleet flies with,
    Lighthouse for drones). Every flight is one run of the sweep engine (``compare`` kind: its own
    process, in parallel on a local Dask cluster); the plan is the same for every seed."""
    from .runner import execute
    from .spec import run_id

    runs = []
    for name, inst in instances.items():
        for seed in range(seeds):
            for method in ("plan", "force"):
                run = {"kind": "compare", "instance": name, **inst, "solver": None, "options": "{}", "seed": seed,
                       "method": method, "time_limit": time_limit, "memory_limit_mb": 4096, "threads": 1,
                       "noise": noise, "agents": None, "mode": None}  # fmt: skip
                runs.append(run | {"run_id": run_id(run)})
    rows = execute(runs, workers=workers).rows
    failed = [r for r in rows if r["status"] not in ("ok", "no_solution")]
    if failed:
        raise ParetoswarmError(f"{failed[0]['instance']}: {failed[0]['status']}: {failed[0].get('message')}")
    order = {r["run_id"]: k for k, r in enumerate(runs)}
    return [
        Run(r["instance"], r["method"], r["seed"], bool(r.get("sim_success")), int(r.get("sim_collisions") or 0),
            r.get("sim_completion_s", float("nan")), r.get("sim_distance_m") or 0.0, r["planning_s"])
        for r in sorted(rows, key=lambda r: order[r["run_id"]])
    ]  # fmt: skip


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
    from ..viz.backend import pyplot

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
