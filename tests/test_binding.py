"""The native module's edges: every entry point, given values of the right type but wrong
(cells outside the grid, negative or huge numbers, NaN and infinite floats, empty lists,
lists of mismatched lengths), raises an exception of `paretoswarm.errors` with one line
that says what is wrong — never a panic, an OverflowError or a hang; and a `Stop` stops
each long-running one."""

from __future__ import annotations

import ast
import math
import threading
import time
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from paretoswarm import _core
from paretoswarm.errors import InvalidInputError, LimitReachedError, NoSolutionError, ParetoswarmError

NAN, INF = math.nan, math.inf
#: Integers a cell coordinate or a count can be by mistake.
WRONG_INTS = [-1, -(2**31), 2**32, 2**63, 2**70]


def stub_keys(name: str) -> set[str]:
    """The keys of the TypedDict `name` as _core.pyi declares it (stubs are not imported)."""
    tree = ast.parse(Path(_core.__file__).with_name("_core.pyi").read_text())
    (cls,) = [n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == name]
    return {a.target.id for a in cls.body if isinstance(a, ast.AnnAssign)}


def open_grid(nx: int = 8, ny: int = 8, nz: int = 1) -> _core.Grid:
    return _core.Grid((nx, ny, nz), bytes(nx * ny * nz))


def row(y: int, x0: int, x1: int) -> list[tuple[int, int, int]]:
    step = 1 if x1 >= x0 else -1
    return [(x, y, 0) for x in range(x0, x1 + step, step)]


def cancelled() -> _core.Stop:
    stop = _core.Stop()
    stop.cancel()
    return stop


def one_line(err: pytest.ExceptionInfo) -> str:
    message = str(err.value)
    assert message and "\n" not in message, message
    return message


# --- Stop -----------------------------------------------------------------------------


@pytest.mark.parametrize("seconds", [0, 0.0, -1, -1e-9, NAN, -INF])
def test_a_stop_refuses_a_limit_that_is_not_a_positive_time(seconds):
    with pytest.raises(InvalidInputError) as err:
        _core.Stop(seconds)
    assert "time limit" in one_line(err)


@pytest.mark.parametrize("seconds", [None, INF])
def test_none_and_infinity_are_no_limit(seconds):
    stop = _core.Stop(seconds)
    assert stop.remaining() is None and not stop.expired() and not stop.cancelled
    assert stop.share(0.5).remaining() is None and stop.keeping(1.0).remaining() is None


def test_a_huge_limit_is_a_far_deadline():
    assert _core.Stop(1e300).remaining() > 1e8


def test_shares_keep_within_the_parent_and_share_its_flag():
    stop = _core.Stop(10.0)
    half, kept = stop.share(0.5), stop.keeping(4.0)
    assert 4.0 < half.remaining() <= 5.0 and 5.0 < kept.remaining() <= 6.0
    assert stop.keeping(INF).remaining() == 0.0 and stop.keeping(INF).expired()
    half.cancel()
    assert stop.cancelled and kept.cancelled and stop.expired() and "cancelled" in repr(stop)


@pytest.mark.parametrize("fraction", [NAN, -0.1, 1.5, INF])
def test_a_share_is_a_fraction_between_zero_and_one(fraction):
    with pytest.raises(InvalidInputError):
        _core.Stop(1.0).share(fraction)


@pytest.mark.parametrize("seconds", [NAN, -1.0, -INF])
def test_the_time_kept_is_not_negative(seconds):
    with pytest.raises(InvalidInputError):
        _core.Stop(1.0).keeping(seconds)


def test_a_short_stop_expires():
    stop = _core.Stop(0.01)
    time.sleep(0.03)
    assert stop.expired() and stop.remaining() == 0.0 and not stop.cancelled


# --- Grid and cells ---------------------------------------------------------------------


@pytest.mark.parametrize("dims", [(0, 1, 1), (-1, 2, 2), (2**32, 1, 1), (2**70, 1, 1), (70_000, 70_000, 1)])
def test_a_grid_refuses_impossible_dimensions(dims):
    with pytest.raises(InvalidInputError):
        _core.Grid(dims, b"")


def test_a_grid_needs_one_flag_per_cell():
    with pytest.raises(InvalidInputError) as err:
        _core.Grid((2, 2, 1), bytes(3))
    assert "4" in one_line(err)


@pytest.mark.parametrize("bad", WRONG_INTS + [8])
def test_cells_outside_the_grid_are_invalid_input_everywhere(bad):
    grid = open_grid()
    cell = (bad, 0, 0)
    calls = {
        "candidate_paths": lambda: _core.candidate_paths(grid, [(cell, (1, 1, 0))]),
        "coordinate": lambda: _core.coordinate(grid, [[[cell, (1, 0, 0)]]], ["a"]),
        "solve_mapf": lambda: _core.solve_mapf(grid, [cell], [(1, 1, 0)]),
        "guidance": lambda: _core.solve_mapf(grid, [(0, 0, 0)], [(1, 0, 0)], guidance=[[cell]]),
        "pareto_front": lambda: _core.pareto_front((8, 8, 1), [[[cell, (1, 0, 0)]]]),
        "min_sum_at_makespan": lambda: _core.min_sum_at_makespan((8, 8, 1), [[cell, (1, 0, 0)]], 5),
        "pair_figure": lambda: _core.pair_figure(grid, [cell], [(1, 0, 0)]),
        "dense_space": lambda: _core.dense_space(grid, [[cell], [(1, 0, 0)]]),
    }
    for name, call in calls.items():
        with pytest.raises(InvalidInputError) as err:
            call()
        message = one_line(err)
        assert "outside the grid" in message or "three integers" in message, (name, message)


@pytest.mark.parametrize("cell", [(1, 2), (1, 2, 3, 4), (0.5, 0, 0), ("a", 0, 0)])
def test_a_cell_is_three_integers(cell):
    with pytest.raises(InvalidInputError) as err:
        _core.candidate_paths(open_grid(), [(cell, (1, 1, 0))])
    assert "three integers" in one_line(err)


# --- candidate_paths ------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs",
    [
        {"k": 0},
        {"k": -1},
        {"k": 256},
        {"k": 2**70},
        {"penalty": NAN},
        {"penalty": INF},
        {"penalty": -1.0},
        {"heuristic": "l3"},
        {"threads": 0},
        {"threads": -2},
        {"threads": 10**6},
    ],
)
def test_candidate_paths_refuse_bad_options(kwargs):
    with pytest.raises(InvalidInputError):
        _core.candidate_paths(open_grid(), [((0, 0, 0), (7, 7, 0))], **kwargs)


def test_candidate_paths_of_no_query_are_none_and_a_stop_ends_the_call():
    assert _core.candidate_paths(open_grid(), []) == []
    with pytest.raises(LimitReachedError):
        _core.candidate_paths(open_grid(), [((0, 0, 0), (7, 7, 0))], k=3, stop=cancelled())


# --- coordinate -----------------------------------------------------------------------------


def crossing_candidates():
    """Two robots head-on in a row with a bypass for the first."""
    a = row(0, 0, 4)
    bypass = [(0, 0, 0), (0, 1, 0), (1, 1, 0), (2, 1, 0), (3, 1, 0), (4, 1, 0), (4, 0, 0)]
    return [[a, bypass], [row(0, 5, 1)]]


@pytest.mark.parametrize(
    "candidates, names",
    [
        ([], []),
        ([[]], ["a"]),
        ([[[]]], ["a"]),
        ([[row(0, 0, 3)] * 256], ["a"]),
        ([[row(0, 0, 3)], [row(1, 0, 3)]], ["a"]),
        ([[row(0, 0, 3)]], ["a", "b"]),
    ],
)
def test_coordinate_refuses_missing_or_mismatched_candidates(candidates, names):
    with pytest.raises(InvalidInputError) as err:
        _core.coordinate(open_grid(), candidates, names)
    one_line(err)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"solver": "mapf"},
        {"collision": "sphere"},
        {"collision": "envelope"},
        {"collision": "cell", "envelope": ((0.1, 0.1, 0.1), (0.3, 0.3, 0.3))},
        {"collision": "envelope", "envelope": ((NAN, 0.1, 0.1), (0.3, 0.3, 0.3))},
        {"collision": "envelope", "envelope": ((0.1, 0.1, 0.1), (INF, 0.3, 0.3))},
        {"collision": "envelope", "envelope": ((0.1, 0.1, 0.1), (-0.3, 0.3, 0.3))},
        {"collision": "envelope", "envelope": ((1e-300, 0.1, 0.1), (1e300, 0.3, 0.3))},
        {"collision": "envelope", "envelope": ((0.1, 0.1, 0.1), (1e6, 1e6, 1e6))},
        {"auto_budget": -1},
    ],
)
def test_coordinate_refuses_bad_options(kwargs):
    with pytest.raises(InvalidInputError) as err:
        _core.coordinate(open_grid(), crossing_candidates(), ["a", "b"], **kwargs)
    one_line(err)


def test_a_path_that_is_no_walk_on_the_grid_is_invalid():
    blocked = bytearray(64)
    blocked[2] = 1  # (2, 0, 0)
    grid = _core.Grid((8, 8, 1), bytes(blocked))
    for path in ([(0, 1, 0), (0, 3, 0)], [(1, 0, 0), (2, 0, 0), (3, 0, 0)], [(0, 1, 0), (0, 1, 0)]):
        with pytest.raises(InvalidInputError) as err:
            _core.coordinate(grid, [[path]], ["a"])
        assert "robot 0" in one_line(err)


def test_coordinate_stops_when_cancelled_and_a_progress_callback_cancels_its_stop():
    grid = open_grid()
    with pytest.raises(LimitReachedError):
        _core.coordinate(grid, crossing_candidates(), ["a", "b"], stop=cancelled())
    stop = _core.Stop()
    out = _core.coordinate(grid, crossing_candidates(), ["a", "b"], stop=stop, progress=lambda *_: True)
    assert stop.cancelled and out["choice"] == [1, 0]

    def raising(*_):
        raise KeyError("from the callback")

    with pytest.raises(KeyError):
        _core.coordinate(grid, crossing_candidates(), ["a", "b"], progress=raising)


def test_coordinate_returns_what_the_stub_describes():
    out = _core.coordinate(open_grid(), crossing_candidates(), ["a", "b"], stop=_core.Stop(10.0))
    assert set(out) == stub_keys("PlanOutput")
    assert out["choice"] == [1, 0] and out["proven_optimal"]


# --- solve_mapf -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "starts, goals, kwargs, error",
    [
        ([(0, 0, 0)], [], {}, InvalidInputError),
        ([(0, 0, 0), (0, 0, 0)], [(1, 0, 0), (2, 0, 0)], {}, NoSolutionError),
        ([(0, 0, 0)], [(1, 0, 0)], {"guidance": []}, InvalidInputError),
        ([(0, 0, 0)], [(1, 0, 0)], {"objective": "fastest"}, InvalidInputError),
        ([(0, 0, 0)], [(1, 0, 0)], {"seed": -1}, InvalidInputError),
        ([(0, 0, 0)], [(1, 0, 0)], {"seed": 2**64}, InvalidInputError),
        ([(0, 0, 0)], [(1, 0, 0)], {"stop": None, "collision": "envelope"}, InvalidInputError),
        ([(0, 0, 0)], [(7, 7, 0)], {"stop": cancelled()}, LimitReachedError),
    ],
)
def test_solve_mapf_refuses_bad_input(starts, goals, kwargs, error):
    with pytest.raises(error) as err:
        _core.solve_mapf(open_grid(), starts, goals, **kwargs)
    one_line(err)


def test_solve_mapf_of_no_robot_and_of_an_unreachable_goal():
    out = _core.solve_mapf(open_grid(), [], [])
    assert out["cells"] == [] and out["makespan"] == 0
    blocked = bytearray(64)
    for y in range(8):
        blocked[4 + 8 * y] = 1  # a wall at x = 4
    with pytest.raises(NoSolutionError):
        _core.solve_mapf(_core.Grid((8, 8, 1), bytes(blocked)), [(0, 0, 0)], [(7, 0, 0)])


def test_solve_mapf_returns_what_the_stub_describes():
    out = _core.solve_mapf(open_grid(), [(0, 0, 0), (7, 0, 0)], [(7, 0, 0), (0, 0, 0)], stop=_core.Stop(10.0))
    assert set(out) == stub_keys("MapfOutput")
    assert set(out["stats"]) == stub_keys("MapfStats")
    phases = out["stats"]["phases"]
    assert set(phases) == stub_keys("MapfPhases")
    assert all(v >= 0.0 for v in phases.values())
    assert sum(phases.values()) <= out["stats"]["elapsed_s"] + 1e-6, "the phases are parts of the search"


# --- pareto_front and min_sum_at_makespan ---------------------------------------------------


@pytest.mark.parametrize(
    "dims, candidates, kwargs",
    [
        ((0, 1, 1), [[row(0, 0, 1)]], {}),
        ((-1, 1, 1), [[row(0, 0, 1)]], {}),
        ((2**40, 2**40, 1), [[row(0, 0, 1)]], {}),
        ((8, 8, 1), [[]], {}),
        ((8, 8, 1), [[[]]], {}),
        ((8, 8, 1), [[row(0, 0, 3)], [row(0, 0, 2)]], {}),  # the same start
        ((8, 8, 1), [[[(0, 0, 0), (0, 0, 0), (1, 0, 0)]]], {}),
        ((8, 8, 1), [[row(0, 0, 3)]], {"max_points": 0}),
        ((8, 8, 1), [[row(0, 0, 3)]], {"max_points": -1}),
        ((8, 8, 1), [[row(0, 0, 3)]], {"model": "envelope"}),
        ((8, 8, 1), [[row(0, 0, 3)]], {"over_combinations": True, "seed_choice": [1]}),
        ((8, 8, 1), [[row(0, 0, 3)]], {"over_combinations": True, "seed_choice": [0, 0]}),
        ((8, 8, 1), [[row(0, 0, 3)]], {"over_combinations": True, "seed_choice": [-1]}),
        (
            (8, 8, 1),
            [[row(y, 0, 3), row(y, 0, 4)] for y in range(8)] + [[row(0, 5, 7)] * 2] * 9,
            {"over_combinations": True},
        ),
    ],
)
def test_pareto_front_refuses_bad_input(dims, candidates, kwargs):
    with pytest.raises(InvalidInputError) as err:
        _core.pareto_front(dims, candidates, **kwargs)
    one_line(err)


def funnel(n: int) -> tuple[tuple[int, int, int], list[list[tuple[int, int, int]]]]:
    """Grid dimensions and ``n`` robots through one cell (0, 0, 0), each on its own
    corridor of three cells before and after it: the front without backing up has n!
    points."""
    paths = [
        [(1 + 6 * r + k, 0, 0) for k in range(3)] + [(0, 0, 0)] + [(1 + 6 * r + k, 0, 0) for k in range(3, 6)]
        for r in range(n)
    ]
    return (1 + 6 * n, 1, 1), paths


def test_a_stopped_front_has_the_points_so_far_and_says_why():
    paths = [[row(0, 0, 4)], [row(1, 4, 0)]]
    front = _core.pareto_front((8, 8, 1), paths, stop=cancelled())
    assert front["approximations"] == ["cancelled"] and not front["exact"]
    assert set(front) == stub_keys("FrontOutput")
    exact = _core.pareto_front((8, 8, 1), paths, stop=_core.Stop(INF))
    assert exact["exact"] and set(exact["points"][0]) == stub_keys("PointOutput")


@pytest.mark.parametrize("makespan", [-1, 2**64])
def test_min_sum_refuses_a_makespan_that_is_no_count(makespan):
    with pytest.raises(InvalidInputError):
        _core.min_sum_at_makespan((8, 8, 1), [row(0, 0, 3)], makespan)


def test_min_sum_with_no_limit_or_a_huge_makespan_and_when_cancelled():
    paths = [row(0, 0, 4), row(1, 0, 4)]
    for stop in (None, _core.Stop(INF)):
        found = _core.min_sum_at_makespan((8, 8, 1), paths, 2**62, stop=stop)
        assert found["proven"] and found["point"]["arrivals"] == [4, 4]
    assert set(found) == stub_keys("MinSumOutput")
    stopped = _core.min_sum_at_makespan((8, 8, 1), paths, 10, stop=cancelled())
    assert not stopped["proven"] and "cancelled" in stopped["approximations"]
    with pytest.raises(InvalidInputError):
        _core.min_sum_at_makespan((8, 8, 1), [], 3, model="strict", envelope=((1, 1, 1), (1, 1, 1)))


def test_a_stop_cancelled_from_another_thread_ends_a_long_front():
    # Without backing up, robots through one cell: far more points than 100 ms can find.
    stop = _core.Stop()
    threading.Timer(0.1, stop.cancel).start()
    started = time.perf_counter()
    dims, paths = funnel(9)
    front = _core.pareto_front(dims, [[p] for p in paths], backing_up=False, max_points=10**9, stop=stop)
    assert time.perf_counter() - started < 5.0, "the GIL was released and the flag polled"
    assert "cancelled" in front["approximations"]


# --- any value at all ------------------------------------------------------------------------

ints = st.one_of(st.integers(-3, 10), st.sampled_from(WRONG_INTS))
cells = st.tuples(ints, ints, st.integers(-1, 2))
floats = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([0.0, -0.0, 1e-300, 1e300]))
paths = st.lists(cells, max_size=6)


@settings(max_examples=100, deadline=None)
@given(
    starts=st.lists(cells, max_size=4),
    goals=st.lists(cells, max_size=4),
    candidates=st.lists(st.lists(paths, max_size=3), max_size=4),
    radii=st.tuples(floats, floats, floats),
    seconds=st.one_of(st.none(), floats),
    count=ints,
)
def test_no_value_crashes_an_entry_point(starts, goals, candidates, radii, seconds, count):
    """Whatever the values, each call returns or raises a paretoswarm error (a small grid
    and a stop of 0.1 s keep every call short)."""
    grid = open_grid(6, 6, 2)
    envelope = ((0.1, 0.1, 0.1), radii)

    def stop():
        return _core.Stop(0.1)

    names = [f"r{k}" for k in range(len(candidates))]
    calls = [
        lambda: _core.Stop(seconds),
        lambda: _core.candidate_paths(grid, list(zip(starts, goals, strict=False)), k=count, stop=stop()),
        lambda: _core.coordinate(grid, candidates, names, stop=stop(), auto_budget=count),
        lambda: _core.coordinate(grid, candidates, names, collision="envelope", envelope=envelope, stop=stop()),
        lambda: _core.solve_mapf(grid, starts, goals, stop=stop(), seed=count),
        lambda: _core.solve_mapf(grid, starts, goals, collision="envelope", envelope=envelope, stop=stop()),
        lambda: _core.pareto_front((6, 6, 2), candidates, max_points=count, stop=stop()),
        lambda: _core.pareto_front((6, 6, 2), candidates, over_combinations=True, stop=stop()),
        lambda: _core.pareto_front((6, 6, 2), candidates, model="envelope", envelope=envelope, stop=stop()),
        lambda: _core.min_sum_at_makespan((6, 6, 2), [c[0] for c in candidates if c], count, stop=stop()),
        lambda: _core.pair_figure(grid, starts, goals),
        lambda: _core.dense_space(grid, [starts, goals]),
    ]
    for call in calls:
        try:
            call()
        except ParetoswarmError as e:
            assert str(e) and "\n" not in str(e)
