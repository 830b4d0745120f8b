"""Valid plans of any size, written fast, for the size tests and the measurements of
``validate`` and ``view``.

Robot r lives on row y = r of an open MovingAI map 2 cells wide and steps between x = 0 and
x = 1 at every step, so that no two robots ever meet: the plan is valid under every
collision model, whatever its size.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path


def write_open_map(path: Path, width: int, height: int) -> Path:
    rows = "\n".join("." * width for _ in range(height))
    path.write_text(f"type octile\nheight {height}\nwidth {width}\nmap\n{rows}\n")
    return path


def write_big_plan(folder: Path, robots: int, steps: int, name: str = "big.json") -> Path:
    """A valid plan of ``robots`` x ``steps`` cells in ``folder`` (with its map)."""
    folder = Path(folder)
    map_path = write_open_map(folder / "open.map", 2, robots)
    makespan = steps - 1
    head = {
        "format": "paretoswarm.plan/2",
        "map": map_path.name,
        "cell_size": [1.0, 1.0, 1.0],
        "origin": [0.0, 0.0, 0.0],
        "collision": "cell",
        "makespan": makespan,
        "sum_of_costs": robots * makespan,
        "lower_bound": min(1, makespan),
        "map_sha256": hashlib.sha256(map_path.read_bytes()).hexdigest(),
        "solver": {"name": "sizes"},
    }
    path = folder / name
    with open(path, "w", encoding="utf-8") as f:
        f.write(json.dumps(head)[:-1] + ', "robots": [\n')
        for r in range(robots):
            cells = ",".join(f"[{t % 2},{r},0]" for t in range(steps))
            goal = f"[{makespan % 2},{r},0]"
            f.write(
                f'{{"name":"r{r}","start":[0,{r},0],"goal":{goal},"schedule":[{cells}],"arrival":{makespan}}}'
                + (",\n" if r < robots - 1 else "\n")
            )
        f.write("]}\n")
    return path
