"""Type stub of the native module ``paretoswarm._core`` (crates/paretoswarm-py).

Cells are (x, y, z) grid indices; times in seconds; lengths in cells. Errors are raised as
the classes of ``paretoswarm.errors`` (InvalidInputError, NoSolutionError, LimitReachedError):
a value of the right type but wrong (a cell outside the grid, a negative count, a NaN time,
lists of mismatched lengths) is an InvalidInputError; a value of the wrong type a TypeError.
Long-running functions take a ``Stop`` (None: no limit) and release the GIL while they run.
"""

from collections.abc import Callable, Sequence
from typing import TypedDict

Xyz = tuple[int, int, int]
EnvelopeArg = tuple[tuple[float, float, float], tuple[float, float, float]]

__version__: str
#: Envelope units to which the flight certificate resolves the least clearance: a flight
#: keeps 1, or the plan's own clearance less this where that is below 1.
CLEARANCE_RESOLUTION: float

class Stop:
    """The budget of one command: a deadline (or none) and a cancel flag. Every share and
    every copy the core makes share the flag, so ``cancel()`` from any thread stops every
    function polling it; a progress callback that returns true cancels it too.

    ``Stop(seconds)``: a deadline ``seconds`` from now; ``None`` or ``+inf``: no deadline.
    Zero, a negative number, NaN or ``-inf`` raise InvalidInputError."""

    def __init__(self, seconds: float | None = None) -> None: ...
    def cancel(self) -> None:
        """Set the cancel flag."""
    @property
    def cancelled(self) -> bool:
        """True once ``cancel()`` was called on this stop or one sharing its flag."""
    def remaining(self) -> float | None:
        """Seconds left before the deadline (0.0 once past it); None without a deadline."""
    def expired(self) -> bool:
        """True once the deadline has passed or the stop is cancelled."""
    def share(self, fraction: float) -> Stop:
        """A stop for ``fraction`` (0 to 1, else InvalidInputError) of the time left, never
        later than this one; it shares the cancel flag."""
    def keeping(self, seconds: float) -> Stop:
        """A stop ``seconds`` (≥ 0, else InvalidInputError; +inf keeps it all) before this
        one's deadline, never before now; it shares the cancel flag."""
    def within(self, seconds: float) -> Stop:
        """A stop ``seconds`` (≥ 0) from now or at this one's deadline, whichever comes
        first (+inf: this one's); it shares the cancel flag."""

class Grid:
    """An occupancy grid: one byte per cell (non-zero = obstacle), x fastest."""

    def __init__(self, dims: Xyz, blocked: bytes) -> None: ...
    @property
    def dims(self) -> Xyz: ...
    def free_count(self) -> int: ...
    def components(self) -> tuple[bytes, list[int]]: ...

class WorldTransform:
    def __init__(self, cell_size: Sequence[float], origin: Sequence[float]) -> None: ...
    @staticmethod
    def from_room(dims: Xyz, room_xy: Sequence[float], z_range: Sequence[float]) -> WorldTransform: ...
    @property
    def cell_size(self) -> list[float]: ...
    @property
    def origin(self) -> list[float]: ...
    def to_world(self, cells: Sequence[Sequence[int]]) -> list[list[float]]: ...
    def to_cell(self, points: Sequence[Sequence[float]]) -> list[list[int]]: ...

def planners() -> list[tuple[str, str, str]]:
    """Every planner as (name, family, summary), the default first; family is "auto",
    "coordination" or "mapf"."""

def candidate_paths(
    grid: Grid,
    queries: Sequence[tuple[Xyz, Xyz]],
    k: int = 1,
    penalty: float = 2.0,
    heuristic: str = "l1",
    threads: int | None = None,
    stop: Stop | None = None,
) -> list[list[list[Xyz]] | tuple[str, str]]:
    """Per (start, goal) query, in order: up to ``k`` (1 to 255) distinct paths, each a list
    of cells from start to goal, the first a shortest one; or (error class name, message)
    for a query without a path. ``threads``: None (all cores) or 1 to 1024. Raises
    LimitReachedError when ``stop`` ends the search before every query is answered."""

class PlanOutput(TypedDict):
    """What ``coordinate`` returns."""

    choice: list[int]
    """Per robot, the index of the candidate path chosen."""
    schedules: list[list[int]]
    """Per robot, its index on its chosen path at every step 0..=makespan."""
    arrivals: list[int]
    """Per robot, the first step from which it stays at the end of its path."""
    makespan: int
    sum_of_costs: int
    solver: str
    """The solver that produced the chosen coordination ("exact", "lg2", "pp", ...)."""
    solvers_used: list[str]
    """Every solver that produced an evaluated coordination."""
    expanded: int
    generated: int
    backtracks: int
    groups: int
    """Independent robot groups of the chosen coordination."""
    combinations_total: float
    """The product of the candidate counts."""
    combinations_evaluated: int
    combinations_pruned: float
    pair_searches: int
    lower_bound_all_combinations: int
    """No combination has a coordination of smaller makespan."""
    proven_optimal: bool
    """The makespan is proven minimal over all combinations."""
    first_plan_s: float
    """Seconds from the start of the search to its first plan."""

def coordinate(
    grid: Grid,
    candidates: Sequence[Sequence[Sequence[Xyz]]],
    names: Sequence[str],
    solver: str = "auto",
    collision: str = "cell",
    envelope: EnvelopeArg | None = None,
    stop: Stop | None = None,
    auto_budget: int = 1_000_000,
    progress: Callable[[str, int, int | None, float], bool] | None = None,
) -> PlanOutput:
    """Branch and bound over candidate combinations (1 to 255 paths per robot, one name per
    robot), within ``stop`` (None: no limit). ``progress(phase, evaluated, best_makespan,
    elapsed_s)`` is called at the first plan and about every 0.1 s; a true return cancels
    ``stop`` and the best plan so far is returned; an exception it raises is re-raised.
    Raises NoSolutionError when no combination can be coordinated, LimitReachedError when
    stopped before a first plan."""

class PairFigureOutput(TypedDict):
    """What ``pair_figure`` returns: (i, j) index pairs of the pair's coordination space."""

    len_a: int
    len_b: int
    obstacles: list[tuple[int, int]]
    convexified: list[tuple[int, int]]
    reference: list[tuple[int, int]]
    critical: list[tuple[int, int]]

def pair_figure(
    grid: Grid, a: Sequence[Xyz], b: Sequence[Xyz], collision: str = "cell", envelope: EnvelopeArg | None = None
) -> PairFigureOutput:
    """The seed's Figure 6-7 layers of robots on paths ``a`` and ``b``."""

def dense_space(grid: Grid, paths: Sequence[Sequence[Xyz]]) -> tuple[list[int], list[list[int]]]:
    """(path lengths, blocked index tuples) of the dense coordination space of 2 or 3 paths
    (at most 50,000,000 states)."""

class PointOutput(TypedDict):
    """One point of a front."""

    arrivals: list[int]
    """Per robot, the step from which it stays at its goal."""
    schedules: list[list[int]]
    """Per robot, its path index at every step 0..=makespan."""
    orders: list[tuple[Xyz, int, int]]
    """(cell, first robot, second robot): which robot passed a shared cell first."""
    choice: list[int]
    """Per robot, the index of its candidate path."""

class FrontOutput(TypedDict):
    """What ``pareto_front`` returns."""

    points: list[PointOutput]
    """Sorted by sum of arrivals, then lexicographically; none dominates another."""
    exact: bool
    """No point can be missing (``approximations`` is empty)."""
    approximations: list[str]
    """Why points may be missing: "max_points", "time_limit", "cancelled", "node_limit",
    "backing_up_not_searched"."""
    work: int
    combinations_searched: int
    combinations_skipped: int

class MinSumOutput(TypedDict):
    """What ``min_sum_at_makespan`` returns."""

    point: PointOutput | None
    """None when no coordination has that makespan, or the stop came first."""
    proven: bool
    """The point is of minimal sum (so Pareto-optimal): the search was exact."""
    approximations: list[str]

def pareto_front(
    dims: Xyz,
    candidates: Sequence[Sequence[Sequence[Xyz]]],
    model: str = "cell",
    envelope: EnvelopeArg | None = None,
    backing_up: bool = True,
    max_points: int = 10_000,
    stop: Stop | None = None,
    over_combinations: bool = False,
    seed_choice: Sequence[int] | None = None,
) -> FrontOutput:
    """The Pareto front of arrival vectors of robots on their paths (cells of a grid of
    ``dims``); without ``over_combinations`` only each robot's first candidate, else the
    union over all combinations (at most 65,536), ``seed_choice`` first. At ``stop``'s
    deadline or cancel, the points so far, flagged "time_limit" or "cancelled"."""

def min_sum_at_makespan(
    dims: Xyz,
    paths: Sequence[Sequence[Xyz]],
    makespan: int,
    model: str = "cell",
    envelope: EnvelopeArg | None = None,
    backing_up: bool = True,
    stop: Stop | None = None,
) -> MinSumOutput:
    """A coordination of makespan ≤ ``makespan`` with minimal sum of arrivals."""

class MapfStats(TypedDict):
    """How the MAPF search went."""

    first_solution_s: float
    elapsed_s: float
    iterations: int
    nodes: int
    refinements_tried: int
    refinements_accepted: int
    exhausted: bool
    """LaCAM* emptied its open list: the search space is exhausted."""
    makespan_optimal: bool
    sum_of_costs_optimal: bool
    table_bytes: int
    search_bytes: int
    phases: MapfPhases

class MapfPhases(TypedDict):
    """Seconds per phase of the MAPF search."""

    tables: float
    """Distance tables to every start."""
    spread: float
    """Preferred paths spread over the map."""
    search: float
    """LaCAM* with PIBT."""
    prioritized: float
    """Prioritized planning, when the search had no plan in time (0 otherwise)."""
    refine: float
    """Large-neighbourhood refinement."""

class MapfOutput(TypedDict):
    """What ``solve_mapf`` returns."""

    cells: list[list[Xyz]]
    """Per robot, its cell at every step 0..=makespan."""
    arrivals: list[int]
    makespan: int
    sum_of_costs: int
    lower_bound_sum: int
    """Σ of the single-robot shortest distances."""
    lower_bound_max: int
    """Max of the single-robot shortest distances."""
    stats: MapfStats

def solve_mapf(
    grid: Grid,
    starts: Sequence[Xyz],
    goals: Sequence[Xyz],
    collision: str = "cell",
    envelope: EnvelopeArg | None = None,
    stop: Stop | None = None,
    seed: int = 0,
    objective: str = "soc",
    guidance: Sequence[Sequence[Xyz]] | None = None,
    progress: Callable[[str, float, int, int | None, int | None], bool] | None = None,
    refine: bool = True,
) -> MapfOutput:
    """LaCAM* with PIBT on the whole grid, then large-neighbourhood search, within ``stop``
    (None: until the configuration space is exhausted, small instances only).
    ``objective``: "soc" or "makespan" (what the improvement minimises).
    ``progress(phase, elapsed_s, nodes, makespan, soc)`` is called about every 0.1 s; a
    true return cancels ``stop``. Raises NoSolutionError when no plan exists,
    LimitReachedError when stopped before a first plan."""

# --- flight refinement (paretoswarm_core::flight; docs/flight.md) ---
# A piece: (duration s, [[8 x], [8 y], [8 z]] monomial coefficients, lowest degree first).
# A trajectory: (start s, pieces).

def refine_flight(
    grid: Grid,
    cell_size: list[float],
    origin: list[float],
    schedules: list[list[list[int]]],
    radii: list[float],
    wall: float,
    v_max: float,
    a_max: float,
    j_max: float,
    max_level: int = 4,
    tight_trains: bool = True,
    stop: Stop | None = None,
) -> dict: ...
def flight_clearance(
    trajectories: list[tuple[float, list[tuple[float, list[list[float]]]]]],
    radii: list[float],
    tolerance: float = 1e-4,
    cap: float = 2.0,
    stop: Stop | None = None,
) -> dict: ...
def flight_bounds(trajectories: list) -> list[tuple[float, int, int]]: ...
def flight_obstacle_contact(
    grid: Grid, cell_size: list[float], origin: list[float], trajectories: list, clearance: float, depth: int = 12
) -> tuple[int, int, float] | None: ...
