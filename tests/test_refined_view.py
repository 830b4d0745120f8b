"""The viewer and render draw the plan's refined flight when it carries one (positions from
its polynomials), the steps otherwise, and say which."""

from __future__ import annotations

import base64
import dataclasses
import re

import numpy as np
from conftest import FIXTURES
from paretoswarm.formats import load_map
from paretoswarm.plan import Plan
from paretoswarm.refine import flight_of
from paretoswarm.viz.render import render_plan
from paretoswarm.viz.viewer import FLIGHT_FRAME_SECONDS, write_viewer


def page_positions(text: str) -> tuple[np.ndarray, list]:
    """The positions the page decodes (`CELL_POSITIONS_JS`'s arithmetic) and its size."""
    call = re.search(r'cellPositions\("([^"]*)", (\d+), (\d+), (\d+), (\[[^\]]*\]), (\[[^\]]*\])\)', text)
    raw, bits, robots, steps = call.group(1), int(call.group(2)), int(call.group(3)), int(call.group(4))
    origin, size = np.array(eval(call.group(5))), np.array(eval(call.group(6)))  # noqa: S307 - numbers only
    cells = np.frombuffer(base64.b64decode(raw), dtype="<i2" if bits == 16 else "<i4").reshape(robots, steps, 3)
    return np.round((origin + cells * size) * 1e4) / 1e4, size.tolist()


def test_the_viewer_plays_the_refined_flight_from_its_polynomials(tmp_path):
    plan = Plan.load(FIXTURES / "tiny-2d-refined.plan.json")
    flight = flight_of(plan)
    text = write_viewer(plan, load_map(plan.map).blocked, tmp_path / "v.html").read_text()
    assert "Drawn: the refined flight" in text
    positions, _ = page_positions(text)
    times = np.minimum(np.arange(positions.shape[1]) * FLIGHT_FRAME_SECONDS, flight.duration)
    assert times[-1] == flight.duration
    assert np.abs(positions - flight.sample(times)).max() <= 0.0006  # millimetres, rounded
    # the table gives each drone's arrival in the flight beside its arrival step
    rows = re.findall(r"<tr><td>([^<]*)</td><td>\d+</td><td>(\d+)</td><td>([0-9.]+)</td>", text)
    assert "arrival (s of the flight)" in text and len(rows) == len(plan.robots)
    for (name, step, seconds), r in zip(rows, plan.robots, strict=True):
        assert (name, int(step)) == (r.name, r.arrival)
        assert float(seconds) == round(flight.arrival(flight.names.index(r.name)), 2)


def test_the_viewer_of_a_plan_without_a_flight_plays_its_steps(tmp_path):
    plan = dataclasses.replace(Plan.load(FIXTURES / "tiny-2d-refined.plan.json"), flight=None)
    text = write_viewer(plan, load_map(plan.map).blocked, tmp_path / "v.html").read_text()
    assert "Drawn: the plan&#x27;s steps" in text or "Drawn: the plan's steps" in text
    positions, size = page_positions(text)
    assert size == list(plan.cell_size) and positions.shape[1] == plan.makespan + 1
    assert "arrival (step)" in text and "of the flight" not in text


def test_render_draws_the_refined_flight_and_says_so(tmp_path):
    plan = Plan.load(FIXTURES / "tiny-2d-refined.plan.json")
    report = render_plan(plan, load_map(plan.map).blocked, tmp_path / "r.gif", frames_per_step=1, fps=4)
    assert any(n.startswith("drawn: the plan's refined flight") for n in report.notes)
    plain = dataclasses.replace(plan, flight=None)
    report = render_plan(plain, load_map(plan.map).blocked, tmp_path / "s.gif", frames_per_step=1, fps=4)
    assert any(n.startswith("drawn: the plan's steps") for n in report.notes)
