"""Pareto fronts: the symmetric funnel (n robots before one hole: n! points) and the seed's
drone runs on oval20 / random20 with m = 4 — the front of the planner's paths and the
front over all combinations of candidate paths, each with a time limit. Run alone with
``uv run --locked python bench/bench_pareto.py`` (writes bench/results/pareto.csv)."""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

from instances import THESIS_MAPS, thesis  # noqa: E402
from paretoswarm import _core  # noqa: E402
from paretoswarm.budget import Deadline  # noqa: E402
from paretoswarm.planning import pareto_front  # noqa: E402

TIME_LIMIT = 10.0


def funnel(n: int, d: int = 3) -> list[list[tuple[int, int, int]]]:
    """Robot r: d cells of its own, the hole (cell 0), d more of its own (cells on a line;
    the core reads only cell identities)."""
    own = lambda r, k: (1 + r * 2 * d + k, 0, 0)  # noqa: E731
    return [[own(r, k) for k in range(d)] + [(0, 0, 0)] + [own(r, k) for k in range(d, 2 * d)] for r in range(n)]


def funnel_rows() -> list[dict]:
    rows = []
    for n in range(1, 6):
        for backing in (False, True):
            paths = funnel(n)
            t0 = time.perf_counter()
            out = _core.pareto_front((1 + 6 * n, 1, 1), [[p] for p in paths], backing_up=backing)
            rows.append(
                {
                    "instance": f"funnel n={n}",
                    "front": "fixed paths",
                    "backing_up": backing,
                    "points": len(out["points"]),
                    "expected": math.factorial(n),
                    "exact": out["exact"],
                    "approximations": "+".join(out["approximations"]),
                    "combinations": 1,
                    "time_s": round(time.perf_counter() - t0, 4),
                    "plan_s": 0.0,
                }
            )
    return rows


def thesis_rows() -> list[dict]:
    if not THESIS_MAPS.exists():
        print(f"skipped thesis fronts: {THESIS_MAPS} is missing")
        return []
    rows = []
    for name in ("oval20", "random20"):
        for n in (4, 6, 8):
            sc = thesis(name, n, 4, collision="cell")
            for combos in (False, True):
                for backing in (False, True):
                    if combos and n == 8:
                        continue
                    t0 = time.perf_counter()
                    f = pareto_front(sc, over_combinations=combos, backing_up=backing, deadline=Deadline(TIME_LIMIT))
                    rows.append(
                        {
                            "instance": f"{name} n={n} m=4",
                            "front": "all combinations" if combos else "the plan's paths",
                            "backing_up": backing,
                            "points": len(f.points),
                            "expected": "",
                            "exact": f.exact,
                            "approximations": "+".join(f.approximations),
                            "combinations": f.stats["combinations_searched"],
                            "time_s": round(time.perf_counter() - t0, 4),
                            "plan_s": round(f.stats["plan_time_s"], 4),
                        }
                    )
                    print(rows[-1], flush=True)
    return rows


def run() -> list[dict]:
    return funnel_rows() + thesis_rows()


if __name__ == "__main__":
    from paretoswarm.sweep.machine import machine
    from report import report
    from rich.console import Console

    report("pareto", run(), Console(width=160), machine())
