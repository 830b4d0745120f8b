"""An offline, self-contained HTML viewer of a Pareto front: ``paretoswarm view FRONT.json
-o front.html [--serve]``.

One file, no CDN (plotly's JavaScript is embedded once). At the top, the front: for two
robots their arrivals in the plane, for more the points in the (makespan, sum of arrivals)
plane, where points that share a place are one marker (hovering lists them; clicking again
goes to the next); beside it a table of every point (index, makespan, sum, each robot's
arrival), scrollable both ways. Below, the scene of the plan viewer (`viewer.plan_figure`)
showing the selected point's plan; clicking a point or a row loads its plan into the scene
and plays it.

Size: the page holds the positions of at most `MAX_PLAYABLE_POINTS` points and
`MAX_PLAYABLE_STEPS` robot-steps over all of them (the first point always), in the
front's order (smallest sum of arrivals first), rounded to 4 decimals; it says when points
were left out, and lists those without playing them.

``window.paretoswarm`` holds ``names``, ``points`` ([{index, arrivals, makespan, sum}]),
``selected`` (the index shown), ``positions`` (its plan: robots x steps x 3 metres),
``frame`` (the step shown), ``autoplay`` (whether choosing a point plays it; true) and
``select(index)`` (choose a point; a promise of whether it could be shown).
"""

from __future__ import annotations

import html
from collections import defaultdict
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InvalidInputError
from ..output import atomic_write
from .page import PLAN_FRAMES_JS, TRACK_FRAME_JS, check_html_path, figure_html, page, plotly_text, script_json
from .viewer import (
    MAX_SLIDER_STEPS,
    STEP_SECONDS,
    STILL_FRAME,
    is_top_view,
    plan_figure,
    plan_positions,
    play_options,
    scene_title,
)

if TYPE_CHECKING:
    from ..front import Front, FrontPoint

#: Points whose plans the page can play, at most.
MAX_PLAYABLE_POINTS = 500
#: Robot-steps (a plan has robots x (makespan + 1)) of all playable plans together, at
#: most: about 20 MB of positions.
MAX_PLAYABLE_STEPS = 1_000_000
#: Points listed in the hover label of a place several points share.
HOVER_POINTS = 6
#: Robots per line of a hover label.
HOVER_ROBOTS_PER_LINE = 8

# The chart is drawn (and its width fixed) before the table beside it exists: a grid of
# auto-fill columns gives it its column already, where a flex row would give it the width.
STYLE = """
.front-row{display:grid;grid-template-columns:repeat(auto-fill,minmax(420px,1fr));gap:1em;align-items:start}
.front-row>*{min-width:0} .points-wrap{max-height:430px;overflow:auto;border:1px solid #ccc}
#points{margin-top:0} #points th{position:sticky;top:0;background:#f2f2f2;z-index:1}
#points td:first-child,#points th:first-child{position:sticky;left:0;background:#f2f2f2}
#points th:first-child{z-index:2} #points tr[data-index]{cursor:pointer}
#points tr[data-index]:hover td{background:#eef4ff}
#points tr.selected td,#points tr.selected:hover td{background:#ffe49a}
#points tr.unplayable td{color:#999} #status{color:#a33;min-height:1.2em}
"""


def playable_points(front: Front) -> list[FrontPoint]:
    """The points whose plans the page holds: the front's first ones (smallest sum of
    arrivals first) within `MAX_PLAYABLE_POINTS` and `MAX_PLAYABLE_STEPS`, at least one."""
    chosen, steps = [], 0
    for p in sorted(front.points, key=lambda p: (p.sum_of_costs, p.index)):
        cost = sum(len(r.schedule) for r in p.plan.robots)
        if chosen and (len(chosen) == MAX_PLAYABLE_POINTS or steps + cost > MAX_PLAYABLE_STEPS):
            break
        chosen.append(p)
        steps += cost
    return chosen


def _place(front: Front, p: FrontPoint) -> tuple[int, int]:
    """Where the chart draws a point: two robots' arrivals, else (makespan, sum)."""
    if len(front.robots) == 2:
        return p.arrivals[front.robots[0]], p.arrivals[front.robots[1]]
    return p.makespan, p.sum_of_costs


def _arrival_text(front: Front, p: FrontPoint) -> str:
    """The hover lines of one point (HTML: names escaped)."""
    pairs = [f"{plotly_text(n)} {p.arrivals[n]}" for n in front.robots]
    lines = [", ".join(pairs[k : k + HOVER_ROBOTS_PER_LINE]) for k in range(0, len(pairs), HOVER_ROBOTS_PER_LINE)]
    return f"<b>point {p.index}</b>: makespan {p.makespan}, sum {p.sum_of_costs}<br>" + "<br>".join(lines)


def _groups(front: Front) -> list[list[FrontPoint]]:
    """The points by chart place, in the front's order."""
    places: dict[tuple[int, int], list[FrontPoint]] = defaultdict(list)
    for p in front.points:
        places[_place(front, p)].append(p)
    return list(places.values())


def _group_hover(front: Front, group: list[FrontPoint], playable: set[int]) -> str:
    shown = "<br>".join(_arrival_text(front, p) for p in group[:HOVER_POINTS])
    notes = []
    if len(group) > HOVER_POINTS:
        notes.append(f"and {len(group) - HOVER_POINTS} more points here")
    if len(group) > 1:
        notes.append("click again for the next")
    if not any(p.index in playable for p in group):
        notes.append("not playable in this page")
    return shown + "".join(f"<br><i>{n}</i>" for n in notes)


def front_figure(front: Front, groups: list[list[FrontPoint]], playable: set[int], selected: FrontPoint):
    """The chart: for two robots the staircase of the region the front dominates, then the
    points (one marker per place), then a ring on the selected one, which takes no clicks:
    they reach the marker under it. `_chart_traces` numbers them."""
    import plotly.graph_objects as go

    places = [_place(front, g[0]) for g in groups]
    counts = [len(g) for g in groups]
    traces = []
    if len(front.robots) == 2:
        stairs = sorted(places)
        traces.append(
            go.Scatter(
                x=[x for x, _ in stairs],
                y=[y for _, y in stairs],
                mode="lines",
                line={"shape": "hv", "color": "#bbbbbb", "width": 1},
                hoverinfo="skip",
                showlegend=False,
            )
        )
    traces.append(
        go.Scatter(
            x=[x for x, _ in places],
            y=[y for _, y in places],
            mode="markers+text" if max(counts) > 1 else "markers",
            text=[str(c) if c > 1 else "" for c in counts],
            textposition="middle right",
            hovertext=[_group_hover(front, g, playable) for g in groups],
            hoverinfo="text",
            marker={
                "size": [min(10 + 2 * (c - 1), 24) for c in counts],
                "color": ["#1f77b4" if any(p.index in playable for p in g) else "#bbbbbb" for g in groups],
                "line": {"width": 1, "color": "#ffffff"},
            },
            showlegend=False,
            name="points",
        )
    )
    x, y = _place(front, selected)
    traces.append(
        go.Scatter(
            x=[x],
            y=[y],
            mode="markers",
            marker={"size": 22, "color": "rgba(0,0,0,0)", "line": {"width": 3, "color": "#d62728"}},
            hoverinfo="skip",
            showlegend=False,
            name="selected",
        )
    )
    if len(front.robots) == 2:
        axes = [f"arrival of {plotly_text(n)} (steps)" for n in front.robots]
    else:
        axes = ["makespan (steps)", "sum of arrivals (steps)"]
    fig = go.Figure(data=traces)
    fig.update_layout(
        xaxis={"title": axes[0], "dtick": 1 if _span(places, 0) <= 20 else None},
        yaxis={"title": axes[1], "dtick": 1 if _span(places, 1) <= 20 else None},
        height=430,
        margin={"l": 60, "r": 20, "t": 20, "b": 50},
        hovermode="closest",
        clickmode="event",
    )
    return fig


def _chart_traces(front: Front) -> dict:
    """The chart's trace numbers of the points and of the ring (two robots: after the
    staircase)."""
    points = 1 if len(front.robots) == 2 else 0
    return {"points": points, "ring": points + 1}


def _span(places: list[tuple[int, int]], axis: int) -> int:
    values = [p[axis] for p in places]
    return max(values) - min(values)


def _points_table(front: Front, playable: set[int], selected: int) -> str:
    heads = "".join(f"<th>{html.escape(n)}</th>" for n in front.robots)
    rows = []
    for p in front.points:
        flags = (("selected", p.index == selected), ("unplayable", p.index not in playable))
        classes = " ".join(name for name, on in flags if on)
        note = "" if p.index in playable else ' title="its plan is not in this page"'
        cells = "".join(f"<td>{p.arrivals[n]}</td>" for n in front.robots)
        rows.append(
            f'<tr data-index="{p.index}" tabindex="0" class="{classes}"{note}>'
            f"<td>{p.index}</td><td>{p.makespan}</td><td>{p.sum_of_costs}</td>{cells}</tr>"
        )
    head = f"<thead><tr><th>point</th><th>makespan</th><th>sum</th>{heads}</tr></thead>"
    return f'<div class="points-wrap"><table id="points">{head}<tbody>{"".join(rows)}</tbody></table></div>'


def _summary(front: Front, playable: list[FrontPoint]) -> str:
    """The header's lines (HTML)."""
    n = len(front.points)
    kind = "exact" if front.exact else f"approximate ({', '.join(front.approximations) or 'no reason given'})"
    paths = "over all combinations of candidate paths" if front.over_combinations else "of the planner's paths"
    lines = [
        f'<p id="summary">{n} point{"s" if n != 1 else ""}, {html.escape(kind)}: the Pareto front {paths} for '
        f"{len(front.robots)} robots ({html.escape(front.collision)} collision model"
        f"{', backing up allowed' if front.backing_up else ', no backing up'}). "
        "Click a point of the chart or a row of the table to play its plan.</p>"
    ]
    if not front.exact:
        lines.append("<p>Approximate: points may be missing from the front.</p>")
    if len(playable) < n:
        lines.append(
            f'<p id="left-out">This page holds the plans of {len(playable)} of the {n} points (smallest sum of '
            f"arrivals first, at most {MAX_PLAYABLE_POINTS} points and {MAX_PLAYABLE_STEPS:,} robot-steps); the other "
            f"{n - len(playable)} are listed but cannot be played.</p>"
        )
    return "".join(lines)


def _check(front: Front) -> None:
    if not front.points:
        raise InvalidInputError("cannot show the front: it has no points")
    problem = front.grid_disagreement()
    if problem:
        raise InvalidInputError(f"cannot show the front: its points do not share one grid: {problem}")


def _positions(p: FrontPoint) -> list:
    try:
        return np.round(plan_positions(p.plan), 4).tolist()
    except InvalidInputError as e:
        raise InvalidInputError(f"point {p.index}: {e}") from None


FRONT_SCRIPT = (
    TRACK_FRAME_JS
    + "\n"
    + PLAN_FRAMES_JS
    + """
(function () {
  var data = __DATA__;
  var scene = document.getElementById("scene"), chart = document.getElementById("front");
  var table = document.getElementById("points"), status = document.getElementById("status");
  var state = window.paretoswarm = {
    names: data.names, points: data.points, selected: data.selected,
    positions: data.positions[data.selected], frame: 0, autoplay: true, select: select
  };
  trackFrame(scene, state);
  Plotly.addFrames(scene, planFrames(scene, state.positions));

  function slider(steps) {
    var old = scene.layout.sliders[0], step = old.steps[0], out = [];
    var stride = Math.max(1, Math.ceil(steps / data.maxSliderSteps));
    for (var t = 0; t < steps; t += stride) {
      out.push({label: String(t), method: step.method, args: [[String(t)], step.args[1]]});
    }
    if (out[out.length - 1].label !== String(steps - 1)) {
      out.push({label: String(steps - 1), method: step.method, args: [[String(steps - 1)], step.args[1]]});
    }
    return Object.assign({}, old, {active: 0, steps: out});
  }
  function showPlan(index) {
    var pos = data.positions[index];
    var title = Object.assign({}, scene.layout.title, {text: data.titles[index]});
    var layout = Object.assign({}, scene.layout, {sliders: [slider(pos[0].length)], title: title});
    return Plotly.react(scene, {data: firstTraces(scene, pos), layout: layout, frames: planFrames(scene, pos)});
  }
  function mark(index) {
    var place = data.places[index];
    Array.prototype.forEach.call(table.querySelectorAll("tr.selected"), function (row) {
      row.classList.remove("selected");
    });
    var row = table.querySelector('tr[data-index="' + index + '"]');
    row.classList.add("selected");
    row.scrollIntoView({block: "nearest", inline: "nearest"});
    return Plotly.restyle(chart, {x: [[place[0]]], y: [[place[1]]]}, [data.traces.ring]);
  }
  // One choice at a time: a click while the scene is being replaced waits for it.
  var queue = Promise.resolve(true);
  function select(index) {
    queue = queue.catch(function () {}).then(function () { return show(index); });
    return queue;
  }
  function show(index) {
    if (!data.positions.hasOwnProperty(index)) {
      status.textContent = "The plan of point " + index + " is not in this page (see above).";
      return Promise.resolve(false);
    }
    status.textContent = "";
    // Stop a playing animation first: it would go on with the old plan's frames.
    return Plotly.animate(scene, [null], data.still)
      .then(function () { return showPlan(index); })
      .then(function () { return Plotly.animate(scene, ["0"], data.still); })  // from the start, also for play
      .then(function () {
        state.selected = index;
        state.positions = data.positions[index];
        state.frame = 0;
        return mark(index);
      })
      .then(function () {
        // Plotly rejects a playing animation's promise when something interrupts it.
        if (state.autoplay) Plotly.animate(scene, null, data.play).catch(function () {});
        return true;
      });
  }
  function next(group) {
    var playable = group.filter(function (i) { return data.positions.hasOwnProperty(i); });
    var k = playable.indexOf(state.selected);
    return playable.length ? playable[(k + 1) % playable.length] : group[0];
  }
  chart.on("plotly_click", function (e) {
    var hit = e.points.filter(function (p) { return p.curveNumber === data.traces.points; })[0];
    if (hit) select(next(data.groups[hit.pointNumber]));
  });
  table.addEventListener("click", function (e) {
    var row = e.target.closest("tr[data-index]");
    if (row) select(Number(row.dataset.index));
  });
  table.addEventListener("keydown", function (e) {
    var row = e.target.closest("tr[data-index]");
    if (row && (e.key === "Enter" || e.key === " ")) { e.preventDefault(); select(Number(row.dataset.index)); }
  });
})();"""
)


def write_front_viewer(front: Front, blocked: np.ndarray, out: str | Path) -> Path:
    """Write the self-contained viewer of ``front`` to ``out`` (.html); ``blocked`` is the
    map all its points' plans are on. Raises `InvalidInputError` for a front without
    points or whose points' plans do not share one grid."""
    out = check_html_path(out)
    _check(front)
    playable = playable_points(front)
    playable_ids = {p.index for p in playable}
    selected = front.points[0]
    groups = _groups(front)
    top = is_top_view(blocked)
    titles = {p.index: f"point {p.index}: {scene_title(p.plan, top)}" for p in playable}
    scene, _ = plan_figure(selected.plan, blocked)
    scene.update_layout(title=titles[selected.index])
    chart = front_figure(front, groups, playable_ids, selected)
    title = f"paretoswarm front: {Path(front.map).name if front.map else 'front'}"
    body = (
        f"<h2>{html.escape(title)}</h2>{_summary(front, playable)}"
        f'<div class="front-row"><div class="chart">{figure_html(chart, "front", with_plotlyjs=True)}</div>'
        f"{_points_table(front, playable_ids, selected.index)}</div>"
        f'<p id="status" role="status"></p>{figure_html(scene, "scene", with_plotlyjs=False)}'
    )
    data = {
        "names": front.robots,
        "points": [
            {"index": p.index, "arrivals": p.arrivals, "makespan": p.makespan, "sum": p.sum_of_costs}
            for p in front.points
        ],
        "selected": selected.index,
        "positions": {p.index: _positions(p) for p in playable},
        "titles": titles,
        "places": [_place(front, p) for p in front.points],  # by index: points are numbered in order
        "groups": [[p.index for p in g] for g in groups],
        "play": play_options(STEP_SECONDS, 1.0),
        "still": STILL_FRAME,
        "maxSliderSteps": MAX_SLIDER_STEPS,
        "traces": _chart_traces(front),
    }
    script = FRONT_SCRIPT.replace("__DATA__", script_json(data))
    atomic_write(out, page(title, body, script, STYLE))
    return out
