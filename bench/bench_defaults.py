"""Safe defaults for drones, verified: with no flags, plan → check → simulate (every mode,
noisy seeds, the plan's own localization noise) → export crazyswarm2, on the doughnut, oval20
with 4 and 6 drones, random20 with 6 and a generated cluttered room of 50 drones; counted are
the intrusions (two bodies closer than the Crazyflie's envelope) and the wall contacts (a true
position inside an obstacle cell) of every simulated run and of the exported trajectories.

Also what each default costs: makespan and flight time under the cell model, the envelope
with no margin and the envelope grown by the default margin; and the simulator's tracking
error (true position to setpoint) under the default noise, against `fleet.TRACKING_ERROR_M`.

``python bench/bench_defaults.py [--seeds N] [--room-seeds N]`` (``make bench`` runs it with
20 seeds everywhere); tables and CSV under bench/results/ (defaults.csv, defaults_cost.csv).
"""

from __future__ import annotations

import argparse
import csv
import sys
import tempfile
from pathlib import Path

import numpy as np
import paretoswarm as ps
from paretoswarm.examples import example_path
from paretoswarm.execution.check import check_plan
from paretoswarm.execution.safety import Envelope, inside_obstacles
from paretoswarm.execution.sim import simulate
from paretoswarm.execution.trajectory import Limits, time_parametrize
from paretoswarm.export import export_plan
from paretoswarm.fleet import TRACKING_ERROR_M
from paretoswarm.generate import cluttered_room

BENCH = Path(__file__).parent
MODES = ("protocol", "trajectory", "adg")
#: Seconds between samples of the exported trajectories.
SAMPLE_S = 0.01


def cases() -> dict:
    """name: scenario, with every default (no flags)."""
    scenarios = BENCH / "scenarios"
    return {
        "doughnut": ps.load_scenario(example_path("doughnut.yaml")),
        "oval20-4": ps.load_scenario(scenarios / "oval20-4-drones.yaml"),
        "oval20-6": ps.load_scenario(scenarios / "oval20-6-drones.yaml"),
        "random20-6": ps.load_scenario(scenarios / "random20-6-drones.yaml"),
        "room-50": cluttered_room(50),
    }


def exported_positions(folder: Path, names: list[str]) -> np.ndarray:
    """(robots, samples, 3) positions of the exported crazyswarm2 trajectories, sampled
    every `SAMPLE_S` seconds (a robot's uploads one after another; held at its last point)."""
    tracks = []
    for name in names:
        pieces = []
        for upload in sorted((folder / "trajectories").glob(f"{name}_*.csv"), key=lambda p: int(p.stem.rsplit("_")[1])):
            with upload.open() as f:
                rows = list(csv.reader(f))[1:]
            pieces += [[float(x) for x in row] for row in rows]
        tracks.append(_sample(pieces))
    length = max(len(t) for t in tracks)
    return np.stack([np.vstack([t, np.repeat(t[-1:], length - len(t), axis=0)]) for t in tracks])


def _sample(pieces: list[list[float]]) -> np.ndarray:
    out = []
    for piece in pieces:
        duration, coeffs = piece[0], np.array(piece[1:25]).reshape(3, 8)
        for t in np.arange(0.0, duration, SAMPLE_S):
            out.append([np.polyval(c[::-1], t) for c in coeffs])
    return np.array(out)


def intrusions_and_contacts(positions: np.ndarray, envelope: Envelope, world) -> tuple[int, int]:
    """Pairs that come inside ``envelope`` and robots that touch an obstacle cell."""
    n = positions.shape[0]
    pairs = 0
    for a in range(n):
        for b in range(a + 1, n):
            d = (positions[a] - positions[b]) / np.asarray(envelope.radii)
            pairs += bool(np.min(np.linalg.norm(d, axis=1)) < 1.0)
    cell, origin = np.asarray(world.cell_size), np.asarray(world.origin)
    contacts = sum(bool(np.any(inside_obstacles(positions[r], world.blocked, cell, origin))) for r in range(n))
    return pairs, contacts


def verify(name: str, sc, seeds: int) -> tuple[list[dict], list[float]]:
    """Rows of the safety table (one per mode and the export) and the tracking errors."""
    plan = ps.plan(sc)
    report = check_plan(plan)
    rows, tracking = [], []

    def row(stage: str, runs: int, completed: int, intrusions: int, contacts, clearance=None, p999=None) -> dict:
        return {
            "case": name,
            "robots": len(plan.robots),
            "margin_m": plan.fleet.margin.total,
            "stage": stage,
            "runs": runs,
            "completed": completed,
            "intrusions": intrusions,
            "wall_contacts": contacts,
            "least_clearance": clearance,
            "tracking_p999_m": p999,
        }

    rows.append(row("check", 1, 1, len(report.intrusions), None, round(report.body_clearance, 3)))
    for mode in MODES:
        runs = [simulate(plan, mode=mode, seed=seed, blocked=sc.world.blocked) for seed in range(seeds)]
        tracking += [r.tracking_p999 for r in runs if mode == "trajectory"]
        rows.append(
            row(
                f"simulate {mode}",
                seeds,
                sum(r.completed for r in runs),
                sum(len(r.intrusions) for r in runs),
                sum(len(r.obstacle_contacts) for r in runs),
                round(min(r.min_clearance for r in runs), 3),
                round(max(r.tracking_p999 for r in runs), 4),
            )
        )
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "new"
        export_plan("crazyswarm2", plan, out)
        positions = exported_positions(out, [r.name for r in plan.robots])
    pairs, contacts = intrusions_and_contacts(positions, Envelope.body(plan.fleet), sc.world)
    rows.append(row("export crazyswarm2", 1, 1, pairs, contacts))
    return rows, tracking


def costs(name: str, sc) -> list[dict]:
    """Makespan and flight time of the cell model, the envelope and the envelope + margin."""
    rows = []
    variants = {
        "cell model": {"collision": "cell"},
        "envelope, no margin": {"collision": "envelope", "margin": 0.0},
        "envelope + margin (default)": {},
    }
    for what, choices in variants.items():
        try:
            plan = ps.plan(sc.with_fleet(**choices) if choices else sc)
        except ps.errors.ParetoswarmError as e:
            rows.append({"case": name, "model": what, "makespan": None, "flight_s": None, "note": str(e)[:80]})
            continue
        flight = time_parametrize(plan, Limits.of(plan.fleet)).duration
        rows.append({"case": name, "model": what, "makespan": plan.makespan, "flight_s": round(flight, 2), "note": ""})
    return rows


def run(seeds: int = 20, room_seeds: int | None = None):
    """The tables of `bench/run.py`: defaults (safety), defaults_cost, tracking."""
    safety, cost, tracking = [], [], []
    for name, sc in cases().items():
        n = room_seeds if (room_seeds is not None and name.startswith("room")) else seeds
        print(f"defaults: {name}, {n} seeds per mode", file=sys.stderr, flush=True)  # runs take minutes
        rows, errors = verify(name, sc, n)
        safety += rows
        tracking += errors
        cost += costs(name, sc)
    yield "defaults", safety
    yield "defaults_cost", cost
    p = np.array(tracking)
    yield (
        "defaults_tracking",
        [
            {
                "runs": len(p),
                "median_p999_m": round(float(np.median(p)), 4),
                "worst_p999_m": round(float(p.max()), 4),
                "TRACKING_ERROR_M": TRACKING_ERROR_M,
            }
        ],
    )


if __name__ == "__main__":
    sys.path.insert(0, str(BENCH))
    from paretoswarm.sweep.machine import machine
    from report import report
    from rich.console import Console

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--room-seeds", type=int, default=None)
    args = parser.parse_args()
    console, host = Console(width=160), machine()
    for table, rows in run(args.seeds, args.room_seeds):
        report(table, rows, console, host)
