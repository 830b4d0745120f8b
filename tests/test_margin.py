"""The envelope grown by the expected tracking error, from the scenario's localization system."""

from __future__ import annotations

import numpy as np
import paretoswarm as ps
import pytest
from paretoswarm.fleet import LOCALIZATION, Margin
from paretoswarm.request import Request
from paretoswarm.scenario import Robot, Scenario, make_scenario


def corridor(localization=None, margin=None, cell=0.2) -> Scenario:
    """A drone through a corridor one cell wide (walls on both sides in y)."""
    blocked = np.zeros((6, 3, 1), dtype=bool)
    blocked[1:5, 0, 0] = blocked[1:5, 2, 0] = True
    world = ps.World(blocked, cell_size=(cell, cell, cell))
    robots = [Robot("a", (0, 1, 0), (5, 1, 0))]
    return make_scenario(
        world,
        robots,
        request=Request(paths=1),
        robot="crazyflie",
        localization=localization,
        margin=margin,
        tracking=0.0,
    )


def test_the_margin_defaults_to_the_localization_systems_figure():
    assert Margin().total == 0.0
    for name, system in LOCALIZATION.items():
        assert Margin(name).total == system.margin
        assert system.margin >= 2.5 * system.noise  # a few sigma of the noise the simulator draws
    assert Margin("loco", given=0.01).total == 0.01
    assert Margin("lighthouse", tracking=0.02).total == pytest.approx(0.08)


def test_a_plan_is_made_with_the_grown_envelope(tmp_path):
    plan = ps.plan(corridor(localization="mocap"))
    assert plan.envelope == pytest.approx((0.15 + 0.03, 0.30 + 0.03))  # each drone may be 0.015 m off
    assert plan.margin == 0.015 and plan.fleet.margin.localization == "mocap"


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
