"""Plans in the MAPF ecosystem's text formats.

- ``lacam``: the solution file of LaCAM / pypibt, read by Kei18's mapf-visualizer: a
  header of ``key=value`` lines, then ``solution=`` and one line per time step,
  ``t:(x,y),(x,y),...,`` with every robot's cell in plan order. It is 2D: a plan whose
  robots change z cannot be written.
- ``libmrp``: libMultiRobotPlanning's output YAML: ``statistics`` (cost = sum of costs,
  makespan) and ``schedule``: per robot its states ``{x, y, t}`` from t = 0 to its arrival,
  one per time step; beside it ``instance.yaml``, the input its ``visualize.py`` opens with
  the schedule (``map``: ``dimensions`` [x, y] and ``obstacles``; ``agents`` with ``name``,
  ``start``, ``goal``). Robots are named as its solvers name them in their output,
  ``agent0``, ``agent1``, … in plan order (``visualize.py`` looks the schedule's names up
  among the instance's), and ``names.yaml`` maps those names to the plan's. Its tools are
  2D and read x and y only, so a 3D plan is laid out flat: z-plane k is drawn beside the
  others, x' = x + k·(nx + 1) (a column of free cells between planes). Distinct 3D cells
  stay distinct, so robots passing above one another do not show as collisions; a change
  of plane shows as a jump.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from ..errors import InvalidInputError
from ..output import atomic_folder, atomic_write, relocate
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
    """``out/schedule.yaml`` in libMultiRobotPlanning's output format and ``out/instance.yaml``,
    its input (the map's obstacles in the robots' plane)."""
    blocked = _blocked(plan)
    flat = _flat_z(plan)
    width = blocked.shape[0] + 1

    def x_of(c) -> int:
        return int(c[0]) if flat else int(c[0]) + int(c[2]) * width

    # the lines libMultiRobotPlanning's solvers write ("  agent" << a << ":" and a
    # "- x: / y: / t:" block per state): 10^5 states of a big plan are text in no time
    lines = ["statistics:", f"  cost: {plan.sum_of_costs}", f"  makespan: {plan.makespan}", "schedule:"]
    for k, r in enumerate(plan.robots):
        lines.append(f"  {libmrp_name(k)}:")
        for t, c in enumerate(r.schedule[: r.arrival + 1]):
            lines += [f"    - x: {x_of(c)}", f"      y: {int(c[1])}", f"      t: {t}"]
    names = {libmrp_name(k): r.name for k, r in enumerate(plan.robots)}
    with atomic_folder(out) as work:
        path = work / "schedule.yaml"
        atomic_write(path, "\n".join(lines) + "\n")
        instance = work / "instance.yaml"
        atomic_write(instance, _yaml(libmrp_instance(plan, blocked, flat, x_of)))
        mapping = work / "names.yaml"
        atomic_write(mapping, yaml.safe_dump(names, sort_keys=False, allow_unicode=True))
    return relocate([path, instance, mapping], work, out)


def _yaml(data) -> str:
    """YAML text through libyaml where PyYAML has it (a 200-robot schedule is 10^5 states:
    the pure-Python emitter takes seconds)."""
    dumper = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
    return yaml.dump(data, Dumper=dumper, sort_keys=False)


def libmrp_name(k: int) -> str:
    """The name libMultiRobotPlanning's solvers give agent ``k`` of an instance in their
    output (``"agent" << a`` in its examples' writers)."""
    return f"agent{k}"


def _blocked(plan: Plan) -> np.ndarray:
    """The plan's map, or (without one) a free box around its schedules."""
    if plan.map:
        from ..formats import load_map

        return load_map(plan.map).blocked
    cells = np.array([c for r in plan.robots for c in r.schedule])
    return np.zeros(cells.max(axis=0) + 1, dtype=bool)


def libmrp_instance(plan: Plan, blocked: np.ndarray, flat: bool, x_of) -> dict:
    """libMultiRobotPlanning's input YAML: the map (every z-plane laid out flat unless the
    plan is 2D, see the module text) and the robots' starts and goals."""
    nx, ny, nz = blocked.shape
    planes = [plan.robots[0].schedule[0][2]] if flat and plan.robots else range(nz)
    obstacles = [[x_of((x, y, z)), int(y)] for z in planes for x, y in np.argwhere(blocked[:, :, z])]
    width = nx if flat else nz * (nx + 1) - 1
    agents = [
        {"name": libmrp_name(k), "start": [x_of(r.start), int(r.start[1])], "goal": [x_of(r.goal), int(r.goal[1])]}
        for k, r in enumerate(plan.robots)
    ]
    return {"map": {"dimensions": [int(width), int(ny)], "obstacles": obstacles}, "agents": agents}
