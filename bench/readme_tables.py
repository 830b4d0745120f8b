"""The generated tables of the README and of docs/*.md, rendered from bench/results/*.csv.

Each table lives between ``<!-- bench:NAME -->`` and ``<!-- /bench:NAME -->`` and names the
machine it ran on (the CSV's ``machine`` column, or the ``# machine`` first line that
bench_mapf.py writes). ``headline`` is the README's one table of headline numbers, drawn from
several CSVs; every other NAME is one CSV. `render` is pure (text in, text out) so that a test
can check that a page's tables are what its CSVs give; `update` rewrites the files.

Run: ``uv run --locked python bench/readme_tables.py`` (``make bench`` does it after measuring).
"""

from __future__ import annotations

import csv
import io
import re
import sys
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path

BENCH = Path(__file__).resolve().parent
RESULTS = BENCH / "results"


def read_rows(results: Path, name: str) -> list[dict]:
    """The rows of results/NAME.csv, each with its ``machine`` (empty list when missing)."""
    path = results / f"{name}.csv"
    if not path.exists():
        return []
    text = path.read_text(encoding="utf-8")
    machine = None
    if text.startswith("#"):
        first, _, text = text.partition("\n")
        # "# MACHINE, time limit 10.0 s": the machine, without the benchmark's settings
        machine = re.sub(r", time limit .*$", "", first.lstrip("# ").strip())
    rows = list(csv.DictReader(io.StringIO(text)))
    if machine is not None:
        for row in rows:
            row.setdefault("machine", machine)
    return rows


def _time(value: str) -> str:
    if value in ("", None):
        return ""
    x = float(value)
    return f"{x * 1000:.3g} ms" if x < 1 else f"{x:.3g} s"


def _table(header: list[str], rows: list[list]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _machines(rows: list[dict]) -> str:
    """The "Measured on M." line: each machine once, in order of appearance."""
    seen = list(dict.fromkeys(r["machine"] for r in rows if r.get("machine")))
    if not seen:
        return ""
    return "Measured on " + "; ".join(seen) + ".\n\n"


def csv_table(rows: list[dict]) -> str:
    """Every column of the CSV but the machine, as it stands."""
    header = [k for k in rows[0] if k != "machine"]
    return _table(header, [[r[k] for k in header] for r in rows])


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


def mapf(rows: list[dict]) -> str:
    """The scale planner: first plan, makespan over its bound, SoC over its bound, memory."""
    body = []
    for r in rows:
        if r["solved"] != "True":
            body.append(
                [r["map"], r["N"], r["collision"], "—", "no plan within the limit", "—", f"{r['peak_rss_mb']} MB"]
            )
            continue
        makespan = f"{r['makespan']} ({r['lb_max']})"
        body.append(
            [r["map"], r["N"], r["collision"], _time(r["first_s"]), makespan, r["soc_ratio"], f"{r['peak_rss_mb']} MB"]
        )
    return _table(["map", "N", "model", "first plan", "makespan (bound)", "SoC / bound", "peak memory"], body)


# ---- the README's headline table: a few rows, each drawn from one CSV -----------------------


def _find(rows: list[dict], **match) -> dict | None:
    for r in rows:
        if all(r.get(k) == v for k, v in match.items()):
            return r
    return None


def _seed_rows(results: Path) -> list[list]:
    rows = read_rows(results, "seed")
    out = []
    for instance, n in (("oval20", "4"), ("oval20", "6"), ("random20", "16")):
        r = _find(rows, instance=instance, n=n)
        if r is None:
            continue
        proven = "proven minimal" if r["proven"] == "True" else f"bound {r['bound']}"
        original = f" (the thesis's code: {r['original']})" if r["original"] else ""
        out.append(
            [
                "coordination",
                f"{instance}, {n} drones, m = {r['m']}",
                f"makespan {r['makespan']}, {proven}",
                "search " + _time(r["solver_s"]) + original,
                "seed.csv",
            ]
        )
    return out


def _pareto_rows(results: Path) -> list[list]:
    r = _find(read_rows(results, "pareto"), instance="oval20 n=6 m=4", front="the plan's paths", backing_up="False")
    if r is None:
        return []
    exact = "exact" if r["exact"] == "True" else "not exact"
    return [
        [
            "pareto",
            "oval20, 6 drones, the plan's paths",
            f"{r['points']} points, {exact}",
            _time(r["time_s"]),
            "pareto.csv",
        ]
    ]


def _mapf_rows(results: Path) -> list[list]:
    """Per map, the largest fleet both planners solved in the side-by-side run with LaCAM3
    (lacam3.csv: the same rows, the same limit, one after the other)."""
    rows = read_rows(results, "lacam3")
    best: dict[str, tuple[dict, dict]] = {}
    for mine in rows:
        if mine["planner"] != "paretoswarm mapf" or mine["solved"] != "True":
            continue
        theirs = _find(rows, map=mine["map"], N=mine["N"], planner="lacam3", solved="True")
        if theirs is not None and (mine["map"] not in best or int(mine["N"]) > int(best[mine["map"]][0]["N"])):
            best[mine["map"]] = (mine, theirs)
    return [
        [
            "mapf",
            f"{m}, {mine['N']} robots",
            f"SoC {mine['soc_lb']} × the bound at {float(mine['limit_s']):g} s (LaCAM3: {theirs['soc_lb']})",
            f"first plan {_time(mine['first_s'])} (LaCAM3: {_time(theirs['first_s'])})",
            "lacam3.csv",
        ]
        for m, (mine, theirs) in best.items()
    ]


#: (family in deadline.csv, how the headline names it): the largest fleets of each kind
SCALE_FAMILIES = (
    ("warehouse-20-40-10-2-2", "warehouse-20-40-10-2-2, {n} robots"),
    ("Simple (3D)", "Simple.3dmap (3D, cell model), {n} robots"),
    ("room (drones)", "generated 3D rooms, {n} Crazyflies under the downwash envelope"),
)


def _scale_rows(results: Path) -> list[list]:
    """Per kind of map, the largest fleet solved in the time-limit benchmark (deadline.csv:
    the whole command in its own process), its worst room where there are several."""
    rows = [r for r in read_rows(results, "deadline") if r.get("wall_s")]
    out = []
    for family, name in SCALE_FAMILIES:
        runs = [r for r in rows if re.sub(r" seed \d+$", "", r["map"]) == family]
        solved = [r for r in runs if r["solved"] == "True"]
        if not solved:
            continue
        n = max(int(r["N"]) for r in solved)
        tried = [r for r in runs if int(r["N"]) == n]
        done = [r for r in tried if r["solved"] == "True"]
        rooms = f" ({len(done)} of {len(tried)} rooms)" if len(tried) > 1 else ""
        worst = max(float(r["soc_lb"]) for r in done)
        slowest = max(done, key=lambda r: float(r["wall_s"]))
        flown = [r for r in done if r.get("flight_s")]
        flights = f", {len(flown)} with a certified flight" if flown else ""
        out.append(
            [
                "mapf",
                name.format(n=f"{n:,}"),
                f"solved{rooms}, SoC {worst:g} × the bound{flights}",
                f"{float(slowest['wall_s']):.1f} s of a {float(slowest['limit_s']):g} s limit, {slowest['peak_mb']} MB",
                "deadline.csv",
            ]
        )
    return out


def _astar_rows(results: Path) -> list[list]:
    r = _find(read_rows(results, "astar"), map="Simple.3dmap")
    if r is None:
        return []
    return [
        [
            "search",
            f"A* on Simple.3dmap ({r['dims']})",
            f"{int(r['q_per_s_1thr']):,} queries/s, one thread",
            "",
            "astar.csv",
        ]
    ]


def _flight_rows(results: Path) -> list[list]:
    r = _find(read_rows(results, "flight_delays"), plan="doughnut 4", mode="adg")
    if r is None:
        return []
    result = f"{r['runs']} runs: {r['runs_with_collision']} with a collision, {r['deadlocks']} deadlocks"
    return [
        [
            "execution",
            "doughnut, ADG under random delays",
            result,
            f"mean {r['executed_mean_s']} s flown",
            "flight_delays.csv",
        ]
    ]


#: the refinement's benchmark files (bench_refine.py), in the order of their instances
REFINE_FILES = ("refine_targets", "refine_room100", "refine_rooms_50_200")


def _refine_rows(results: Path) -> list[list]:
    """Per instance of the refinement's benchmarks, smallest fleet first, the refined
    flight: planned, executed under delays against the slowest drone's solo legs and the
    dependency graph, on time where measured, and the runs that intruded."""
    rows = sorted(
        ((name, r) for name in REFINE_FILES for r in read_rows(results, name)), key=lambda x: int(x[1]["robots"])
    )
    out = []
    for name, r in rows:
        executed = float(r["executed_median_s"])
        over_solo = executed / float(r["solo_timeoptimal_s"])
        on_time = f", {r['executed_on_time_median_s']} s on time" if r.get("executed_on_time_median_s") else ""
        result = (
            f"planned {r['refined_s']} s, executed {executed:g} s under delays ({over_solo:.2f}× solo legs, "
            f"{r['executed_over_adg']}× the ADG){on_time}; {r['runs_with_intrusion']} of {r['runs']} runs intrude"
        )
        instance = re.sub(r" seed \d+$", "", r["instance"]).replace(" 6 envelope", "")
        out.append(
            [
                "flight",
                f"{instance}, {r['robots']} drones, smooth",
                result,
                f"refined in {float(r['refine_s']):.1f} s",
                f"{name}.csv",
            ]
        )
    return out


def _compare_rows(results: Path) -> list[list]:
    rows = read_rows(results, "compare")
    out = []
    for method in ("plan", "force"):
        mine = [r for r in rows if r["method"] == method]
        if not mine:
            continue
        share = sum(float(r["runs_with_collision"]) for r in mine) / len(mine)
        what = "the planner, flown" if method == "plan" else "the seed's force method"
        out.append(
            ["comparison", f"{what}, {len(mine)} scenarios", f"{share:.0%} of runs with a contact", "", "compare.csv"]
        )
    return out


#: (the CSVs a part reads, the part): the headline's rows in order
HEADLINE_PARTS = (
    (("seed",), _seed_rows),
    (("pareto",), _pareto_rows),
    (("lacam3",), _mapf_rows),
    (("deadline",), _scale_rows),
    (("astar",), _astar_rows),
    (("flight_delays",), _flight_rows),
    (REFINE_FILES, _refine_rows),
    (("compare",), _compare_rows),
)


def headline(results: Path) -> str:
    body, sources = [], []
    for names, part in HEADLINE_PARTS:
        rows = part(results)
        body += rows
        if rows:
            sources += [row for name in names for row in read_rows(results, name)]
    if not body:
        return ""
    return _machines(sources) + _table(["area", "instance", "result", "time", "CSV"], body)


#: NAME → how its table is drawn from bench/results/NAME.csv
GENERATORS: dict[str, Callable[[list[dict]], str]] = {
    "seed": seed,
    "pareto": pareto,
    "astar": astar,
    "coordination": coordination,
    "force": force,
    "compare": compare,
    "scale": scale,
    "mapf": mapf,
}
#: the CSVs shown column for column
PLAIN = (
    "flight_uploads",
    "flight_delays",
    "flight_delays_envelope",
    "flight_delays_100",
    "flight_noise",
    "flight_doughnut",
    "flight_build",
    "reliability",
    "reading",
)
_BLOCK = re.compile(r"<!-- bench:([a-z0-9_]+) -->.*?<!-- /bench:\1 -->", re.S)


def table(name: str, results: Path) -> str | None:
    """The block body of NAME (machine line and table), None when its CSV is missing."""
    if name == "headline":
        return headline(results) or None
    rows = read_rows(results, name)
    if not rows:
        return None
    draw = GENERATORS.get(name) or (csv_table if name in PLAIN else None)
    if draw is None:
        raise KeyError(f"no generated table is called {name!r}")
    return _machines(rows) + draw(rows)


def render(text: str, results: Path) -> str:
    """``text`` with every generated block redrawn from ``results`` (blocks whose CSV is
    missing are left as they are)."""

    def redraw(match: re.Match) -> str:
        body = table(match.group(1), results)
        if body is None:
            return match.group(0)
        return f"<!-- bench:{match.group(1)} -->\n{body}\n<!-- /bench:{match.group(1)} -->"

    return _BLOCK.sub(redraw, text)


def pages(readme: Path) -> list[Path]:
    """The README and the docs pages beside it."""
    return [readme, *sorted((readme.parent / "docs").glob("*.md"))]


def update(readme: Path, results: Path) -> None:
    """Rewrite the generated blocks of the README and of every docs/*.md beside it."""
    for page in pages(readme):
        text = page.read_text(encoding="utf-8")
        new = render(text, results)
        if new != text:
            tmp = page.with_suffix(".md.tmp")
            tmp.write_text(new, encoding="utf-8")
            tmp.replace(page)


if __name__ == "__main__":
    update(BENCH.parent / "README.md", RESULTS)
    sys.exit(0)
