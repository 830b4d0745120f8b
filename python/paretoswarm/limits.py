"""The input-size policy: the largest inputs paretoswarm accepts. Each reader checks its
limit *before* it allocates or reads the whole input, and refuses a bigger one in one line.

The numbers cover every MovingAI benchmark (the largest 2D maps are 1024 x 1024 cells with
tens of thousands of queries; the largest 3D voxel maps are a few million voxels) with a
wide margin, while keeping the worst case within a few GB of memory.
"""

from __future__ import annotations

#: Cells in a map (nx * ny * nz): 2**26 = 67,108,864, i.e. 64 MB of occupancy bits as bytes.
MAX_MAP_CELLS = 1 << 26
#: Bytes of a map file (a seed map spends 2 bytes per cell).
MAX_MAP_BYTES = 256 << 20
#: Bytes of a scenario file (YAML, .scen, .3dscen).
MAX_SCENARIO_BYTES = 64 << 20
#: Bytes of a plan file (JSON).
MAX_PLAN_BYTES = 512 << 20
#: Robots in a scenario or a plan.
MAX_ROBOTS = 10_000
#: Time steps of a plan (makespan + 1), and cells of one candidate path.
MAX_STEPS = 100_000
#: Cells of all schedules of a plan together (robots x steps).
MAX_PLAN_CELLS = 20_000_000
#: Robot-steps (robots x (makespan + 1)) a viewer page shows at most: about 50 MB of
#: positions in the page, what a browser still plays (the planner's 2,000-robot plans have
#: about 600,000).
MAX_VIEW_STEPS = 2_000_000
#: Bytes of a plan or front file given to ``view``: checked before the file is read, since
#: reading a bigger one would cost gigabytes for a page no browser could play.
MAX_VIEW_BYTES = 64 << 20
#: Nesting depth of a plan's JSON (a plan needs 4: plan, robots, robot, cells).
MAX_JSON_DEPTH = 32
#: Values (nodes) of a YAML scenario, an alias counting as all it repeats: a scenario of
#: `MAX_ROBOTS` robots has about 13 per robot, 130,000 in all.
MAX_YAML_NODES = 1_000_000
#: Nesting depth of a YAML scenario (a scenario needs 4: scenario, robots, robot, start).
MAX_YAML_DEPTH = 32
#: Longest time limit, seconds (a week): also the rule for --time-limit, a number above 0
#: like the scenario's ``planner.time_limit``, or inf for none.
MAX_TIME_LIMIT = 7 * 24 * 3600.0
