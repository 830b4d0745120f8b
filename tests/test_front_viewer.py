"""The offline viewer of a Pareto front (``paretoswarm view FRONT.json``): the page, its
data, hostile robot names, the size policy and the refusal of bad fronts. The page in a
real browser is in test_browser.py."""

from __future__ import annotations

import dataclasses
import html
import json
import re
import shutil

import numpy as np
import pytest
from conftest import HOSTILE_NAMES, uneven_doughnut
from paretoswarm import errors
from paretoswarm.examples import example_path
from paretoswarm.formats import load_scenario
from paretoswarm.front import Front
from paretoswarm.planning import pareto_front
from paretoswarm.viz import front_viewer, write_front_viewer
from paretoswarm.viz.viewer import plan_positions
from test_cli import assert_one_line_error, run


@pytest.fixture(scope="module")
def doughnut():
    sc = load_scenario(example_path("doughnut.yaml")).with_fleet(collision="cell")  # the front the tests know
    return sc, pareto_front(sc)


@pytest.fixture(scope="module")
def front_file(doughnut, tmp_path_factory):
    return doughnut[1].save(tmp_path_factory.mktemp("front") / "front.json")


@pytest.fixture(scope="module")
def uneven(tmp_path_factory):
    sc = uneven_doughnut(tmp_path_factory.mktemp("uneven"))
    return sc, pareto_front(sc)


def page_data(page: str) -> dict:
    """The data the page's script works from (JSON, as written into the page)."""
    return json.loads(re.search(r"var data = (\{.*\});\n", page).group(1))


def table_rows(page: str) -> list[list[str]]:
    body = re.search(r'<table id="points">.*?<tbody>(.*?)</tbody>', page, re.S).group(1)
    return [re.findall(r"<td>(.*?)</td>", row) for row in re.findall(r"<tr .*?</tr>", body)]


def test_the_command_writes_a_page_with_every_point(front_file, doughnut, tmp_path):
    sc, front = doughnut
    out = tmp_path / "front.html"
    result = run("view", str(front_file), "-o", str(out))
    assert result.returncode == 0, result.stderr
    page = out.read_text(encoding="utf-8")
    assert set(re.findall(r"<script\b[^>]*>", page)) == {"<script>"}  # offline: no script from elsewhere
    assert "24 points, exact" in page and 'id="left-out"' not in page
    rows = table_rows(page)
    assert len(rows) == 24
    for p, row in zip(front.points, rows, strict=True):
        assert row == [str(p.index), str(p.makespan), str(p.sum_of_costs), *(str(p.arrivals[n]) for n in front.robots)]
    data = page_data(page)
    assert data["names"] == front.robots and data["selected"] == 0
    assert data["points"] == [
        {"index": p.index, "arrivals": p.arrivals, "makespan": p.makespan, "sum": p.sum_of_costs} for p in front.points
    ]
    assert sorted(map(int, data["positions"])) == list(range(24))
    for p in front.points:
        np.testing.assert_allclose(data["positions"][str(p.index)], plan_positions(p.plan), atol=1e-4)
    # four robots: one place in the (makespan, sum) plane, since every point has arrivals 18..21
    assert data["groups"] == [list(range(24))] and data["places"][5] == [21, 78]


def test_hostile_robot_names_are_escaped_everywhere(uneven, tmp_path):
    sc, front = uneven
    assert front.robots == list(HOSTILE_NAMES) and len(front.points) == 2
    out = write_front_viewer(front, sc.world.blocked, tmp_path / "front.html")
    page = out.read_text(encoding="utf-8")
    assert "<b>x" not in page and 'R&D "1"' not in page  # raw, nowhere: not in HTML, plotly's JSON or the data
    assert f"<th>{html.escape(HOSTILE_NAMES[0])}</th><th>{html.escape(HOSTILE_NAMES[1])}</th>" in page
    assert page.count("</script>") == page.count("<script")  # no name closes a script element
    data = page_data(page)
    assert data["names"] == list(HOSTILE_NAMES)
    assert list(data["points"][0]["arrivals"]) == list(HOSTILE_NAMES)


def test_two_robots_are_drawn_in_the_plane_of_their_arrivals(doughnut, tmp_path):
    sc, _ = doughnut
    pair = pareto_front(dataclasses.replace(sc, robots=sc.robots[:2]))
    page = write_front_viewer(pair, sc.world.blocked, tmp_path / "pair.html").read_text()
    data = page_data(page)
    assert data["places"] == [[p.arrivals["cf1"], p.arrivals["cf2"]] for p in pair.points]
    assert data["traces"] == {"points": 1, "ring": 2}  # after the staircase
    assert "arrival of cf1 (steps)" in page


def test_at_most_the_documented_number_of_plans_are_embedded(doughnut, tmp_path, monkeypatch):
    sc, front = doughnut
    monkeypatch.setattr(front_viewer, "MAX_PLAYABLE_POINTS", 5)
    page = write_front_viewer(front, sc.world.blocked, tmp_path / "front.html").read_text()
    data = page_data(page)
    smallest = sorted(front.points, key=lambda p: (p.sum_of_costs, p.index))[:5]
    assert sorted(map(int, data["positions"])) == sorted(p.index for p in smallest)
    assert "holds the plans of 5 of the 24 points" in page
    assert len(table_rows(page)) == 24 and page.count('class="unplayable"') == 19
    robot_steps = len(front.robots) * (front.points[0].makespan + 1)  # of each point's plan
    monkeypatch.setattr(front_viewer, "MAX_PLAYABLE_STEPS", 3 * robot_steps)
    assert (
        len(page_data(write_front_viewer(front, sc.world.blocked, tmp_path / "f.html").read_text())["positions"]) == 3
    )


def test_a_front_whose_points_are_on_different_grids_is_refused(doughnut, front_file, tmp_path):
    sc, front = doughnut
    moved = dataclasses.replace(front.points[3].plan, origin=(0.0, 0.0, 0.0))
    bad = dataclasses.replace(front, points=[*front.points[:3], dataclasses.replace(front.points[3], plan=moved)])
    with pytest.raises(errors.InvalidInputError, match="do not share one grid: point 3's plan has origin"):
        write_front_viewer(bad, sc.world.blocked, tmp_path / "bad.html")
    data = json.loads(front_file.read_text())
    data["points"][2]["plan"]["cell_size"] = [1.0, 1.0, 1.0]
    (tmp_path / "grids.json").write_text(json.dumps(data))
    result = run("view", str(tmp_path / "grids.json"), "-o", str(tmp_path / "v.html"))
    assert_one_line_error(result, 2, "do not share one grid: point 2's plan has cell_size [1.0, 1.0, 1.0]")
    assert not (tmp_path / "v.html").exists()


def _set(path: str, value):
    """A change to a front document: ``value`` at the dotted ``path``."""

    def change(data):
        *parents, last = path.split(".")
        target = data
        for key in parents:
            target = target[int(key)] if isinstance(target, list) else target[key]
        target[last] = value

    return change


def _drop(key: str):
    return lambda data: data["points"][0].pop(key)


@pytest.mark.parametrize(
    ("change", "words"),
    [
        (_set("format", "paretoswarm.front/9"), "neither a plan nor a front: format field is 'paretoswarm.front/9'"),
        (_drop("plan"), "points[0]: missing field 'plan'"),
        (_set("points.1.index", 7), "points[1].index must be 1"),
        (_set("points.0.arrivals", {"cf1": 18}), "points[0].arrivals must name each of the front's robots"),
        (_set("points.0.arrivals.cf2", "soon"), "points[0].arrivals['cf2'] must be an integer"),
        (_set("points.0.makespan", 5), "points[0].makespan is 5, but its arrivals give 21"),
        (_set("points.0.plan.makespan", -1), "points[0].plan: makespan must be at least 0"),
        (_set("points.0.plan.robots.0.arrival", 3), "points[0].plan's arrivals are not the point's"),
        (_set("points.0.orders", [{"cell": [1, 1, 0], "first": "zz", "second": "cf1"}]), "names a robot"),
        (_set("exact", "yes"), "exact must be true or false"),
        (_set("robots", ["cf1", "cf1"]), "the robot name 'cf1' is used twice"),
        (_set("points", {}), "points must be a list"),
        (_set("stats", {"time_s": float("nan")}), "the file holds NaN"),
    ],
)
def test_a_malformed_front_is_refused_in_one_line(front_file, tmp_path, change, words):
    data = json.loads(front_file.read_text())
    change(data)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    result = run("view", str(bad), "-o", str(tmp_path / "v.html"))
    assert_one_line_error(result, 2, words)
    assert f"{bad}: " in result.stderr


def test_a_file_that_is_not_json_or_empty_of_points_is_refused(front_file, tmp_path):
    (tmp_path / "torn.json").write_text(front_file.read_text()[:5000])
    assert_one_line_error(run("view", str(tmp_path / "torn.json"), "-o", "v.html", cwd=tmp_path), 2, "not valid JSON")
    data = json.loads(front_file.read_text())
    data.update(points=[], exact=False, approximations=["time_limit"])
    (tmp_path / "empty.json").write_text(json.dumps(data))
    assert_one_line_error(
        run("view", "empty.json", "-o", "v.html", cwd=tmp_path), 2, "cannot show the front: it has no points"
    )


def test_relative_maps_are_read_from_the_fronts_folder(front_file, tmp_path):
    folder = tmp_path / "moved"
    folder.mkdir()
    shutil.copy(example_path("doughnut.map"), folder / "room.map")
    data = json.loads(front_file.read_text())
    data["map"] = "room.map"
    for p in data["points"]:
        p["plan"]["map"] = "room.map"
    (folder / "front.json").write_text(json.dumps(data))
    front = Front.load(folder / "front.json")
    assert front.map == str((folder / "room.map").resolve()) and front.points[7].plan.map == front.map
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    result = run("view", str(folder / "front.json"), "-o", "v.html", cwd=elsewhere)
    assert result.returncode == 0, result.stderr
    assert "paretoswarm front: room.map" in (elsewhere / "v.html").read_text()


def test_a_saved_front_moves_with_its_map(doughnut, tmp_path):
    sc, front = doughnut
    folder = tmp_path / "run"
    folder.mkdir()
    shutil.copy(example_path("doughnut.map"), folder / "doughnut.map")
    moved = dataclasses.replace(
        front,
        map=str(folder / "doughnut.map"),
        points=[
            dataclasses.replace(p, plan=dataclasses.replace(p.plan, map=str(folder / "doughnut.map")))
            for p in front.points
        ],
    )
    saved = moved.save(folder / "front.json")
    data = json.loads(saved.read_text())
    assert data["map"] == "doughnut.map"
    digests = {p["plan"]["map_sha256"] for p in data["points"]}
    assert [p["plan"]["map"] for p in data["points"]] == ["doughnut.map"] * len(front.points) and len(digests) == 1
    shutil.move(folder, tmp_path / "elsewhere")
    again = Front.load(tmp_path / "elsewhere" / "front.json")
    assert again.map == str((tmp_path / "elsewhere" / "doughnut.map").resolve())
    assert [p.arrivals for p in again.points] == [p.arrivals for p in front.points]


def test_view_still_takes_a_plan_and_its_help_names_both(front_file, tmp_path):
    plan = Front.load(front_file).points[0].plan
    plan.save(tmp_path / "plan.json")
    result = run("view", str(tmp_path / "plan.json"), "-o", str(tmp_path / "plan.html"))
    assert result.returncode == 0, result.stderr
    assert "paretoswarm plan: doughnut.map" in (tmp_path / "plan.html").read_text()
    help_text = run("view", "--help").stdout
    assert "PLAN_OR_FRONT" in help_text and "Pareto front" in help_text
