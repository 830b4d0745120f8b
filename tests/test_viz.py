"""Pictures of plans: animations and coordination-space figures."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import paretoswarm as ps
import pytest
from paretoswarm import _core
from paretoswarm.examples import example_path


@pytest.fixture(scope="module")
def doughnut(tmp_path_factory):
    plan = ps.plan(ps.load_scenario(example_path("doughnut.yaml")))
    path = tmp_path_factory.mktemp("plans") / "plan.json"
    plan.save(path)
    return plan, path


def test_seed_figure_5_layers_come_from_the_core():
    # The seed's Figure 5: a 4 x 3 map, P1 and P2 as in the text.
    world = ps.World(np.zeros((4, 3, 1), dtype=bool))
    p1 = [(0, 0, 0), (0, 1, 0), (1, 1, 0), (2, 1, 0), (3, 1, 0)]
    p2 = [(3, 0, 0), (2, 0, 0), (2, 1, 0), (1, 1, 0), (1, 2, 0), (0, 2, 0)]
    fig = _core.pair_figure(world.grid, p1, p2)
    assert fig["obstacles"] == [(2, 3), (3, 2)]
    assert fig["convexified"] == [(2, 2)]
    assert fig["reference"][0] == (0, 0) and fig["reference"][-1] == (4, 5)


def test_coordspace_figure_is_a_non_blank_png(tmp_path, doughnut):
    from PIL import Image

    plan, path = doughnut
    out = tmp_path / "fig.png"
    cmd = [sys.executable, "-m", "paretoswarm.cli", "coordspace", str(path), "--pair", "cf1", "1", "-o", str(out)]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    image = np.asarray(Image.open(out).convert("RGB"), dtype=float)
    assert image.shape[0] > 300 and image.shape[1] > 300
    assert image.std() > 10
    blue = ((image[..., 2] > 150) & (image[..., 0] < 100)).sum()
    assert blue > 100, "the collision squares are drawn"


def test_coordspace_names_an_unknown_robot_in_one_line(tmp_path, doughnut):
    _, path = doughnut
    cmd = [sys.executable, "-m", "paretoswarm.cli", "coordspace", str(path), "--pair", "cf1", "zz", "-o", "x.png"]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert result.returncode == 2 and "no robot 'zz' in the plan" in result.stderr
    assert "Traceback" not in result.stderr


def test_render_writes_an_mp4_with_the_bundled_ffmpeg(tmp_path, doughnut):
    import imageio_ffmpeg
    from paretoswarm.viz import render_plan

    plan, _ = doughnut
    report = render_plan(plan, ps.load_map(plan.map).blocked, tmp_path / "plan.mp4", frames_per_step=1, size=(320, 240))
    reader = imageio_ffmpeg.read_frames(str(report.path))
    meta = reader.__next__()
    frames = [np.frombuffer(f, dtype=np.uint8) for f in reader]
    assert tuple(meta["size"]) == (320, 240)
    assert len(frames) == report.frames == plan.makespan + 1
    assert all(f.std() > 5 for f in frames)


def test_paths_plot_draws_every_alternative(tmp_path):
    from PIL import Image

    out = tmp_path / "paths.png"
    cmd = [sys.executable, "-m", "paretoswarm.cli", "paths", str(example_path("doughnut.yaml")), "--plot", str(out)]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    image = np.asarray(Image.open(out).convert("RGB"), dtype=float)
    assert image.shape[1] > 2 * image.shape[0]  # four panels side by side
    assert image.std() > 10


@pytest.mark.parametrize(
    ("map_name", "scen", "agents"),
    [
        ("warehouse-10-20-10-2-1.map", "warehouse-10-20-10-2-1-random-1.scen", 50),
        ("3d/Simple.3dmap", "3d/Simple.3dmap.3dscen", 4),
    ],
)
def test_pictures_of_large_maps(tmp_path, map_name, scen, agents):
    from conftest import data_file
    from paretoswarm.viz import render_plan, write_viewer

    sc = ps.scenario_from_movingai(data_file("movingai", map_name), data_file("movingai", scen), agents)
    plan = ps.plan(sc, solver="lg2", paths=4, time_limit=60)
    report = render_plan(plan, sc.world.blocked, tmp_path / "big.gif", frames_per_step=1, size=(320, 240))
    assert report.frames <= 400 and (tmp_path / "big.gif").stat().st_size > 1000
    from paretoswarm.viz import render

    if sc.world.dims[2] > 1 and sc.world.blocked.sum() > render.MAX_VOXELS:
        assert any("downsampled" in n for n in report.notes)
    html = write_viewer(plan, sc.world.blocked, tmp_path / "big.html")
    assert html.stat().st_size < 40_000_000


def test_coordspace_3d_of_three_robots(tmp_path, doughnut):
    from PIL import Image

    plan, path = doughnut
    world = ps.load_map(plan.map)
    lens, blocked = _core.dense_space(world.grid, [r.path for r in plan.robots[:3]])
    assert lens == [len(r.path) for r in plan.robots[:3]]
    for state in blocked[:50]:  # every listed state has two robots in one cell
        cells = [plan.robots[r].path[i] for r, i in enumerate(state)]
        assert len(set(cells)) < 3
    out = tmp_path / "fig9.png"
    cmd = [sys.executable, "-m", "paretoswarm.cli", "coordspace", str(path), "--robots", "cf1", "cf2", "cf3"]
    result = subprocess.run([*cmd, "-o", str(out)], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    image = np.asarray(Image.open(out).convert("RGB"), dtype=float)
    assert image.std() > 10
    assert (image[..., 2] > image[..., 0] + 30).sum() > 200, "the collision states are drawn"
    both = [*cmd[:5], "--pair", "cf1", "cf2", "--robots", "cf1", "cf2", "cf3"]
    bad = subprocess.run(both, capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert bad.returncode == 2 and "--pair A B or --robots A B C" in bad.stderr


def test_pictures_of_a_hundred_agents_on_a_movingai_map(tmp_path):
    """The fixed-path planner cannot coordinate 100 agents there yet (see the benchmarks), so
    the pictures get a plan of their shortest paths, collisions and all: drawing does not
    depend on validity, only on size."""
    from conftest import data_file
    from paretoswarm.plan import Plan, RobotPlan
    from paretoswarm.viz import render_plan, write_viewer

    sc = ps.scenario_from_movingai(
        data_file("movingai", "random-32-32-20.map"), data_file("movingai", "random-32-32-20-random-1.scen"), 100
    )
    found = ps.candidate_paths(sc, paths=1)
    horizon = max(len(found.paths[r.name][0]) for r in sc.robots)
    robots = []
    for r in sc.robots:
        path = found.paths[r.name][0]
        schedule = path + [path[-1]] * (horizon - len(path))
        robots.append(RobotPlan(r.name, r.start, r.goal, path, 0, schedule, len(path) - 1))
    plan = Plan(sc.world.source, sc.world.cell_size, sc.world.origin, "cell", horizon - 1, 0, horizon - 1, robots)
    report = render_plan(plan, sc.world.blocked, tmp_path / "many.gif", frames_per_step=1, size=(320, 320))
    assert report.frames == horizon
    html = write_viewer(plan, sc.world.blocked, tmp_path / "many.html")
    text = html.read_text()
    assert "<td>a99</td>" in text and '"a99"]' in text  # in the table and in the page's names


def test_the_plan_viewer_keeps_hostile_robot_names_out_of_its_markup(tmp_path, doughnut):
    import dataclasses
    import html
    import json
    import re

    from paretoswarm.viz import write_viewer

    plan, _ = doughnut
    names = ["</script><b>x", 'R&D "1"', "<!--", "cf4"]
    hostile = dataclasses.replace(
        plan, robots=[dataclasses.replace(r, name=n) for r, n in zip(plan.robots, names, strict=True)]
    )
    page = write_viewer(hostile, ps.load_map(plan.map).blocked, tmp_path / "v.html").read_text()
    assert "<b>x" not in page and "<!--" not in page and 'R&D "1"' not in page
    assert page.count("</script>") == page.count("<script")
    assert f"<td>{html.escape(names[0])}</td>" in page
    assert json.loads(re.search(r"names: (\[.*?\]), frame", page).group(1)) == names


def test_view_refuses_a_plan_whose_schedules_differ_in_length_in_one_line(tmp_path, doughnut):
    import json

    from test_cli import assert_one_line_error

    _, path = doughnut
    data = json.loads(path.read_text())
    data["robots"][1]["schedule"] = data["robots"][1]["schedule"][:5]
    torn = path.with_name("torn.json")  # next to the plan: its map may be named relative to it
    torn.write_text(json.dumps(data))
    cmd = [sys.executable, "-m", "paretoswarm.cli", "view", str(torn), "-o", str(tmp_path / "v.html")]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert_one_line_error(result, 2, "robot 'cf2': schedule has 5 steps, expected makespan + 1")


def test_view_serve_answers_on_localhost(tmp_path, doughnut):
    import re
    import urllib.request

    _, path = doughnut
    cmd = [sys.executable, "-m", "paretoswarm.cli", "view", str(path), "-o", str(tmp_path / "v.html"), "--serve"]
    server = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        url = None
        for _ in range(20):
            line = server.stdout.readline()
            match = re.search(r"(http://127\.0\.0\.1:\d+/\S+)", line)
            if match:
                url = match.group(1)
                break
        assert url, "the server did not say where it listens"
        with urllib.request.urlopen(url, timeout=10) as response:
            assert response.status == 200 and b"window.paretoswarm" in response.read()
    finally:
        server.terminate()
        server.wait(timeout=10)
