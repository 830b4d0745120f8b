"""Scenario files: the schema, defaults, and checks that name the robot (and the line)."""

from __future__ import annotations

import pytest
from conftest import data_file
from paretoswarm import FormatError, InvalidInputError, NoSolutionError, load_scenario, scenario_from_movingai
from paretoswarm.formats import scenario_json_schema


def scenario(tmp_path, fixtures, body: str):
    (tmp_path / "tiny.map").write_text((fixtures / "tiny.map").read_text())
    path = tmp_path / "s.yaml"
    path.write_text(body)
    return path


def test_smallest_scenario_gets_documented_defaults(fixtures):
    sc = load_scenario(fixtures / "tiny.yaml")
    assert sc.names == ["r1", "r2"]
    assert sc.robots[0].start == (1, 1, 0) and sc.robots[1].goal == (1, 1, 1)
    assert sc.request.paths == 4 and sc.request.penalty == 2 and sc.request.heuristic == "l1"
    assert sc.request.solver == "auto" and sc.request.given == ()
    assert sc.fleet.drones and sc.fleet.collision == "envelope"  # the seed's maps are 3D rooms in metres
    assert sc.world.cell_size == pytest.approx((0.75, 2.0, 1.0))  # the seed's 3 m x 6 m room


def test_the_drone_example_on_oval20(tmp_path):
    data_file("thesis-maps", "oval20.map")
    path = tmp_path / "s.yaml"
    path.write_text(
        f"map: {data_file('thesis-maps', 'oval20.map')}\n"
        "robots:\n"
        "  - {name: cf1, start: [14, 1, 0], goal: [1, 25, 6]}\n"
        "  - {name: cf2, start: [1, 1, 0], goal: [14, 25, 6]}\n"
    )
    assert load_scenario(path).world.dims == (16, 27, 7)


def test_metres_are_converted_to_cells(tmp_path, fixtures):
    body = (
        "map: tiny.map\nunits: m\ncell_size: 0.5\norigin: [0, 0, 0]\n"
        "robots:\n  - {name: a, start: [0.5, 0.5, 0], goal: [1.5, 1.0, 0.0]}\n"
    )
    sc = load_scenario(scenario(tmp_path, fixtures, body))
    assert sc.robots[0].start == (1, 1, 0) and sc.robots[0].goal == (3, 2, 0)


@pytest.mark.parametrize(
    ("robots", "error", "words", "line"),
    [
        (
            "  - {name: a, start: [9, 1, 0], goal: [3, 2, 0]}\n",
            FormatError,
            "robot 'a': start (9, 1, 0) is outside",
            3,
        ),
        (
            "  - {name: a, start: [0, 0, 0], goal: [3, 2, 0]}\n",
            FormatError,
            "robot 'a': start (0, 0, 0) is inside",
            3,
        ),
        (
            "  - {name: a, start: [1, 1, 0], goal: [3, 2, 0]}\n  - {name: b, start: [1, 1, 0], goal: [2, 1, 0]}\n",
            FormatError,
            "robot 'b': start (1, 1, 0) is also the start of 'a'",
            4,
        ),
        (
            "  - {name: a, start: [1, 1, 0], goal: [3, 2, 0]}\n  - {name: b, start: [2, 1, 0], goal: [3, 2, 0]}\n",
            FormatError,
            "robot 'b': goal (3, 2, 0) is also the goal of 'a'",
            4,
        ),
        (
            "  - {name: a, start: [1, 1, 0], goal: [3, 2, 0]}\n  - {name: a, start: [2, 1, 0], goal: [1, 2, 0]}\n",
            FormatError,
            "used by two robots",
            4,
        ),
        ("  - {name: a, start: [1, 1, 0], goal: [1.5, 2, 0]}\n", FormatError, "whole cell indices", 3),
    ],
)
def test_robot_errors_name_robot_and_line(tmp_path, fixtures, robots, error, words, line):
    path = scenario(tmp_path, fixtures, "map: tiny.map\nrobots:\n" + robots)
    with pytest.raises(error) as info:
        load_scenario(path)
    assert words in str(info.value)
    assert info.value.line == line


def test_unreachable_goal_is_no_solution(tmp_path, fixtures):
    # a plane split by a wall: x=2 blocked on every row
    (tmp_path / "split.map").write_text("1,1,1,1,1\n1,0,1,0,1\n1,0,1,0,1\n1,1,1,1,1\n")
    path = tmp_path / "s.yaml"
    path.write_text("map: split.map\nrobots:\n  - {name: a, start: [1, 1, 0], goal: [3, 2, 0]}\n")
    with pytest.raises(NoSolutionError, match="robot 'a': goal .* not reachable"):
        load_scenario(path)


@pytest.mark.parametrize(
    ("body", "line", "words"),
    [
        ("map: tiny.map\nrobots: [\n", 3, "not valid YAML"),
        ("map: tiny.map\nrobots:\n  - {name: a, start: [1, 1, 0]}\n", 3, "robots.0.goal"),
        (
            "map: tiny.map\nrobots:\n  - {name: a, start: [1, 1, 0], goal: [1, 2, 0]}\nplanner: {paths: 0}\n",
            4,
            "paths",
        ),
        ("map: tiny.map\nrobots: []\n", 2, "robots"),
        ("map: tiny.map\nrobot: []\n", 1, "robots"),
        ("- just a list\n", 1, "mapping"),
        (
            "map: missing.map\nrobots:\n  - {name: a, start: [1, 1, 0], goal: [1, 2, 0]}\n",
            None,
            "cannot read",
        ),
    ],
)
def test_malformed_scenarios(tmp_path, fixtures, body, line, words):
    with pytest.raises(FormatError) as info:
        load_scenario(scenario(tmp_path, fixtures, body))
    assert words in str(info.value)
    assert info.value.line == line


def test_schema_lists_the_fields():
    props = scenario_json_schema()["properties"]
    assert {"map", "robots", "planner", "collision", "units", "cell_size"} <= set(props)


def test_movingai_scenario_takes_the_first_rows():
    sc = scenario_from_movingai(
        data_file("movingai", "random-32-32-20.map"),
        data_file("movingai", "random-32-32-20-random-1.scen"),
        10,
    )
    assert len(sc.robots) == 10 and sc.robots[0].name == "a0"
    assert sc.robots[0].start == (5, 16, 0) and sc.robots[0].goal == (31, 24, 0)


def test_3dscen_scenario():
    sc = scenario_from_movingai(
        data_file("movingai", "3d", "Simple.3dmap"), data_file("movingai", "3d", "Simple.3dmap.3dscen"), 3
    )
    assert sc.robots[0].start == (56, 76, 52)


def test_too_many_agents(fixtures):
    with pytest.raises(InvalidInputError, match="fewer than the 5 agents"):
        scenario_from_movingai(fixtures / "tiny-movingai.map", fixtures / "tiny.scen", 5)
