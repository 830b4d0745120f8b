"""The envelope grown by the expected tracking error, from the scenario's localization system."""

from __future__ import annotations

import numpy as np
import paretoswarm as ps
import pytest
from paretoswarm.execution.localization import SYSTEMS
from paretoswarm.scenario import CollisionOptions, PlannerOptions, Robot, Scenario


def corridor(localization=None, margin=None, cell=0.2) -> Scenario:
    """A drone through a corridor one cell wide (walls on both sides in y)."""
    blocked = np.zeros((6, 3, 1), dtype=bool)
    blocked[1:5, 0, 0] = blocked[1:5, 2, 0] = True
    world = ps.World(blocked, cell_size=(cell, cell, cell))
    robots = [Robot("a", (0, 1, 0), (5, 1, 0))]
    collision = CollisionOptions(model="envelope", localization=localization, margin=margin)
    return Scenario(world, robots, PlannerOptions(paths=1), collision)


def test_the_margin_defaults_to_the_localization_systems_figure():
    assert CollisionOptions().grown_margin == 0.0
    for name, system in SYSTEMS.items():
        assert CollisionOptions(localization=name).grown_margin == system.margin
        assert system.margin >= 2.5 * system.noise  # a few sigma of the noise the simulator draws
    assert CollisionOptions(localization="loco", margin=0.01).grown_margin == 0.01


def test_a_plan_is_made_with_the_grown_envelope(tmp_path):
    plan = ps.plan(corridor(localization="mocap"))
    assert plan.envelope == pytest.approx((0.15 + 0.015, 0.30 + 0.015))
    assert plan.solver["margin"] == 0.015


def test_a_passage_that_cannot_hold_the_grown_envelope_is_refused_by_name():
    with pytest.raises(ps.NoSolutionError, match=r"passage at cell \(1, 1, 0\).*grown by 0.1 m"):
        ps.plan(corridor(margin=0.1))  # half the 0.2 m cell: the drone would touch the walls
    ps.plan(corridor(margin=0.09))  # just fits


def test_the_simulator_names_the_same_systems(tmp_path):
    import subprocess
    import sys

    ps.plan(corridor(localization="lighthouse")).save(tmp_path / "p.json")
    cmd = [sys.executable, "-m", "paretoswarm.cli", "simulate", str(tmp_path / "p.json"), "--mode", "adg"]
    done = subprocess.run([*cmd, "--localization", "lighthouse"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "adg, noise 0.02 m: completed" in done.stdout
