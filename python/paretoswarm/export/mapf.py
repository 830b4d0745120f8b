"""Plans in the MAPF ecosystem's text formats.

- ``lacam``: the solution file of LaCAM / pypibt, read by Kei18's mapf-visualizer: a
  header of ``key=value`` lines, then ``solution=`` and one line per time step,
  ``t:(x,y),(x,y),...,`` with every robot's cell in plan order. It is 2D: a plan whose
  robots change z cannot be written.
- ``libmrp``: libMultiRobotPlanning's output YAML: ``statistics`` (cost = sum of costs,
  makespan) and ``schedule``: per robot (by name) its states ``{x, y, t}`` from t = 0 to its
  arrival, one per time step; ``z`` is added for 3D plans (not in their 2D schema).
"""

from __future__ import annotations

from pathlib import Path

import yaml

from ..errors import InvalidInputError
from ..output import atomic_write
from ..plan import Plan


def _flat_z(plan: Plan) -> bool:
    return len({c[2] for r in plan.robots for c in r.schedule}) <= 1


def write_lacam(plan: Plan, out: Path) -> list[Path]:
    """``out/solution.txt`` in LaCAM's format."""
    if not _flat_z(plan):
        raise InvalidInputError("the lacam format is 2D, and robots of this plan change z; use libmrp instead")
    cells = [r.schedule for r in plan.robots]
    xy = ",".join(f"({c[0]},{c[1]})" for c in (r.start for r in plan.robots))
    goals = ",".join(f"({c[0]},{c[1]})" for c in (r.goal for r in plan.robots))
    lines = [
        f"agents={len(plan.robots)}",
        f"map_file={Path(plan.map).name if plan.map else ''}",
        "solver=paretoswarm",
        "solved=1",
        f"soc={plan.sum_of_costs}",
        f"makespan={plan.makespan}",
        f"comp_time={round(1000 * float(plan.solver.get('time_s', 0)))}",
        f"starts={xy},",
        f"goals={goals},",
        "solution=",
    ]
    for t in range(plan.makespan + 1):
        lines.append(f"{t}:" + "".join(f"({s[t][0]},{s[t][1]})," for s in cells))
    path = atomic_write(out / "solution.txt", "\n".join(lines) + "\n")
    return [path]


def write_libmrp(plan: Plan, out: Path) -> list[Path]:
    """``out/schedule.yaml`` in libMultiRobotPlanning's output format."""
    flat = _flat_z(plan)
    schedule = {}
    for r in plan.robots:
        states = []
        for t, c in enumerate(r.schedule[: r.arrival + 1]):
            state = {"x": int(c[0]), "y": int(c[1])}
            if not flat:
                state["z"] = int(c[2])
            state["t"] = t
            states.append(state)
        schedule[r.name] = states
    data = {"statistics": {"cost": plan.sum_of_costs, "makespan": plan.makespan}, "schedule": schedule}
    path = atomic_write(out / "schedule.yaml", yaml.safe_dump(data, sort_keys=False))
    return [path]
