"""simulate and a plan's refined flight: by default it flies the flight when the plan
carries one and the steps (the protocol) otherwise; a step mode asked of a plan with a
flight says in one line what it flies."""

from __future__ import annotations

import dataclasses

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
