"""The option matrix: every option a user can ask for — the collision model and margins,
the planner, candidate paths, the objective, a priority or weights, the seed and the time
limit — is honoured by every later step (validate under the model asked, check, simulate,
every export) or refused in one line. Drawn over random small scenarios."""

from __future__ import annotations

import json

import numpy as np
import paretoswarm as ps
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from paretoswarm.cli import main
from paretoswarm.execution.check import check_plan
from paretoswarm.execution.sim import simulate
from paretoswarm.export import EXPORTERS, export_plan
from paretoswarm.plan import Plan
from paretoswarm.request import SOLVERS
from paretoswarm.scenario import Robot, make_scenario
from paretoswarm.validate import validate_plan

FLEET = st.fixed_dictionaries(
    {
        "robot": st.sampled_from([None, "crazyflie", "point"]),
        "collision": st.sampled_from([None, "cell", "strict", "envelope"]),
        "localization": st.sampled_from([None, "mocap", "lighthouse"]),
        "margin": st.sampled_from([None, 0.0, 0.01]),
    }
)


@st.composite
def scenarios(draw):
    """2-3 robots in a random room of 5 x 5 x 1..3 cells of 0.5 m (a 3D one is a drone room)."""
    planes = draw(st.sampled_from([1, 3]))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    blocked = rng.random((5, 5, planes)) < 0.15
    world = ps.World(blocked, cell_size=(0.5, 0.5, 0.5), origin=(0.0, 0.0, 0.5))
    labels, sizes = world.components
    cells = [tuple(int(v) for v in c) for c in np.argwhere(labels == int(np.argmax(sizes)))] if sizes else []
    if len(cells) < 6:
        return None
    n = draw(st.integers(2, 3))
    picks = draw(st.permutations(range(len(cells))))
    robots = [Robot(f"r{i}", cells[picks[i]], cells[picks[n + i]]) for i in range(n)]
    return make_scenario(world, robots, metric=True)


def requests(names):
    return st.fixed_dictionaries(
        {
            "solver": st.sampled_from(SOLVERS),
            "paths": st.integers(1, 3),
            "objective": st.sampled_from([None, "makespan", "sum", "lexicographic"]),
            "priority": st.one_of(st.none(), st.lists(st.sampled_from(names), min_size=1, max_size=2, unique=True)),
            "weights": st.one_of(st.none(), st.dictionaries(st.sampled_from(names), st.sampled_from([0.0, 1.0, 3.0]))),
            "seed": st.integers(0, 3),
            "time_limit": st.sampled_from([5.0, float("inf")]),
        }
    )


def one_line(error: Exception) -> bool:
    text = str(error)
    return bool(text) and "\n" not in text and "Traceback" not in text


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(data=st.data())
def test_every_option_is_honoured_by_every_later_step_or_refused_in_one_line(data, tmp_path_factory):
    sc = data.draw(scenarios())
    if sc is None:
        return
    choices, options = data.draw(FLEET), data.draw(requests(sc.names))
    try:
        asked = sc.with_fleet(**choices).with_request(**options)
        p = ps.plan(asked)
    except ps.ParetoswarmError as e:  # refused, or no plan under the model asked for
        assert one_line(e), e
        return
    # The plan is made for exactly what was asked, and says so.
    assert p.fleet == asked.fleet and p.request == asked.request
    assert validate_plan(p, sc.world.blocked) == [], "under the plan's own collision model"
    ran = p.planner["ran"]
    if options["solver"] == "mapf":
        assert ran.startswith("mapf")
    elif options["solver"] != "auto":
        assert ran.startswith("coordination"), ran
    request = asked.request
    if request.priority or request.weights or request.objective == "lexicographic":
        assert p.planner["choice"]["priority"] == list(request.priority)
        assert p.planner["choice"]["weights"] == request.weight_map
    # Later steps read it from the file, unchanged.
    folder = tmp_path_factory.mktemp("matrix")
    again = Plan.load(p.save(folder / "plan.json"))
    assert again.fleet == p.fleet and again.request == p.request
    report = check_plan(again)
    if again.collision == "envelope":
        assert report.intrusions == [], "an envelope plan keeps the grown body clear"
    flown = simulate(again, mode="trajectory", noise=0.0, blocked=sc.world.blocked)
    assert flown.completed
    if again.collision == "envelope":
        assert flown.intrusions == [] and flown.obstacle_contacts == []
    for fmt in EXPORTERS:
        if fmt == "rosbag":
            continue  # its own test (the rosbags library writes a database per call)
        out = folder / fmt
        try:
            written = export_plan(fmt, again, out)
        except ps.ParetoswarmError as e:
            assert one_line(e), (fmt, e)
            continue
        assert written.paths and all(path.exists() for path in written.paths)
        if fmt in ("crazyswarm2", "cflib"):
            limits = json.loads((out / "flight.json").read_text())["limits"]
            assert limits == {"v_max": again.fleet.dynamics.speed, "a_max": again.fleet.dynamics.acceleration}


def run(capsys, *args) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as done:
        main([str(a) for a in args])
    out, err = capsys.readouterr()
    return (done.value.code or 0), out, err


@pytest.mark.parametrize(
    ("flags", "fleet", "asked"),
    [
        (["--strict"], {"collision": "strict"}, {"solver": "auto"}),
        (["--collision", "cell", "--solver", "exact", "--paths", "2"], {"collision": "cell"}, {"paths": 2}),
        (["--localization", "mocap", "--objective", "sum"], {"collision": "envelope"}, {"objective": "sum_of_costs"}),
        (["--margin", "0.01", "--priority", "cf2,cf1"], {"collision": "envelope"}, {"priority": ["cf2", "cf1"]}),
        (["--solver", "mapf", "--seed", "5", "--time-limit", "inf"], {}, {"seed": 5, "time_limit": None}),
    ],
)
def test_the_command_line_writes_what_was_asked_and_later_commands_read_it(tmp_path, capsys, flags, fleet, asked):
    from paretoswarm.examples import example_path

    plan_file = tmp_path / "p.json"
    code, out, err = run(capsys, "plan", example_path("doughnut.yaml"), "-o", plan_file, *flags)
    assert code == 0, err
    data = json.loads(plan_file.read_text())
    for key, value in fleet.items():
        assert data["fleet"][key] == value
    for key, value in asked.items():
        assert data["request"][key] == value
    assert "--margin" not in flags or data["fleet"]["margin"]["total"] == 0.01
    envelope = data["fleet"]["collision"] == "envelope"
    for command in (["validate"], ["check"], ["simulate", "--noise", "0", "--mode", "trajectory"]):
        code, out, err = run(capsys, *command, plan_file)
        # A plan of drones on cells thinner than their envelope may come inside it: check
        # and simulate say so (exit 1, one line each); an envelope plan never does.
        assert code == 0 if envelope or command == ["validate"] else code in (0, 1), (command, err)
        assert "Traceback" not in err
    code, out, err = run(capsys, "export", "crazyswarm2", plan_file, "--out", tmp_path / "flight")
    assert code == 0 and (tmp_path / "flight" / "flight.json").exists(), err


def test_a_flag_that_contradicts_the_plan_is_refused_in_one_line(tmp_path, capsys):
    from paretoswarm.examples import example_path

    plan_file = tmp_path / "p.json"
    assert run(capsys, "plan", example_path("doughnut.yaml"), "-o", plan_file)[0] == 0
    code, _, err = run(capsys, "pareto", plan_file, "--strict", "-o", tmp_path / "f.json")
    assert code == 2 and "keeps the envelope model" in err and len(err.strip().splitlines()) == 1
    code, _, err = run(capsys, "export", "lacam", plan_file, "--out", tmp_path / "x", "--height", "1.5")
    assert code == 2 and "--height" in err and len(err.strip().splitlines()) == 1
    code, _, err = run(capsys, "plan", example_path("doughnut.yaml"), "--strict", "--collision", "envelope")
    assert code == 2 and "contradicts" in err
