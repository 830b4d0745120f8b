"""The decentralized force method: head-on, crossing and corridor cases with
asserted outcomes, including the documented failure."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import paretoswarm as ps
import pytest
from paretoswarm.baselines.force import ForceParams, simulate_force
from paretoswarm.examples import example_path
from paretoswarm.request import Request
from paretoswarm.scenario import Robot, make_scenario


def room(nx, ny, walls=()):
    blocked = np.zeros((nx, ny, 1), dtype=bool)
    for cell in walls:
        blocked[cell] = True
    return ps.World(blocked, cell_size=(0.2, 0.2, 0.2))


def fly(world, pairs, **kw):
    robots = [Robot(f"r{i}", s, g) for i, (s, g) in enumerate(pairs)]
    return simulate_force(make_scenario(world, robots, request=Request(paths=1), robot="crazyflie"), **kw)


def test_head_on_robots_pass_side_by_side_without_contact():
    r = fly(room(14, 7), [((1, 3, 0), (12, 3, 0)), ((12, 3, 0), (1, 3, 0))])
    assert r.success and r.intrusions == [] and r.obstacle_contacts == []
    assert r.min_clearance >= 1.0
    # they left their common line to pass: each flew more than the 2.2 m of its path
    assert all(d > 2.2 for d in r.distance.values())
    assert np.abs(r.trajectories[:, :, 1] - r.trajectories[0, 0, 1]).max() > 0.1


def test_crossing_robots_both_arrive():
    r = fly(room(14, 7), [((1, 3, 0), (12, 3, 0)), ((6, 0, 0), (6, 6, 0))])
    assert r.success and r.intrusions == [] and r.obstacle_contacts == []


def test_a_one_cell_corridor_defeats_the_method():
    # The documented failure: head on in a corridor one cell wide there is no room to
    # pass; the robots squeeze past each other through the walls.
    walls = [(x, y, 0) for x in range(3, 11) for y in (2, 4)]
    r = fly(room(14, 7, walls), [((1, 3, 0), (12, 3, 0)), ((12, 3, 0), (1, 3, 0))])
    assert r.obstacle_contacts, "the corridor case is expected to fail"


def test_without_robot_repulsion_head_on_robots_collide():
    r = fly(room(14, 7), [((1, 3, 0), (12, 3, 0)), ((12, 3, 0), (1, 3, 0))], params=ForceParams(robot_gain=0.0))
    assert r.intrusions and r.min_separation < 0.15  # they fly through each other


def test_the_method_stops_at_the_goals_and_measures_in_metres():
    world = room(8, 3)
    r = fly(world, [((1, 1, 0), (6, 1, 0))])
    assert r.success
    end = r.trajectories[0, -1]
    assert np.linalg.norm(end - (np.array(world.origin) + np.array([6, 1, 0]) * 0.2)) <= 0.05
    assert r.distance["r0"] == pytest.approx(1.0, abs=0.1)  # 5 cells of 0.2 m
    assert r.completion_time < 10


def test_bad_parameters_are_one_line_errors():
    with pytest.raises(ps.InvalidInputError, match="sensing_radius must be positive"):
        ForceParams(sensing_radius=0)


def test_cli_simulates_the_force_method_and_refuses_a_plan(tmp_path):
    scenario = str(example_path("doughnut.yaml"))
    run = [sys.executable, "-m", "paretoswarm.cli", "simulate"]
    result = subprocess.run([*run, scenario, "--method", "force", "--noise", "0"], capture_output=True, text=True)
    assert "force method" in result.stdout and "Traceback" not in result.stderr
    assert result.returncode in (0, 1)
    plan = ps.plan(ps.load_scenario(scenario))
    plan.save(tmp_path / "p.json")
    bad = subprocess.run([*run, str(tmp_path / "p.json"), "--method", "force"], capture_output=True, text=True)
    assert bad.returncode == 2 and "flies a scenario YAML" in bad.stderr


def test_random_rooms_are_reproducible_and_valid():
    from paretoswarm.generate import random_room

    a, b = random_room(3), random_room(3)
    assert [(r.start, r.goal) for r in a.robots] == [(r.start, r.goal) for r in b.robots]
    assert np.array_equal(a.world.blocked, b.world.blocked)
    assert a.world.dims[2] > 1 and len(a.robots) == 5


def test_random_rooms_place_no_two_drones_inside_each_others_grown_envelope():
    # Random distinct cells 0.3 m apart are inside the default fleet's grown envelope
    # (0.47 m across): such a room had no plan, and the comparison counted it as failed.
    from paretoswarm.execution.safety import Envelope
    from paretoswarm.generate import random_room

    for seed in range(30):
        sc = random_room(seed)
        radii = Envelope.kept(sc.fleet).radii
        for cells in ([r.start for r in sc.robots], [r.goal for r in sc.robots]):
            at = np.array(cells) * np.array(sc.world.cell_size)
            gaps = np.abs(at[:, None] - at[None]) / radii
            apart = np.linalg.norm(gaps, axis=2) + np.eye(len(at)) * 9
            assert apart.min() > 1.0, (seed, cells)


def test_compare_measures_both_methods_the_same_way(tmp_path):
    from paretoswarm.formats import save_map
    from paretoswarm.sweep.compare import compare, plot_summary, scenario_instance, summary

    save_map(room(14, 7), tmp_path / "room.map", "movingai")
    (tmp_path / "head-on.yaml").write_text(
        "map: room.map\ncell_size: 0.2\nplanner: {paths: 2}\n"
        "robots:\n  - {name: a, start: [1, 3], goal: [12, 3]}\n  - {name: b, start: [12, 3], goal: [1, 3]}\n"
    )
    rows = summary(compare({"head-on": scenario_instance(tmp_path / "head-on.yaml")}, seeds=2, noise=0.0))
    assert [r["method"] for r in rows] == ["plan", "force"]
    for r in rows:
        assert r["runs"] == 2 and 0 <= r["success"] <= 1 and r["distance_m"] > 0
    plan_row = rows[0]
    assert plan_row["success"] == 1 and plan_row["runs_with_collision"] == 0
    out = plot_summary(rows, tmp_path / "cmp.png")
    assert out.stat().st_size > 1000


def test_a_comparison_without_noise_flies_both_methods_at_the_fleets_localization_noise():
    # The safe defaults plan a drone fleet for Lighthouse (sigma 0.02 m); a comparison that
    # flew them at another noise would measure a fleet the plan was not made for.
    from paretoswarm.fleet import LOCALIZATION
    from paretoswarm.sweep.kinds import run_compare

    run = {"source": "scenario", "scenario": str(example_path("doughnut.yaml")), "seed": 0, "noise": None,
           "solver": None, "options": "{}", "time_limit": 30.0, "threads": 1}  # fmt: skip
    lighthouse = LOCALIZATION["lighthouse"].noise
    assert run_compare(run | {"method": "force"}, 30.0)["noise_m"] == lighthouse
    assert run_compare(run | {"method": "plan"}, 30.0)["noise_m"] == lighthouse
    assert run_compare(run | {"method": "force", "noise": 0.1}, 30.0)["noise_m"] == 0.1


def test_cli_compare_writes_a_table_a_plot_and_csv(tmp_path):
    cmd = [sys.executable, "-m", "paretoswarm.cli", "compare", str(example_path("doughnut.yaml")), "--seeds", "1"]
    result = subprocess.run(
        [*cmd, "-o", str(tmp_path / "c.png"), "--csv", str(tmp_path / "c.csv")], capture_output=True, text=True
    )
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "c.png").exists() and "doughnut" in (tmp_path / "c.csv").read_text()


def test_a_force_simulation_renders_with_the_animation_code(tmp_path):
    from PIL import Image

    out = tmp_path / "force.gif"
    cmd = [sys.executable, "-m", "paretoswarm.cli", "simulate", str(example_path("doughnut.yaml")), "--method", "force"]
    result = subprocess.run([*cmd, "--noise", "0", "--render", str(out)], capture_output=True, text=True, timeout=300)
    assert "wrote" in result.stdout and "Traceback" not in result.stderr
    image = Image.open(out)
    assert image.n_frames > 10 and image.size == (640, 480)
