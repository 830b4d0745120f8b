"""Start-up times of the command line, the speed of the independent validator, and whole
commands on a large plan (table ``reading``).

Start-up: the median of 5 runs of ``paretoswarm --help``, ``--version`` and a small plan
(the fixture ``tests/fixtures/tiny.yaml``), in fresh processes, after one warm-up run that
lets Python cache the bytecode (an installed package has it precompiled).

Validator: plans of N robots x T steps that are valid (robots on their own rows of an open
map), so that every check runs to the end, under each collision model.

Reading: ``view`` and ``validate`` of the planner's own plan of 2,000 robots on the
warehouse map of tests/data (``plan --solver mapf``, made once), and ``pareto
--over-combinations --time-limit 2``: median of 3 fresh processes, wall and CPU seconds (the
machine is shared: CPU seconds are the steadier figure), peak memory, and the load.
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
    from paretoswarm.fleet import Body, Fleet, Margin
    from paretoswarm.plan import Plan, RobotPlan

    plans = []
    for i in range(robots):
        cells = [(t, i, 0) for t in range(steps)]
        plans.append(RobotPlan(f"r{i}", cells[0], cells[-1], None, None, cells, steps - 1))
    fleet = (
        Fleet("envelope", Body("custom", radius, radius), Margin(), drones=True)
        if collision == "envelope"
        else collision
    )
    plan = Plan(None, (1.0, 1.0, 1.0), (0, 0, 0), fleet, steps - 1, robots * (steps - 1), 0, plans)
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


WAREHOUSE = ROOT / "tests" / "data" / "movingai"
READ_REPEATS = 3


def _measured(cmd: list[str]) -> tuple[float, float, float]:
    """One fresh process of ``cmd``: wall seconds, CPU seconds (user + system), peak MB."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    started = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - started
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode not in (0, 3):
        raise RuntimeError(f"{' '.join(cmd)} exited {proc.returncode}")
    return wall, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024


def _reading_row(case: str, args: list[str]) -> dict:
    cmd = [sys.executable, "-m", "paretoswarm.cli", *args]
    _measured(cmd)  # warm-up: bytecode cache
    runs = [_measured(cmd) for _ in range(READ_REPEATS)]
    wall, cpu, peak = (statistics.median(r[k] for r in runs) for k in range(3))
    return {"case": case, "wall_s": round(wall, 2), "cpu_s": round(cpu, 2), "peak_mb": round(peak),
            "load": round(os.getloadavg()[0], 1)}  # fmt: skip


def reading_rows() -> list[dict]:
    with tempfile.TemporaryDirectory() as tmp:
        plan = f"{tmp}/warehouse-2000.json"
        movingai = ["--map", str(WAREHOUSE / "warehouse-20-40-10-2-2.map")]
        movingai += ["--scen", str(WAREHOUSE / "warehouse-20-40-10-2-2-seeded-1.scen")]
        subprocess.run(
            [sys.executable, "-m", "paretoswarm.cli", "-q", "plan", "--solver", "mapf", *movingai,
             "--agents", "2000", "--time-limit", "120", "-o", plan], check=True,
        )  # fmt: skip
        pareto = ROOT / "bench" / "scenarios" / "oval20-6-drones.yaml"
        return [
            _reading_row("view, 2,000 warehouse robots (451 steps)", ["-q", "view", plan, "-o", f"{tmp}/v.html"]),
            _reading_row("validate, 2,000 warehouse robots", ["-q", "validate", plan]),
            _reading_row(
                "pareto --over-combinations --time-limit 2, oval20 6 drones",
                ["-q", "pareto", str(pareto), "--over-combinations", "--time-limit", "2", "-o", f"{tmp}/f.json"],
            ),
        ]


def run():
    """The tables ``reliability`` (start-up, validator) and ``reading``, each as measured."""
    yield "reliability", startup_rows() + validator_rows()
    yield "reading", reading_rows()


if __name__ == "__main__":
    for name, rows in run():
        for row in rows:
            print(name, row)
