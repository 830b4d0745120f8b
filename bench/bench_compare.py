"""The planner against the force method (issue #6): the seed's drone instances on its two
maps (4 drones, where both methods apply) and five random 3D rooms, 20 noise seeds each,
σ = 0.10 m. Same table as `paretoswarm compare`."""

from __future__ import annotations

from instances import THESIS_MAPS, thesis
from paretoswarm.compare import compare, random_room, summary

SEEDS = 20


def run() -> list[dict]:
    cases = {}
    if THESIS_MAPS.exists():
        cases |= {f"{m} 4 drones": thesis(m, 4, 4) for m in ("random20", "oval20")}
    else:
        print(f"thesis maps skipped: {THESIS_MAPS} is missing")
    cases |= {f"room {k}": random_room(k) for k in range(5)}
    return summary(compare(cases, seeds=SEEDS, noise=0.10))
