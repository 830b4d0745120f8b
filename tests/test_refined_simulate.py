"""simulate and a plan's refined flight: by default it flies the flight when the plan
carries one and the steps (the protocol) otherwise; a step mode asked of a plan with a
flight says in one line what it flies."""

from __future__ import annotations

import dataclasses
import json

from cli_run import run_cli
from conftest import FIXTURES
from paretoswarm.plan import Plan

TINY = FIXTURES / "tiny-2d-refined.plan.json"


def test_simulate_flies_the_refined_flight_by_default(capsys):
    code, out, err = run_cli(capsys, "simulate", TINY, "--noise", "0")
    assert code == 0, err
    assert "flight under delays" in out and "waypoint advances" not in out


def test_a_step_mode_asked_of_a_plan_with_a_flight_says_what_it_flies(capsys):
    code, out, err = run_cli(capsys, "simulate", TINY, "--noise", "0", "--mode", "trajectory")
    assert code == 0, err
    assert "trajectory" in out and "waypoint advances" in out
    notes = [line for line in out.splitlines() if line.startswith("note: --mode trajectory flies the plan's steps")]
    assert len(notes) == 1


def test_a_plan_without_a_flight_flies_its_steps_by_default(capsys, tmp_path):
    bare = tmp_path / "bare.json"
    dataclasses.replace(Plan.load(TINY), flight=None).save(bare)
    code, out, err = run_cli(capsys, "simulate", bare, "--noise", "0")
    assert code == 0, err
    assert "protocol" in out and "note:" not in out


def test_a_one_robot_plan_names_no_pair(tmp_path, capsys):
    """A plan of one drone has no closest pair: check and simulate say so, instead of naming
    the drone with itself, an empty pair or an infinite distance."""
    import yaml
    from cli_run import run_cli
    from paretoswarm.examples import example_path

    scenario = yaml.safe_load(example_path("doughnut.yaml").read_text())
    scenario["map"] = str(example_path("doughnut.map"))
    scenario["robots"] = scenario["robots"][:1]
    (tmp_path / "one.yaml").write_text(yaml.safe_dump(scenario))
    plan = tmp_path / "plan.json"
    assert run_cli(capsys, "plan", tmp_path / "one.yaml", "-o", plan, "-q")[0] == 0
    name = scenario["robots"][0]["name"]
    for args in (["check", plan], ["simulate", plan], ["simulate", plan, "--mode", "adg"]):
        code, out, err = run_cli(capsys, *args)
        assert code == 0, err
        assert "one robot, no pair" in out, out
        assert f"{name} and {name}" not in out and "( and )" not in out and " inf" not in out, out


def test_drones_the_coordination_rotates_in_one_step_get_a_flight_every_command_flies(tmp_path, capsys):
    """The seed's fixed-path coordination moves four drones round a square in one step (each
    onto the corner the next one leaves: makespan 1). No order of them fits; the flight
    flies them together on one clock, and check, simulate and export read that flight."""
    (tmp_path / "sq.map").write_text("1,1,1,1,1,1\n" + "1,0,0,0,0,1\n" * 4 + "1,1,1,1,1,1\n")
    corners = [(2, 2), (3, 2), (3, 3), (2, 3)]
    robots = "".join(
        f"  - {{name: {n}, start: [{a[0]}, {a[1]}, 0], goal: [{b[0]}, {b[1]}, 0]}}\n"
        for n, a, b in zip(("sw", "se", "ne", "nw"), corners, corners[1:] + corners[:1], strict=True)
    )
    (tmp_path / "s.yaml").write_text("map: sq.map\nrobots:\n" + robots)
    plan = tmp_path / "p.json"
    code, out, err = run_cli(capsys, "plan", tmp_path / "s.yaml", "--robot", "crazyflie", "-o", plan)
    assert code == 0, err
    assert "makespan 1" in out and "sw, se, ne, nw rotate in one step: flown together" in out, out
    assert "no refined flight" not in err, err
    flight = Plan.load(plan).flight
    assert flight is not None and len(flight["rings"]) == 1
    code, out, err = run_cli(capsys, "check", plan)
    assert code == 0, err
    for seed in ("1", "2", "3"):
        code, out, err = run_cli(capsys, "simulate", plan, "--seed", seed)
        assert code == 0 and "flight under delays" in out and "completed" in out, (out, err)
    code, out, err = run_cli(capsys, "export", "crazyswarm2", plan, "--out", tmp_path / "cs2")
    assert code == 0, err
    assert json.loads((tmp_path / "cs2" / "flight.json").read_text())["source"] == "refined flight"
