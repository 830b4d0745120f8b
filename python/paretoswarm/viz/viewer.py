"""An offline, self-contained HTML viewer of a plan (issue #5): ``paretoswarm view PLAN.json
-o viewer.html [--serve]``.

One file, no CDN: plotly's JavaScript is embedded. The 3D scene shows the obstacles
(without the room's ring of walls) and the robots; play/pause buttons, speed buttons and
a timeline slider step through the plan's time steps; clicking a robot in the legend hides
or shows it (double-click isolates it); a table lists every robot's path length, arrival,
waits and backs. The page keeps its state in ``window.paretoswarm`` (the plan's positions,
and the frame the slider is on) for scripts and tests.
"""

from __future__ import annotations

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


def plan_figure(plan: Plan, blocked: np.ndarray, step_seconds: float = 0.5):
    """The plotly figure: obstacles, one trace per robot, one frame per time step."""
    import plotly.graph_objects as go

    cell, origin = np.asarray(plan.cell_size), np.asarray(plan.origin)
    schedules = np.array([r.schedule for r in plan.robots], dtype=float)  # (robots, T + 1, 3)
    pos = origin + schedules * cell
    steps = pos.shape[1]
    palette = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf"]
    robots = [
        go.Scatter3d(
            x=[pos[r, 0, 0]],
            y=[pos[r, 0, 1]],
            z=[pos[r, 0, 2]],
            mode="markers+text",
            text=[robot.name],
            marker={"size": 7, "color": palette[r % len(palette)]},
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
    duration = int(step_seconds * 1000)
    play = [
        {
            "label": f"play {speed:g}x",
            "method": "animate",
            "args": [None, {"frame": {"duration": int(duration / speed), "redraw": True}, "fromcurrent": True}],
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
                "args": [[str(t)], {"frame": {"duration": 0, "redraw": True}, "mode": "immediate"}],
            }
            for t in range(steps)
        ],
    }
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
        updatemenus=[{"type": "buttons", "direction": "left", "x": 0.0, "y": 0.0, "buttons": [*play, pause]}],
        sliders=[slider],
        margin={"l": 0, "r": 0, "t": 40, "b": 0},
        height=700,
    )
    return fig, pos


def _table(plan: Plan) -> str:
    rows = "".join(
        f"<tr><td>{html.escape(r.name)}</td><td>{len(r.path) - 1}</td><td>{r.arrival}</td>"
        f"<td>{r.waits}</td><td>{r.backs}</td></tr>"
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
