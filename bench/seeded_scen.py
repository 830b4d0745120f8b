"""Seeded random MovingAI scenarios, for maps whose own scenarios are not at hand.

``python bench/seeded_scen.py MAP OUT [--rows N] [--seed S]`` writes OUT: ``version 1``, then N
rows (default 1,000) of start / goal pairs drawn with Python's ``random.Random(S)`` (default 1)
from the largest 4-connected component of MAP's free cells, all starts distinct and all goals
distinct (a start may be another row's goal, as in MovingAI's random scenarios); bucket 0; the
last column is the 4-connected shortest distance. The same map, rows and seed give the same
file (the same way, but not this script, made warehouse-20-40-10-2-2-seeded-1.scen).
tests/data/movingai/den520d-seeded-1.scen and Berlin_1_256-seeded-1.scen are its output with
the defaults; their maps come from outside (bench/bench_lacam3.py's ``PARETOSWARM_BENCH_DATA``).
"""

from __future__ import annotations

import random
import sys
from collections import deque
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "python"))

from paretoswarm.formats.movingai import read_movingai_map  # noqa: E402
from paretoswarm.output import atomic_write  # noqa: E402


def distances(free: set[tuple[int, int]], source: tuple[int, int]) -> dict[tuple[int, int], int]:
    """Breadth-first 4-connected distances from `source` over `free`."""
    out = {source: 0}
    queue = deque([source])
    while queue:
        x, y = queue.popleft()
        for nxt in ((x + 1, y), (x - 1, y), (x, y + 1), (x, y - 1)):
            if nxt in free and nxt not in out:
                out[nxt] = out[(x, y)] + 1
                queue.append(nxt)
    return out


def largest_component(free: set[tuple[int, int]]) -> list[tuple[int, int]]:
    left, best = set(free), []
    while left:
        part = distances(left, next(iter(sorted(left))))
        left -= part.keys()
        if len(part) > len(best):
            best = sorted(part)
    return best


def scenario_text(map_path: Path, rows: int, seed: int) -> str:
    world = read_movingai_map(map_path)
    width, height, _ = world.blocked.shape
    free = {(x, y) for x in range(width) for y in range(height) if not world.blocked[x, y, 0]}
    cells = largest_component(free)
    if rows > len(cells):
        raise SystemExit(f"{map_path.name}: {rows} rows asked, its largest component has {len(cells)} cells")
    rng = random.Random(seed)
    starts, goals = rng.sample(cells, rows), rng.sample(cells, rows)
    part = set(cells)
    lines = ["version 1"]
    for (sx, sy), (gx, gy) in zip(starts, goals, strict=True):
        d = distances(part, (gx, gy))[(sx, sy)]
        lines.append(f"0\t{map_path.name}\t{width}\t{height}\t{sx}\t{sy}\t{gx}\t{gy}\t{d}")
    return "\n".join(lines) + "\n"


def main(argv: list[str]) -> None:
    args = list(argv)
    rows, seed = 1000, 1
    for flag in ("--rows", "--seed"):
        if flag in args:
            k = args.index(flag)
            value = int(args[k + 1])
            del args[k : k + 2]
            rows, seed = (value, seed) if flag == "--rows" else (rows, value)
    if len(args) != 2:
        raise SystemExit("usage: python bench/seeded_scen.py MAP OUT [--rows N] [--seed S]")
    text = scenario_text(Path(args[0]), rows, seed)
    atomic_write(Path(args[1]), text)


if __name__ == "__main__":
    main(sys.argv[1:])
