"""The refinement benchmark's lower bound of a solo flight through its cells
(bench/bench_refine.py), against closed forms."""

from __future__ import annotations

import importlib
import math
from pathlib import Path
from types import SimpleNamespace

import pytest

BENCH = Path(__file__).resolve().parents[1] / "bench"


@pytest.fixture
def bench(monkeypatch):
    monkeypatch.syspath_prepend(str(BENCH))
    return importlib.import_module("bench_refine")


def plan_of(schedule, cell=1.0, margin=0.1, v=1.0, a=2.0):
    fleet = SimpleNamespace(margin=SimpleNamespace(total=margin), dynamics=SimpleNamespace(speed=v, acceleration=a))
    robot = SimpleNamespace(schedule=schedule)
    return SimpleNamespace(cell_size=(cell,) * 3, origin=(0.0, 0.0, 0.0), fleet=fleet, robots=[robot]), robot


def test_a_straight_route_is_its_own_shortest_path(bench):
    plan, robot = plan_of([(k, 0, 0) for k in range(5)] + [(4, 0, 0)])
    assert bench.shortest_through_cells(plan, robot) == pytest.approx(4.0, abs=1e-6)
    # 4 m rest to rest at 1 m/s and 2 m/s²: at least 4 / 1 + 1 / 2
    assert bench.solo_lower(plan) == pytest.approx(4.5, abs=1e-6)


def test_a_corner_is_cut_as_far_as_the_wall_clearance_lets_it(bench):
    # from (0, 0) by (1, 0) to (1, 1): the path bends at the corner of the middle cell's
    # free part, (0.5 + w, 0.5 - w)
    w = 0.1
    plan, robot = plan_of([(0, 0, 0), (1, 0, 0), (1, 1, 0)], margin=w)
    want = 2 * math.hypot(0.5 + w, 0.5 - w)
    assert bench.shortest_through_cells(plan, robot) == pytest.approx(want, abs=1e-6)
    assert math.sqrt(2) < want < 2.0


def test_a_short_route_never_reaches_full_speed(bench):
    plan, robot = plan_of([(0, 0, 0), (1, 0, 0)], cell=0.2)
    # 0.2 m < v² / a = 0.5 m: the bound is the bang-bang time 2 sqrt(L / a)
    assert bench.solo_lower(plan) == pytest.approx(2 * math.sqrt(0.2 / 2.0), abs=1e-6)
