"""The offline viewers in a real browser: headless Chromium from the system
(Debian's ``chromium`` package), driven by Playwright — never a browser download. Skipped,
with the reason, where Chromium or Playwright is missing."""

from __future__ import annotations

import shutil
from contextlib import contextmanager

import numpy as np
import paretoswarm as ps
import pytest
from conftest import HOSTILE_NAMES, uneven_doughnut
from paretoswarm.examples import example_path
from paretoswarm.planning import pareto_front
from paretoswarm.viz import write_front_viewer, write_viewer
from paretoswarm.viz.viewer import plan_positions

CHROMIUM = next((p for p in map(shutil.which, ("chromium", "chromium-browser")) if p), None)
#: The positions of the scene's robots (traces 1..n) as the browser shows them (x, y in a
#: top view).
SCENE_POSITIONS = "() => document.getElementById('scene').data.slice(1).map(t => [t.x[0], t.y[0], ...(t.z || [])])"


@pytest.fixture(scope="module")
def browser():
    """One headless Chromium for the module's pages (one Playwright per thread)."""
    if CHROMIUM is None:
        pytest.skip("no system Chromium (apt-get install chromium); the browser test cannot run")
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed")
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox", "--disable-gpu"])
        yield browser
        browser.close()


@contextmanager
def browse(browser, html):
    """A tab on the page ``html`` without network, once its scene is drawn, and the list
    its console errors are collected in."""
    errors: list[str] = []
    tab = browser.new_page(viewport={"width": 1000, "height": 900})
    tab.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    tab.on("pageerror", lambda e: errors.append(str(e)))
    tab.route("http*://**", lambda route: route.abort())  # offline: any network request fails
    tab.goto(html.as_uri())
    tab.wait_for_function("window.Plotly && document.getElementById('scene').data", timeout=30_000)
    yield tab, errors
    tab.close()


@pytest.fixture(scope="module")
def page(browser, tmp_path_factory):
    sc = ps.load_scenario(example_path("doughnut.yaml"))
    plan = ps.plan(sc)
    html = write_viewer(plan, sc.world.blocked, tmp_path_factory.mktemp("viewer") / "viewer.html")
    with browse(browser, html) as (tab, errors):
        yield tab, plan, errors


def robot_positions(tab):
    return np.array(tab.evaluate(SCENE_POSITIONS))


def drag_slider_to_the_end(tab, start: bool = False):
    """Drag the scene's slider handle past the far right end, the last time step (or with
    ``start`` past the left end, the first)."""
    tab.locator("#scene .slider-rail-rect").first.scroll_into_view_if_needed()
    rail = tab.locator("#scene .slider-rail-rect").first.bounding_box()
    handle = tab.locator("#scene .slider-grip-rect").first.bounding_box()
    tab.mouse.move(handle["x"] + handle["width"] / 2, handle["y"] + handle["height"] / 2)
    tab.mouse.down()
    x = rail["x"] - 50 if start else rail["x"] + rail["width"] + 50
    tab.mouse.move(x, rail["y"] + rail["height"] / 2, steps=10)
    tab.mouse.up()


def wait_for_scene(tab, positions: np.ndarray):
    """Wait until the scene's robots stand at ``positions`` (robots x 3, metres)."""
    tab.wait_for_function(
        f"""want => ({SCENE_POSITIONS})().every((p, r) => p.every((v, k) => Math.abs(v - want[r][k]) < 1e-3))""",
        arg=np.asarray(positions).tolist(),
        timeout=10_000,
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
    drag_slider_to_the_end(tab)
    wait_for_scene(tab, np.array(state)[:, -1, :])
    after = robot_positions(tab)
    assert np.allclose(after, np.array(state)[:, -1, :], atol=1e-3), "the robots are not at the last step"
    assert not np.allclose(before, after)
    assert tab.evaluate("() => window.paretoswarm.frame") == plan.makespan
    assert errors == []


def test_a_top_view_keeps_its_map_while_the_robots_move(browser, tmp_path, fixtures):
    sc = ps.scenario_from_movingai(fixtures / "tiny-movingai.map", fixtures / "tiny.scen", 2)
    plan = ps.plan(sc)
    positions = plan_positions(plan)[..., :2]
    with browse(browser, write_viewer(plan, sc.world.blocked, tmp_path / "flat.html")) as (tab, errors):
        obstacles = "() => document.querySelectorAll('#scene .hm image').length"
        assert tab.evaluate(obstacles) == 1
        tab.locator("#scene .updatemenu-button").filter(has_text="play 4x").click()
        tab.wait_for_function("window.paretoswarm.frame >= 2", timeout=10_000)
        # plotly redraws the map at each frame (it is absent for a moment); it must come back
        tab.wait_for_function(f"({obstacles})() === 1 && window.paretoswarm.animating", timeout=2_000)
        tab.wait_for_function(f"window.paretoswarm.frame === {plan.makespan} && !window.paretoswarm.animating")
        np.testing.assert_allclose(robot_positions(tab), positions[:, -1], atol=1e-3)
        drag_slider_to_the_end(tab, start=True)
        wait_for_scene(tab, positions[:, 0])
        assert tab.evaluate(obstacles) == 1, "the map is gone after a step of the slider"
        assert errors == []


def test_a_screenshot_is_not_blank(page, tmp_path):
    from PIL import Image

    tab, _, _ = page
    path = tmp_path / "shot.png"
    tab.screenshot(path=str(path))
    image = np.asarray(Image.open(path).convert("RGB"), dtype=float)
    assert image.std() > 10
    assert (image.reshape(-1, 3).std(axis=0) > 5).all()


# --- the viewer of a Pareto front ------------------------------------------------------------


@pytest.fixture(scope="module")
def front_page(browser, tmp_path_factory):
    folder = tmp_path_factory.mktemp("front")
    sc = uneven_doughnut(folder)
    front = pareto_front(sc)
    assert [p.makespan for p in front.points] == [18, 19]  # the slider must change length
    html = write_front_viewer(front, sc.world.blocked, folder / "front.html")
    with browse(browser, html) as (tab, errors):
        tab.wait_for_function("document.getElementById('front').data", timeout=30_000)
        yield tab, front, errors


def test_the_front_viewer_loads_offline_with_hostile_names_shown_as_text(front_page):
    tab, front, errors = front_page
    assert errors == []
    state = tab.evaluate("() => window.paretoswarm")  # select() is a function: left out
    assert state["names"] == list(HOSTILE_NAMES) and state["selected"] == 0
    assert [p["arrivals"] for p in state["points"]] == [p.arrivals for p in front.points]
    heads = tab.evaluate("() => Array.from(document.querySelectorAll('#points th')).map(th => th.textContent)")
    assert heads == ["point", "makespan", "sum", *HOSTILE_NAMES]
    legend = tab.evaluate("() => Array.from(document.querySelectorAll('#scene .legendtext')).map(t => t.textContent)")
    assert legend == ["obstacles", *HOSTILE_NAMES]
    assert tab.evaluate("() => document.querySelectorAll('b').length") == 0  # no name became a tag
    np.testing.assert_allclose(state["positions"], plan_positions(front.points[0].plan), atol=1e-3)


def test_clicking_a_row_shows_that_points_plan_and_the_slider_steps_through_it(front_page):
    tab, front, errors = front_page
    first, second = (plan_positions(p.plan) for p in front.points)
    tab.evaluate("() => { window.paretoswarm.autoplay = false; }")  # to look at t = 0
    tab.locator("#points tbody tr").nth(1).click()
    tab.wait_for_function("window.paretoswarm.selected === 1", timeout=10_000)
    np.testing.assert_allclose(tab.evaluate("() => window.paretoswarm.positions"), second, atol=1e-3)
    np.testing.assert_allclose(robot_positions(tab), second[:, 0], atol=1e-3)
    assert tab.evaluate("() => document.getElementById('scene').layout.sliders[0].steps.length") == second.shape[1]
    assert tab.locator("#points tr.selected").get_attribute("data-index") == "1"
    ring = tab.evaluate("() => { const t = document.getElementById('front').data[1]; return [t.x[0], t.y[0]]; }")
    assert ring == [front.points[1].makespan, front.points[1].sum_of_costs]
    drag_slider_to_the_end(tab)
    wait_for_scene(tab, second[:, -1])
    assert tab.evaluate("() => window.paretoswarm.frame") == front.points[1].makespan == 19
    # The frames are the new plan's: at a step where the two plans differ, the scene shows the second.
    step = next(t for t in range(first.shape[1]) if not np.allclose(first[:, t], second[:, t]))
    tab.evaluate(
        "t => Plotly.animate('scene', [String(t)], {frame: {duration: 0, redraw: true}, mode: 'immediate'})", step
    )
    wait_for_scene(tab, second[:, step])
    assert errors == []


def test_clicking_a_point_of_the_chart_plays_its_plan(front_page):
    tab, front, errors = front_page
    tab.evaluate("() => { window.paretoswarm.autoplay = true; }")
    tab.locator("#front").scroll_into_view_if_needed()
    marker = tab.locator("#front .scatterlayer .trace").first.locator(".points path").first.bounding_box()
    tab.mouse.click(marker["x"] + marker["width"] / 2, marker["y"] + marker["height"] / 2)
    tab.wait_for_function("window.paretoswarm.selected === 0", timeout=10_000)
    assert tab.evaluate("() => document.getElementById('scene').layout.sliders[0].steps.length") == 19
    tab.wait_for_function("window.paretoswarm.frame >= 2", timeout=10_000)  # it plays on its own
    assert tab.locator("#points tr.selected").get_attribute("data-index") == "0"
    tab.locator("#points tbody tr").nth(1).click()  # while it plays: the choice interrupts it
    tab.wait_for_function("window.paretoswarm.selected === 1 && window.paretoswarm.frame >= 1", timeout=10_000)
    assert tab.evaluate("() => document.getElementById('scene').layout.sliders[0].steps.length") == 20
    assert errors == []


def test_a_large_fleet_is_one_trace_that_the_slider_moves(browser, tmp_path):
    """Beyond SEPARATE_TRACES robots the scene draws them as one trace; its frames, made in
    the page, still move every robot (here 120 robots, each on its own row)."""
    import sys
    from pathlib import Path

    from paretoswarm.formats import load_map
    from paretoswarm.plan import Plan
    from paretoswarm.viz.viewer import SEPARATE_TRACES

    sys.path.insert(0, str(Path(__file__).parent / "fuzz"))
    from sizes import write_big_plan

    plan = Plan.load(write_big_plan(tmp_path, 120, 9))
    assert len(plan.robots) > SEPARATE_TRACES
    html = write_viewer(plan, load_map(plan.map).blocked, tmp_path / "fleet.html")
    with browse(browser, html) as (tab, errors):
        positions = plan_positions(plan)
        np.testing.assert_allclose(tab.evaluate("() => window.paretoswarm.positions"), positions, atol=1e-6)
        fleet = "() => { const t = document.getElementById('scene').data[1]; return [t.x, t.y]; }"
        assert tab.evaluate("() => document.getElementById('scene').data.length") == 2
        np.testing.assert_allclose(np.array(tab.evaluate(fleet)).T, positions[:, 0, :2], atol=1e-6)
        drag_slider_to_the_end(tab)
        tab.wait_for_function("window.paretoswarm.frame === 8", timeout=10_000)
        tab.wait_for_function(f"() => ({fleet})()[0][0] === {positions[0, -1, 0]}", timeout=10_000)
        np.testing.assert_allclose(np.array(tab.evaluate(fleet)).T, positions[:, -1, :2], atol=1e-6)
        assert errors == []
