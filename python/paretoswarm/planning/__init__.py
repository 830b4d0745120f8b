"""Planning: from a scenario (world, robots, fleet, request) to a validated plan.

- `planner.plan`: the entry point (``auto`` or a named planner, then the Pareto point asked for);
- `paths`: candidate paths per robot (seed §3.1–3.2);
- `coordination`: the seed's method; `mapf`: the scale planner;
- `pareto`: fronts of arrival vectors, choosing a point, Pareto-optimal retiming;
- `document`, `walls`: the plan document and the checks every plan passes.
"""

from .pareto import choose_point, pareto_optimal_retime
from .paths import CandidatePaths, candidate_paths
from .planner import AUTO_COORDINATION_MAX_ROBOTS, pareto_front, plan

__all__ = [
    "AUTO_COORDINATION_MAX_ROBOTS",
    "CandidatePaths",
    "candidate_paths",
    "choose_point",
    "pareto_front",
    "pareto_optimal_retime",
    "plan",
]
