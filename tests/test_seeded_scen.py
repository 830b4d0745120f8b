"""bench/seeded_scen.py: the same map, rows and seed give the same scenario; its pairs lie in
the map's largest 4-connected component, starts distinct, goals distinct, each row's last
column the breadth-first distance of the pair; paretoswarm's scenario reader takes it."""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
MAP = REPO / "tests" / "data" / "movingai" / "maze-32-32-2.map"


@pytest.fixture
def seeded(monkeypatch):
    monkeypatch.syspath_prepend(str(REPO / "bench"))
    module = importlib.import_module("seeded_scen")
    yield module
    sys.modules.pop("seeded_scen", None)


def test_a_seed_gives_one_scenario_of_distinct_reachable_pairs(seeded, tmp_path):
    from paretoswarm.formats.movingai import read_movingai_map, read_movingai_scen

    out = tmp_path / "maze-seeded.scen"
    seeded.main([str(MAP), str(out), "--rows", "40", "--seed", "3"])
    text = out.read_text()
    assert text == seeded.scenario_text(MAP, 40, 3)
    assert text != seeded.scenario_text(MAP, 40, 4)
    world = read_movingai_map(MAP)
    rows = read_movingai_scen(out, world)
    assert len(rows) == 40
    starts = [tuple(r.start[:2]) for r in rows]
    goals = [tuple(r.goal[:2]) for r in rows]
    assert len(set(starts)) == 40 and len(set(goals)) == 40
    # The planner's own search as the oracle: its grid's components, its shortest paths.
    from paretoswarm._core import Grid, candidate_paths

    grid = Grid(world.blocked.shape, world.blocked.astype("uint8").tobytes(order="F"))
    raw, sizes = grid.components()
    labels = np.frombuffer(raw, dtype="<u4")
    width = world.blocked.shape[0]
    label = {xy: int(labels[xy[0] + width * xy[1]]) for xy in starts + goals}
    assert len(set(label.values())) == 1 and sizes[next(iter(label.values()))] == max(sizes)
    paths = candidate_paths(grid, [((*s, 0), (*g, 0)) for s, g in zip(starts, goals, strict=True)])
    for line, found in zip(text.splitlines()[1:], paths, strict=True):
        assert int(line.split("\t")[-1]) == len(found[0]) - 1
