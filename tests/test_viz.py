"""Pictures of plans: animations and coordination-space figures (issue #5)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import paretoswarm as ps
import pytest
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
    fig = world.grid.pair_figure(p1, p2)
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
