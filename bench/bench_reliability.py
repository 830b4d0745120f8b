"""Start-up times of the command line, the speed of the independent validator, and whole
commands on a large plan (table ``reading``).

Start-up: the median of 5 runs of ``paretoswarm --help``, ``--version`` and a small plan
(the fixture ``tests/fixtures/tiny.yaml``), in fresh processes, after one warm-up run that
lets Python cache the bytecode (an installed package has it precompiled): wall and CPU
seconds, and the machine's load when it was measured.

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


def _median_run(args: list[str]) -> tuple[float, float]:
    """Median wall and CPU seconds of ``REPEATS`` fresh processes, after a warm-up."""
    cmd = [sys.executable, "-m", "paretoswarm.cli", *args]
    _measured(cmd)  # warm-up: bytecode cache
    runs = [_measured(cmd) for _ in range(REPEATS)]
    return statistics.median(r[0] for r in runs), statistics.median(r[1] for r in runs)


def startup_rows() -> list[dict]:
    with tempfile.TemporaryDirectory() as tmp:
        cases = {
            "paretoswarm --help": ["--help"],
            "paretoswarm --version": ["--version"],
            "paretoswarm plan tiny.yaml": ["-q", "plan", str(ROOT / "tests/fixtures/tiny.yaml"), "-o", f"{tmp}/p.json"],
        }
        rows = []
        for case, args in cases.items():
            wall, cpu = _median_run(args)
            rows.append({"benchmark": "start-up", "case": case, "median_s": round(wall, 3), "cpu_s": round(cpu, 3),
                         "load": round(os.getloadavg()[0], 1)})  # fmt: skip
        return rows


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
            times, cpu = [], []
            for _ in range(3):
                started, started_cpu = time.perf_counter(), time.process_time()
                problems = validate_plan(plan, blocked)
                times.append(time.perf_counter() - started)
                cpu.append(time.process_time() - started_cpu)
            assert problems == [], problems[:1]
            rows.append(
                {
                    "benchmark": "validator",
                    "case": f"{robots} robots x {steps} steps, {collision}",
                    "median_s": round(statistics.median(times), 3),
                    "cpu_s": round(statistics.median(cpu), 3),
                    "load": round(os.getloadavg()[0], 1),
                }
            )
    return rows


WAREHOUSE = ROOT / "tests" / "data" / "movingai"
READ_REPEATS = 3


#: GNU time, which reports its child's peak memory: a child of this process would count
#: this process's own peak too (Linux keeps the larger of the two across fork and exec).
GNU_TIME = "/usr/bin/time" if os.path.exists("/usr/bin/time") else None


def _measured(cmd: list[str]) -> tuple[float, float, float | None]:
    """One fresh process of ``cmd``: wall seconds, CPU seconds (user + system), peak MB
    (None without GNU time)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    with tempfile.NamedTemporaryFile("r", suffix=".peak") as peak:
        wrapped = [GNU_TIME, "-f", "%M", "-o", peak.name, *cmd] if GNU_TIME else cmd
        started = time.perf_counter()
        proc = subprocess.Popen(wrapped, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - started
        code = os.waitstatus_to_exitcode(status)
        if code not in (0, 3):
            raise RuntimeError(f"{' '.join(cmd)} exited {code}")
        kb = peak.read().strip().splitlines()[-1] if GNU_TIME else ""
    return wall, usage.ru_utime + usage.ru_stime, int(kb) / 1024 if kb.isdigit() else None


def _reading_row(case: str, args: list[str]) -> dict:
    cmd = [sys.executable, "-m", "paretoswarm.cli", *args]
    _measured(cmd)  # warm-up: bytecode cache
    runs = [_measured(cmd) for _ in range(READ_REPEATS)]
    wall, cpu = (statistics.median(r[k] for r in runs) for k in range(2))
    peak = max((r[2] for r in runs if r[2] is not None), default=None)
    return {"case": case, "wall_s": round(wall, 2), "cpu_s": round(cpu, 2), "peak_mb": peak and round(peak),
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
