"""The README's benchmark tables, generated from bench/results/*.csv: each lives between
``<!-- bench:NAME -->`` and ``<!-- /bench:NAME -->`` and names the machine it ran on."""

from __future__ import annotations

import csv
import re
from collections import defaultdict
from pathlib import Path


def _rows(results: Path, name: str) -> list[dict]:
    path = results / f"{name}.csv"
    if not path.exists():
        return []
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def _time(value: str) -> str:
    if value in ("", None):
        return ""
    x = float(value)
    return f"{x * 1000:.3g} ms" if x < 1 else f"{x:.3g} s"


def _table(header: list[str], rows: list[list]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _machine(rows: list[dict]) -> str:
    return f"Measured on {rows[0]['machine']}.\n\n" if rows else ""


def astar(rows: list[dict]) -> str:
    body = [
        [r["map"], r["dims"], r["queries"], f"{int(r['q_per_s_1thr']):,}", f"{int(r['q_per_s_all']):,}", r["speedup"]]
        for r in rows
    ]
    return _table(["map", "dims", "queries", "q/s, 1 thread", "q/s, all threads", "speed-up"], body)


def coordination(rows: list[dict]) -> str:
    """The targets and the MovingAI rows (the full thesis grid is in coordination.csv)."""
    keep = [
        r
        for r in rows
        if "ref" in r["instance"] or int(r["n"]) >= 8 or "crossing" in r["instance"] or "-" in r["instance"]
    ]
    body = []
    for r in keep:
        if r["error"]:
            body.append([r["instance"], r["n"], r["m"], r["solver"], "—", "—", "—", r["error"][:60], ""])
            continue
        proven = "yes" if r["proven"] == "True" else "no"
        row = [r["instance"], r["n"], r["m"], r["solver"], r["makespan"], r["lower_bound"], proven]
        body.append(row + [_time(r["first_s"]), _time(r["time_s"])])
    return _table(["instance", "n", "m", "solver", "makespan", "bound", "proven", "first", "total"], body)


def force(rows: list[dict]) -> str:
    body = [[r["map"], r["robots"], r["simulated_s"], r["wall_s"], f"{float(r['x_real_time']):.0f}×"] for r in rows]
    return _table(["map", "robots", "simulated (s)", "wall (s)", "real time"], body)


def compare(rows: list[dict]) -> str:
    body = [
        [r["scenario"], r["method"], r["success"], r["runs_with_collision"], r["collisions_per_run"]]
        + [r["completion_s"] or "—", r["distance_m"], _time(r["planning_s"])]
        for r in rows
    ]
    header = ["scenario", "method", "success", "runs with a collision", "collisions per run", "completion (s)"]
    return _table([*header, "distance (m)", "planning"], body)


def scale(rows: list[dict]) -> str:
    """Success rate and median runtime per map and solver at a few agent counts."""
    counts = [20, 40, 60, 80, 100]
    cells = defaultdict(dict)
    for r in rows:
        if int(r["agents"]) in counts:
            cells[(r["instance"].split(" ")[0], r["variant"])][int(r["agents"])] = r
    body = []
    for (instance, variant), by_n in sorted(cells.items()):
        row = [instance, variant]
        for n in counts:
            r = by_n.get(n)
            row.append(f"{float(r['success']):.0%}, {_time(r['runtime_s'])}" if r else "")
        body.append(row)
    return _table(["map", "solver", *(f"N = {n}" for n in counts)], body)


def seed(rows: list[dict]) -> str:
    """The seed's instances with ``auto``: makespan, bound, times, the original's time."""
    body = []
    for r in rows:
        bound = f"{r['bound']}, proven" if r["proven"] == "True" else r["bound"]
        times = [_time(r["first_s"]), _time(r["solver_s"]), _time(r["plan_s"])]
        body.append([f"{r['instance']}, {r['n']} drones", f"{r['makespan']} ({bound})", *times, r["original"] or "—"])
    return _table(["instance (m = 4)", "makespan (bound)", "first plan", "solver", "plan", "original code"], body)


def pareto(rows: list[dict]) -> str:
    """The fronts: points, whether exact (else why not), the time and the planner's share."""
    body = []
    for r in rows:
        exact = "yes" if r["exact"] == "True" else f"no: {r['approximations'].replace('+', ', ')}"
        front = f"{r['front']}" + (" (backing up)" if r["backing_up"] == "True" else "")
        points = r["points"] + (f" (n! = {r['expected']})" if r["expected"] else "")
        body.append([r["instance"], front, points, exact, r["combinations"], _time(r["time_s"]), _time(r["plan_s"])])
    header = ["instance", "front", "points", "exact", "combinations searched", "total", "of which planner"]
    return _table(header, body)


GENERATORS = {
    "seed": seed,
    "pareto": pareto,
    "astar": astar,
    "coordination": coordination,
    "force": force,
    "compare": compare,
    "scale": scale,
}


def update(readme: Path, results: Path) -> None:
    """Rewrite every generated block of ``readme`` whose CSV exists."""
    text = readme.read_text(encoding="utf-8")
    for name, generate in GENERATORS.items():
        rows = _rows(results, name)
        if not rows:
            continue
        block = f"<!-- bench:{name} -->\n{_machine(rows)}{generate(rows)}\n<!-- /bench:{name} -->"
        pattern = re.compile(rf"<!-- bench:{name} -->.*?<!-- /bench:{name} -->", re.S)
        text = pattern.sub(lambda _m, b=block: b, text)
    tmp = readme.with_suffix(".md.tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(readme)
