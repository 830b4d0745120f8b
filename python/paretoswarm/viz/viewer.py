"""An offline, self-contained HTML viewer of a plan: ``paretoswarm view PLAN.json
-o viewer.html [--serve]``.

One file, no CDN: plotly's JavaScript is embedded. The 3D scene shows the obstacles
(without the room's ring of walls) and the robots; a one-plane map is shown from the top
instead (a 2D plot with equal axes that fits the whole map, obstacles as cells); play/pause buttons, speed buttons and
a timeline slider step through the plan's time steps; clicking a robot in the legend hides
or shows it (double-click isolates it); a table lists every robot's path length, arrival,
waits and backs. The page keeps its state in ``window.paretoswarm`` (the plan's positions,
and the frame the slider is on) for scripts and tests.

`plan_figure` is the scene of the front viewer (`front_viewer`) too.
"""

from __future__ import annotations

import colorsys
import html
from pathlib import Path

import numpy as np

from ..errors import InvalidInputError
from ..formats.thesis_map import without_ring
from ..output import atomic_write
from ..plan import Plan
from .page import TRACK_FRAME_JS, check_html_path, figure_html, page, plotly_text, script_json

MAX_OBSTACLES = 6000
SPEEDS = (0.5, 1.0, 2.0, 4.0)
#: Seconds per plan step at speed 1x.
STEP_SECONDS = 0.5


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


def plan_positions(plan: Plan) -> np.ndarray:
    """Every robot's position (metres) at every step: (robots, steps, 3). Raises
    `InvalidInputError` when the plan has no robots or schedules of different lengths."""
    if not plan.robots:
        raise InvalidInputError("cannot show the plan: it has no robots")
    lengths = {len(r.schedule) for r in plan.robots}
    if len(lengths) > 1:
        short, long = min(plan.robots, key=lambda r: len(r.schedule)), max(plan.robots, key=lambda r: len(r.schedule))
        raise InvalidInputError(
            f"cannot show the plan: the schedule of robot {short.name[:60]!r} has {len(short.schedule)} steps, "
            f"that of {long.name[:60]!r} {len(long.schedule)} (a plan's schedules are all of one length)"
        )
    schedules = np.array([r.schedule for r in plan.robots], dtype=float)
    return np.asarray(plan.origin) + schedules * np.asarray(plan.cell_size)


def is_top_view(blocked: np.ndarray) -> bool:
    """A one-plane map is shown from the top (2D), any other in a 3D scene."""
    return blocked.shape[2] == 1


def plan_figure(plan: Plan, blocked: np.ndarray, step_seconds: float = STEP_SECONDS):
    """The plotly figure and the positions it shows: obstacles (trace 0), one trace per
    robot (1..n), one frame per time step, named by the step; a top view for a one-plane
    map."""
    pos = plan_positions(plan)
    if is_top_view(blocked):
        return _top_view(plan, blocked, pos, step_seconds), pos
    return _scene_3d(plan, blocked, pos, step_seconds), pos


def scene_title(plan: Plan, top_view: bool) -> str:
    """The scene's title (text: plotly reads it as HTML, so no robot name goes in)."""
    view = " (top view)" if top_view else ""
    return f"{len(plan.robots)} robots, makespan {plan.makespan} steps, sum of costs {plan.sum_of_costs}{view}"


#: Frames are redrawn, without a transition between them: in the top view, plotly drops
#: the obstacle heatmap from the page during a transition or at a frame without redraw (a
#: 3D scene has no transitions anyway).
STILL_FRAME = {"frame": {"duration": 0, "redraw": True}, "transition": {"duration": 0}, "mode": "immediate"}


def play_options(step_seconds: float, speed: float) -> dict:
    """Plotly.animate's options for playing the frames at ``speed``."""
    duration = int(step_seconds * 1000 / speed)
    return {"frame": {"duration": duration, "redraw": True}, "transition": {"duration": 0}, "fromcurrent": True}


def _controls(steps: int, step_seconds: float) -> tuple[dict, dict]:
    """The play/pause buttons and the timeline slider."""
    play = [
        {"label": f"play {speed:g}x", "method": "animate", "args": [None, play_options(step_seconds, speed)]}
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
                "args": [[str(t)], STILL_FRAME],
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
            text=[plotly_text(robot.name)],
            textposition="top center",
            hovertemplate=f"{plotly_text(robot.name)}<extra></extra>",
            marker={"size": max(5, min(12, 500 // max(nx, ny))), "color": colours[r], "line": {"width": 1}},
            name=plotly_text(robot.name),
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
    buttons, slider = _controls(pos.shape[1], step_seconds)
    fig = go.Figure(data=[obstacles, *robots], frames=frames)
    half = cell / 2
    fig.update_layout(
        title=scene_title(plan, top_view=True),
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
            # Drawn on the WebGL canvas, where an HTML entity would show as such: the raw
            # name, kept out of the (HTML) hover label by the template.
            text=[robot.name],
            hovertemplate=f"{plotly_text(robot.name)}<br>(%{{x:.2f}}, %{{y:.2f}}, %{{z:.2f}}) m<extra></extra>",
            marker={"size": 7, "color": colours[r]},
            name=plotly_text(robot.name),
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
    buttons, slider = _controls(steps, step_seconds)
    extent = origin + (np.array(blocked.shape) - 1) * cell
    fig = go.Figure(data=[_obstacle_trace(blocked, cell, origin), *robots], frames=frames)
    fig.update_layout(
        title=scene_title(plan, top_view=False),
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


PLAN_SCRIPT = """window.paretoswarm = {{positions: {positions}, names: {names}, frame: 0}};
{track_frame}
trackFrame(document.getElementById("scene"), window.paretoswarm);"""


def write_viewer(plan: Plan, blocked: np.ndarray, out: str | Path) -> Path:
    """Write the self-contained viewer of ``plan`` to ``out`` (.html)."""
    out = check_html_path(out)
    fig, pos = plan_figure(plan, blocked)
    title = f"paretoswarm plan: {Path(plan.map).name if plan.map else 'plan'}"
    body = f"<h2>{html.escape(title)}</h2>{figure_html(fig, 'scene', with_plotlyjs=True)}{_table(plan)}"
    script = PLAN_SCRIPT.format(
        positions=script_json(np.round(pos, 4).tolist()),
        names=script_json([r.name for r in plan.robots]),
        track_frame=TRACK_FRAME_JS,
    )
    atomic_write(out, page(title, body, script))  # the folder must exist: one rule for every output
    return out
