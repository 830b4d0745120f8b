"""An offline, self-contained HTML viewer of a plan: ``paretoswarm view PLAN.json
-o viewer.html [--serve]``.

One file, no CDN: plotly's JavaScript is embedded. The 3D scene shows the obstacles
(without the room's ring of walls) and the robots; a one-plane map is shown from the top
instead (a 2D plot with equal axes that fits the whole map, obstacles as cells); play/pause buttons, speed buttons and
a timeline slider step through the plan's time steps; clicking a robot in the legend hides
or shows it (double-click isolates it); a table lists every robot's path length, arrival,
waits and backs. The page keeps its state in ``window.paretoswarm`` (the plan's positions,
and the frame the slider is on) for scripts and tests.
"""

from __future__ import annotations

import colorsys
import html
import json
from pathlib import Path

import numpy as np

from ..errors import InvalidInputError
from ..formats.thesis_map import without_ring
from ..output import atomic_write
from ..plan import Plan

MAX_OBSTACLES = 6000
SPEEDS = (0.5, 1.0, 2.0, 4.0)


def _obstacle_trace(blocked: np.ndarray, cell, origin):
    import plotly.graph_objects as go

    cells = np.argwhere(without_ring(blocked))
    step = 1
    while len(cells) > MAX_OBSTACLES:
        step += 1
        cells = np.argwhere(without_ring(blocked)[::step, ::step, ::step]) * step
    xyz = origin + cells * cell
    return go.Scatter3d(
        x=xyz[:, 0],
        y=xyz[:, 1],
        z=xyz[:, 2],
        mode="markers",
        marker={"symbol": "square", "size": 4 * step, "color": "#34495e", "opacity": 0.35},
        name="obstacles",
        hoverinfo="skip",
    )


#: Colours of small fleets (matplotlib's tab10); larger fleets get `palette`'s spread.
TAB10 = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#7f7f7f"]


def palette(n: int) -> list[str]:
    """``n`` colours that stay apart: tab10 up to 10 robots, beyond that hues spaced by the
    golden angle (no two neighbours in the list look alike, however many there are) in three
    alternating lightness levels."""
    if n <= len(TAB10):
        return TAB10[:n]
    colours = []
    for k in range(n):
        hue = (k * 0.618033988749895) % 1.0
        light = (0.45, 0.30, 0.62)[k % 3]
        r, g, b = colorsys.hls_to_rgb(hue, light, 0.85)
        colours.append(f"#{round(r * 255):02x}{round(g * 255):02x}{round(b * 255):02x}")
    return colours


def plan_figure(plan: Plan, blocked: np.ndarray, step_seconds: float = 0.5):
    """The plotly figure: obstacles, one trace per robot, one frame per time step; a top
    view for a one-plane map."""
    cell, origin = np.asarray(plan.cell_size), np.asarray(plan.origin)
    schedules = np.array([r.schedule for r in plan.robots], dtype=float)  # (robots, T + 1, 3)
    pos = origin + schedules * cell
    if blocked.shape[2] == 1:
        return _top_view(plan, blocked, pos, step_seconds), pos
    return _scene_3d(plan, blocked, pos, step_seconds), pos


def _controls(steps: int, step_seconds: float, redraw: bool) -> tuple[dict, dict]:
    """The play/pause buttons and the timeline slider."""
    duration = int(step_seconds * 1000)
    play = [
        {
            "label": f"play {speed:g}x",
            "method": "animate",
            "args": [None, {"frame": {"duration": int(duration / speed), "redraw": redraw}, "fromcurrent": True}],
        }
        for speed in SPEEDS
    ]
    pause = {
        "label": "pause",
        "method": "animate",
        "args": [[None], {"frame": {"duration": 0, "redraw": False}, "mode": "immediate"}],
    }
    slider = {
        "active": 0,
        "currentvalue": {"prefix": "t = "},
        "steps": [
            {
                "label": str(t),
                "method": "animate",
                "args": [[str(t)], {"frame": {"duration": 0, "redraw": redraw}, "mode": "immediate"}],
            }
            for t in range(steps)
        ],
    }
    buttons = {"type": "buttons", "direction": "left", "x": 0.0, "y": 0.0, "buttons": [*play, pause]}
    return buttons, slider


def _top_view(plan: Plan, blocked: np.ndarray, pos: np.ndarray, step_seconds: float):
    """A one-plane map from above: obstacle cells as a heatmap, robots as labelled markers,
    equal axes spanning the whole map (nothing cropped)."""
    import plotly.graph_objects as go

    cell, origin = np.asarray(plan.cell_size), np.asarray(plan.origin)
    nx, ny, _ = blocked.shape
    colours = palette(len(plan.robots))
    obstacles = go.Heatmap(
        z=blocked[:, :, 0].T.astype(int),
        x=origin[0] + np.arange(nx) * cell[0],
        y=origin[1] + np.arange(ny) * cell[1],
        colorscale=[[0, "#ffffff"], [1, "#34495e"]],
        showscale=False,
        hoverinfo="skip",
        name="obstacles",
    )
    many = len(plan.robots) > 40  # labels would cover the map: names on hover only
    robots = [
        go.Scatter(
            x=[pos[r, 0, 0]],
            y=[pos[r, 0, 1]],
            mode="markers" if many else "markers+text",
            text=[robot.name],
            textposition="top center",
            hovertemplate=f"{html.escape(robot.name)}<extra></extra>",
            marker={"size": max(5, min(12, 500 // max(nx, ny))), "color": colours[r], "line": {"width": 1}},
            name=robot.name,
        )
        for r, robot in enumerate(plan.robots)
    ]
    frames = [
        go.Frame(
            name=str(t),
            data=[go.Scatter(x=[pos[r, t, 0]], y=[pos[r, t, 1]]) for r in range(len(robots))],
            traces=list(range(1, 1 + len(robots))),
        )
        for t in range(pos.shape[1])
    ]
    buttons, slider = _controls(pos.shape[1], step_seconds, redraw=False)
    fig = go.Figure(data=[obstacles, *robots], frames=frames)
    half = cell / 2
    fig.update_layout(
        title=f"{len(plan.robots)} robots, makespan {plan.makespan} steps, sum of costs {plan.sum_of_costs} (top view)",
        xaxis={
            "range": [origin[0] - half[0], origin[0] + (nx - 0.5) * cell[0]],
            "title": "x (m)",
            "constrain": "domain",
        },
        yaxis={
            "range": [origin[1] - half[1], origin[1] + (ny - 0.5) * cell[1]],
            "title": "y (m)",
            "scaleanchor": "x",
            "scaleratio": 1,
            "constrain": "domain",
        },
        updatemenus=[buttons],
        sliders=[slider],
        margin={"l": 40, "r": 0, "t": 40, "b": 0},
        height=750,
        plot_bgcolor="#ffffff",
    )
    return fig


def _scene_3d(plan: Plan, blocked: np.ndarray, pos: np.ndarray, step_seconds: float):
    import plotly.graph_objects as go

    cell, origin = np.asarray(plan.cell_size), np.asarray(plan.origin)
    steps = pos.shape[1]
    colours = palette(len(plan.robots))
    robots = [
        go.Scatter3d(
            x=[pos[r, 0, 0]],
            y=[pos[r, 0, 1]],
            z=[pos[r, 0, 2]],
            mode="markers+text",
            text=[robot.name],
            marker={"size": 7, "color": colours[r]},
            name=robot.name,
        )
        for r, robot in enumerate(plan.robots)
    ]
    first = 1  # trace 0 is the obstacles
    frames = [
        go.Frame(
            name=str(t),
            data=[go.Scatter3d(x=[pos[r, t, 0]], y=[pos[r, t, 1]], z=[pos[r, t, 2]]) for r in range(len(robots))],
            traces=list(range(first, first + len(robots))),
        )
        for t in range(steps)
    ]
    buttons, slider = _controls(steps, step_seconds, redraw=True)
    extent = origin + (np.array(blocked.shape) - 1) * cell
    fig = go.Figure(data=[_obstacle_trace(blocked, cell, origin), *robots], frames=frames)
    fig.update_layout(
        title=f"{len(plan.robots)} robots, makespan {plan.makespan} steps, sum of costs {plan.sum_of_costs}",
        scene={
            "xaxis": {"range": [origin[0] - cell[0], extent[0] + cell[0]], "title": "x (m)"},
            "yaxis": {"range": [origin[1] - cell[1], extent[1] + cell[1]], "title": "y (m)"},
            "zaxis": {"range": [origin[2] - cell[2], extent[2] + cell[2]], "title": "z (m)"},
            "aspectmode": "data",
        },
        updatemenus=[buttons],
        sliders=[slider],
        margin={"l": 0, "r": 0, "t": 40, "b": 0},
        height=700,
    )
    return fig


def _table(plan: Plan) -> str:
    rows = "".join(
        f"<tr><td>{html.escape(r.name)}</td><td>{r.length}</td><td>{r.arrival}</td>"
        f"<td>{r.waits}</td><td>{'—' if r.backs is None else r.backs}</td></tr>"
        for r in plan.robots
    )
    head = "<tr><th>robot</th><th>path length</th><th>arrival</th><th>waits</th><th>backs</th></tr>"
    return f'<table id="arrivals">{head}{rows}</table>'


PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{title}</title>
<style>body{{font-family:sans-serif;margin:1em}} table{{border-collapse:collapse;margin-top:1em}}
td,th{{border:1px solid #ccc;padding:2px 8px;text-align:right}}</style></head>
<body><h2>{title}</h2>{plot}{table}
<script>
window.paretoswarm = {{positions: {positions}, names: {names}, frame: 0}};
(function () {{
  var div = document.getElementById("scene");
  div.on("plotly_animated", function () {{
    window.paretoswarm.frame = Number(div.layout.sliders[0].active || 0);
  }});
  div.on("plotly_sliderchange", function (e) {{ window.paretoswarm.frame = Number(e.step.label); }});
}})();
</script></body></html>
"""


def write_viewer(plan: Plan, blocked: np.ndarray, out: str | Path) -> Path:
    """Write the self-contained viewer of ``plan`` to ``out`` (.html)."""
    out = Path(out)
    if out.suffix.lower() not in (".html", ".htm"):
        raise InvalidInputError(f"{out}: the viewer is an .html file")
    fig, pos = plan_figure(plan, blocked)
    plot = fig.to_html(include_plotlyjs=True, full_html=False, div_id="scene", auto_play=False)
    title = html.escape(f"paretoswarm plan: {Path(plan.map).name if plan.map else 'plan'}")
    page = PAGE.format(
        title=title,
        plot=plot,
        table=_table(plan),
        positions=json.dumps(np.round(pos, 4).tolist()),
        names=json.dumps([r.name for r in plan.robots]),
    )
    atomic_write(out, page)  # the folder must exist: one rule for every output
    return out
