"""The simulator's completion rule under noise: every robot reports its goal reached on its
own (as the seed's protocol takes each report), so a fleet that has flown its plan
completes however many robots it has."""

from __future__ import annotations

import pytest
from paretoswarm.execution.sim import simulate
from paretoswarm.plan import Plan, RobotPlan


def parallel_plan(robots: int) -> Plan:
    """``robots`` robots side by side, each two cells ahead (1 m cells, the cell model)."""
    plans = []
    for k in range(robots):
        cells = [(x, 2 * k, 0) for x in range(3)]
        plans.append(RobotPlan(f"r{k}", cells[0], cells[-1], cells, 0, cells, 2))
    return Plan(None, (1.0, 1.0, 1.0), (0.0, 0.0, 0.0), "cell", 2, 2 * robots, 2, plans)


@pytest.mark.parametrize("mode", ["trajectory", "adg", "protocol"])
def test_a_noisy_fleet_that_flew_its_plan_completes(mode):
    # σ = tolerance: one measurement in five is within it, twelve together once in 2e8
    # ticks; the run's horizon is a few thousand ticks.
    result = simulate(parallel_plan(12), mode=mode, noise=0.05, tolerance=0.05, seed=3)
    assert result.completed
    assert result.completion_time < 20.0
