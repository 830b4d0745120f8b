"""The tracking allowance of the drones' margin (`fleet.TRACKING_ERROR_M`) covers what the
simulator's controller actually deviates from its setpoint under the default noise."""

from __future__ import annotations

import pytest
from paretoswarm.execution.sim import simulate
from paretoswarm.fleet import TRACKING_ERROR_M, drone_fleet
from paretoswarm.plan import Plan, RobotPlan


def zigzag_plan() -> Plan:
    """Three default drones (0.2 m cells, Lighthouse noise) flying runs with right-angle
    turns in x, y and z at full speed, a metre apart."""
    legs = [(1, 0, 0)] * 6 + [(0, 1, 0)] * 3 + [(0, 0, 1)] * 3 + [(-1, 0, 0)] * 6 + [(0, -1, 0)] * 3
    robots = []
    for k in range(3):
        cells = [(1, 1 + 5 * k, 1)]
        for d in legs:
            cells.append(tuple(c + s for c, s in zip(cells[-1], d, strict=True)))
        robots.append(RobotPlan(f"cf{k}", cells[0], cells[-1], cells, 0, cells, len(cells) - 1))
    steps = len(legs)
    return Plan(None, (0.2, 0.2, 0.2), (0.0, 0.0, 0.0), drone_fleet(), steps, 3 * steps, steps, robots)


@pytest.mark.parametrize("mode", ["trajectory", "adg"])
def test_the_tracking_allowance_covers_the_simulated_tracking_error(mode):
    # The 99.9th percentile of |true position - setpoint| over every tick and robot, for each
    # of two noise seeds: a robot spends at most one tick in a thousand beyond the allowance.
    plan = zigzag_plan()
    assert plan.fleet.margin.noise == 0.02  # the default: Lighthouse's σ
    runs = [simulate(plan, mode=mode, seed=seed) for seed in range(2)]
    assert all(r.completed for r in runs)
    worst = max(r.tracking_p999 for r in runs)
    assert 0 < worst <= TRACKING_ERROR_M, f"p99.9 tracking error {worst:.4f} m"


def test_the_tracking_error_grows_with_the_noise():
    # The measure is not vacuous: without noise the feed-forward controller tracks the
    # smooth reference within 2 mm; under Loco's σ of 0.10 m it is beyond the allowance,
    # which is Lighthouse's (the default), not Loco's.
    quiet = simulate(zigzag_plan(), mode="trajectory", seed=0, noise=0.0).tracking_p999
    loco = simulate(zigzag_plan(), mode="trajectory", seed=0, noise=0.10).tracking_p999
    assert quiet < 0.0025 < TRACKING_ERROR_M < loco
