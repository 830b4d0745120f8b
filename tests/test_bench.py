"""The benchmark scripts stay importable: `make bench` imports them all before it runs one."""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "bench"


@pytest.mark.parametrize("name", sorted(p.stem for p in BENCH.glob("*.py")))
def test_every_benchmark_module_imports(name, monkeypatch):
    monkeypatch.syspath_prepend(str(BENCH))
    module = importlib.import_module(name)
    assert module.__file__ and Path(module.__file__).parent == BENCH
    sys.modules.pop(name, None)


def test_run_lists_every_benchmark(monkeypatch):
    monkeypatch.syspath_prepend(str(BENCH))
    run = importlib.import_module("run")
    assert {"astar", "coordination", "mapf", "pareto", "flight", "reliability"} <= set(run.BENCHMARKS)
    assert all(callable(f) for f in run.BENCHMARKS.values())
