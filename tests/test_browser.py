"""The offline viewer in a real browser: headless Chromium from the system
(Debian's ``chromium`` package), driven by Playwright — never a browser download. Skipped,
with the reason, where Chromium or Playwright is missing."""

from __future__ import annotations

import shutil

import numpy as np
import paretoswarm as ps
import pytest
from paretoswarm.examples import example_path
from paretoswarm.viz import write_viewer

CHROMIUM = next((p for p in map(shutil.which, ("chromium", "chromium-browser")) if p), None)


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    if CHROMIUM is None:
        pytest.skip("no system Chromium (apt-get install chromium); the browser test cannot run")
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed")
    sc = ps.load_scenario(example_path("doughnut.yaml"))
    plan = ps.plan(sc)
    html = write_viewer(plan, sc.world.blocked, tmp_path_factory.mktemp("viewer") / "viewer.html")
    errors: list[str] = []
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox", "--disable-gpu"])
        tab = browser.new_page(viewport={"width": 1000, "height": 900})
        tab.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        tab.on("pageerror", lambda e: errors.append(str(e)))
        tab.route("http*://**", lambda route: route.abort())  # offline: any network request fails
        tab.goto(html.as_uri())
        tab.wait_for_function("window.Plotly && document.getElementById('scene').data", timeout=30_000)
        yield tab, plan, errors
        browser.close()


def robot_positions(tab):
    return np.array(
        tab.evaluate("() => document.getElementById('scene').data.slice(1).map(t => [t.x[0], t.y[0], t.z[0]])")
    )


def test_the_viewer_loads_offline_without_console_errors(page):
    tab, plan, errors = page
    assert errors == []
    names = tab.evaluate("() => window.paretoswarm.names")
    assert names == [r.name for r in plan.robots]
    assert tab.locator("#arrivals tr").count() == len(plan.robots) + 1


def test_moving_the_slider_moves_the_robots(page):
    tab, plan, errors = page
    state = tab.evaluate("() => window.paretoswarm.positions")
    before = robot_positions(tab)
    assert np.allclose(before, np.array(state)[:, 0, :], atol=1e-3)
    # Drag the slider's handle to the far right end: the last time step.
    rail = tab.locator(".slider-rail-rect").first.bounding_box()
    handle = tab.locator(".slider-grip-rect").first.bounding_box()
    tab.mouse.move(handle["x"] + handle["width"] / 2, handle["y"] + handle["height"] / 2)
    tab.mouse.down()
    tab.mouse.move(rail["x"] + rail["width"] + 50, rail["y"] + rail["height"] / 2, steps=10)
    tab.mouse.up()
    tab.wait_for_timeout(500)
    after = robot_positions(tab)
    assert np.allclose(after, np.array(state)[:, -1, :], atol=1e-3), "the robots are not at the last step"
    assert not np.allclose(before, after)
    assert tab.evaluate("() => window.paretoswarm.frame") == plan.makespan
    assert errors == []


def test_a_screenshot_is_not_blank(page, tmp_path):
    from PIL import Image

    tab, _, _ = page
    path = tmp_path / "shot.png"
    tab.screenshot(path=str(path))
    image = np.asarray(Image.open(path).convert("RGB"), dtype=float)
    assert image.std() > 10
    assert (image.reshape(-1, 3).std(axis=0) > 5).all()
