"""Start-up times of the command line and the speed of the independent validator.

Start-up: the median of 5 runs of ``paretoswarm --help``, ``--version`` and a small plan
(the fixture ``tests/fixtures/tiny.yaml``), in fresh processes, after one warm-up run that
lets Python cache the bytecode (an installed package has it precompiled).

Validator: plans of N robots x T steps that are valid (robots on their own rows of an open
map), so that every check runs to the end, under each collision model.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
REPEATS = 5


def _median_run(args: list[str]) -> float:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    cmd = [sys.executable, "-m", "paretoswarm.cli", *args]
    subprocess.run(cmd, capture_output=True, env=env, check=False)  # warm-up: bytecode cache
    times = []
    for _ in range(REPEATS):
        started = time.perf_counter()
        subprocess.run(cmd, capture_output=True, env=env, check=False)
        times.append(time.perf_counter() - started)
    return statistics.median(times)


def startup_rows() -> list[dict]:
    with tempfile.TemporaryDirectory() as tmp:
        cases = {
            "paretoswarm --help": ["--help"],
            "paretoswarm --version": ["--version"],
            "paretoswarm plan tiny.yaml": ["-q", "plan", str(ROOT / "tests/fixtures/tiny.yaml"), "-o", f"{tmp}/p.json"],
        }
        return [{"benchmark": "start-up", "case": k, "median_s": round(_median_run(v), 3)} for k, v in cases.items()]


def _row_plan(robots: int, steps: int, collision: str, radius: float):
    from paretoswarm.plan import Plan, RobotPlan

    plans = []
    for i in range(robots):
        cells = [(t, i, 0) for t in range(steps)]
        plans.append(RobotPlan(f"r{i}", cells[0], cells[-1], None, None, cells, steps - 1))
    envelope = (radius, radius) if collision == "envelope" else None
    plan = Plan(
        None, (1.0, 1.0, 1.0), (0, 0, 0), collision, steps - 1, robots * (steps - 1), 0, plans, envelope=envelope
    )
    return plan, np.zeros((steps + 1, robots, 1), dtype=bool)


def validator_rows() -> list[dict]:
    from paretoswarm.validate import validate_plan

    rows = []
    for robots, steps in ((100, 500), (1000, 500)):
        for collision in ("cell", "strict", "envelope"):
            plan, blocked = _row_plan(robots, steps, collision, 0.45)
            times = []
            for _ in range(3):
                started = time.perf_counter()
                problems = validate_plan(plan, blocked)
                times.append(time.perf_counter() - started)
            assert problems == [], problems[:1]
            rows.append(
                {
                    "benchmark": "validator",
                    "case": f"{robots} robots x {steps} steps, {collision}",
                    "median_s": round(statistics.median(times), 3),
                }
            )
    return rows


def run() -> list[dict]:
    return startup_rows() + validator_rows()


if __name__ == "__main__":
    for row in run():
        print(row)
