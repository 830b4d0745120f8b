"""Type stub of the native module ``paretoswarm._core`` (crates/paretoswarm-py).

Cells are (x, y, z) grid indices; times in seconds; lengths in cells. Errors are raised as
the classes of ``paretoswarm.errors`` (InvalidInputError, NoSolutionError, LimitReachedError).
"""

from collections.abc import Callable, Sequence

Xyz = tuple[int, int, int]
EnvelopeArg = tuple[tuple[float, float, float], tuple[float, float, float]]

__version__: str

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
    """Every planner as (name, family, summary), the default first."""

def candidate_paths(
    grid: Grid,
    queries: Sequence[tuple[Xyz, Xyz]],
    k: int = 1,
    penalty: float = 2.0,
    heuristic: str = "l1",
    threads: int | None = None,
) -> list[list[list[Xyz]] | tuple[str, str]]:
    """Per query, its candidate paths, or (error class name, message)."""

def coordinate(
    grid: Grid,
    candidates: Sequence[Sequence[Sequence[Xyz]]],
    names: Sequence[str],
    solver: str = "auto",
    collision: str = "cell",
    envelope: EnvelopeArg | None = None,
    time_limit: float | None = None,
    auto_budget: int = 1_000_000,
    progress: Callable[[str, int, int | None, float], bool] | None = None,
) -> dict:
    """Branch and bound over candidate combinations; a dict of choice, schedules (path
    indices per step), arrivals, makespan, sum_of_costs and the search's statistics."""

def pair_figure(
    grid: Grid, a: Sequence[Xyz], b: Sequence[Xyz], collision: str = "cell", envelope: EnvelopeArg | None = None
) -> dict: ...
def dense_space(grid: Grid, paths: Sequence[Sequence[Xyz]]) -> tuple[list[int], list[list[int]]]: ...

class ParetoCancel:
    """A flag that stops a running `pareto_front` (it then returns the points so far)."""
    def __init__(self) -> None: ...
    def set(self) -> None: ...
    def is_set(self) -> bool: ...

def pareto_front(
    dims: Xyz,
    candidates: Sequence[Sequence[Sequence[Xyz]]],
    model: str = "cell",
    envelope: EnvelopeArg | None = None,
    backing_up: bool = True,
    max_points: int = 10_000,
    time_limit: float | None = None,
    over_combinations: bool = False,
    seed_choice: Sequence[int] | None = None,
    cancel: ParetoCancel | None = None,
) -> dict:
    """The Pareto front of arrival vectors: a dict of points (arrivals, schedules as path
    indices per step, orders as (cell, first, second), choice), exact, approximations,
    work, combinations_searched, combinations_skipped."""

def min_sum_at_makespan(
    dims: Xyz,
    paths: Sequence[Sequence[Xyz]],
    makespan: int,
    model: str = "cell",
    envelope: EnvelopeArg | None = None,
    backing_up: bool = True,
    time_limit: float | None = None,
) -> dict:
    """A coordination of makespan ≤ ``makespan`` with minimal sum of arrivals: a dict of
    point (or None), proven and approximations."""
