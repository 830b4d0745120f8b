"""An offline, self-contained HTML viewer of a plan: ``paretoswarm view PLAN.json
-o viewer.html [--serve]``.

One file, no CDN: plotly's JavaScript is embedded. The 3D scene shows the obstacles
(without the room's ring of walls) and the robots; a one-plane map is shown from the top
instead (a 2D plot with equal axes that fits the whole map, obstacles as cells); play/pause buttons, speed buttons and
a timeline slider step through the plan's time steps (or, when the plan carries a refined
flight, through that flight's frames, sampled from its polynomials: the page says which);
clicking a robot in the legend hides
or shows it (double-click isolates it); a table lists every robot's path length, arrival,
waits and backs. The page keeps its state in ``window.paretoswarm`` (the plan's positions,
and the frame the slider is on) for scripts and tests.

`plan_figure` is the scene of the front viewer (`front_viewer`) too.

Size: the page holds each robot's position at each step once (``window.paretoswarm``); the
animation's frames are made from them in the page (`PLAN_FRAMES_JS`), not written out per
step, and a fleet of more than `SEPARATE_TRACES` robots is one trace (markers coloured per
robot, named on hover) instead of one per robot: the page of the planner's own 2,000-robot
plan is written in seconds. `check_view_file` refuses, before the plan is read, a file
beyond `MAX_VIEW_BYTES` or a plan beyond `MAX_VIEW_STEPS` robot-steps (limits.py), which no
browser would play.
"""

from __future__ import annotations

import colorsys
import html
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InvalidInputError
from ..formats.thesis_map import without_ring
from ..limits import MAX_VIEW_BYTES, MAX_VIEW_STEPS
from ..output import atomic_write
from ..plan import Plan
from .page import (
    CELL_POSITIONS_JS,
    PLAN_FRAMES_JS,
    TRACK_FRAME_JS,
    cells_base64,
    cells_bits,
    check_html_path,
    figure_html,
    page,
    plotly_text,
    script_json,
)

MAX_OBSTACLES = 6000
#: Robots drawn as a trace each (a legend entry to hide or isolate each); a larger fleet is
#: one trace, since thousands of traces make plotly slow and the legend useless.
SEPARATE_TRACES = 50
#: Steps of the timeline slider at most: a longer plan's slider moves in strides (playing
#: still shows every step).
MAX_SLIDER_STEPS = 1000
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


#: Files up to this size are read as they are; a bigger one's robot-steps are counted
#: first, one robot at a time (`check_view_file`).
VIEW_COUNT_BYTES = 32 << 20


def check_view_file(path: str | Path) -> Path:
    """``path`` if ``view`` may read it: a regular file of at most `MAX_VIEW_BYTES`, and, for
    a plan, at most `MAX_VIEW_STEPS` robot-steps (counted one robot at a time for a file
    over `VIEW_COUNT_BYTES`, so that a plan too large is refused before it is read whole).
    Raises `FormatError` or `InvalidInputError`, one line."""
    from ..formats._text import read_bytes
    from ..formats.plan_compact import stream_plan
    from ..jsonfast import collector_paused

    path = Path(path)
    data = read_bytes(path, MAX_VIEW_BYTES, "file to view")  # refuses folders, devices, bigger files
    if len(data) <= VIEW_COUNT_BYTES:
        return path
    steps = [0]

    def count(_k, robot) -> None:
        if isinstance(robot, dict) and isinstance(robot.get("schedule"), list):
            steps[0] += len(robot["schedule"])

    try:
        with collector_paused():  # a robot's cells are lists without cycles
            header = stream_plan(data.decode("utf-8"), str(path), count)
    except (UnicodeDecodeError, InvalidInputError):
        return path  # not a plan the counter reads: the reader gives the exact reason
    if str(header.get("format", "")).startswith("paretoswarm.plan/"):
        robots = header.get("robots")
        _check_view_steps(steps[0], robots if isinstance(robots, int) else 0)
    return path


def load_viewable(path: str | Path):
    """The plan (a `CompactPlan`, refused as every reader of a plan refuses one) or the
    front (a `Front`) in the file at ``path``, by its ``format`` field: a plan of at most
    `WHOLE_BYTES` that the fast parser reads is parsed once and its schedules become arrays
    at once (`compact_plan_of`); anything else is read by the readers that name each
    problem (`check_view_file`, called first, bounds its size)."""
    from ..formats.plan_compact import WHOLE_BYTES, compact_plan_of, refuse_usable
    from ..front import load_plan_or_front
    from ..jsonfast import NOT_READ, loads_exact
    from ..plan import READABLE_FORMATS, read_plan_bytes

    data = read_plan_bytes(Path(path), "plan or front")
    document = loads_exact(data) if len(data) <= WHOLE_BYTES else NOT_READ
    del data
    found = document.get("format") if isinstance(document, dict) else None
    if found in READABLE_FORMATS:
        compact = compact_plan_of(document, path)
        refuse_usable(compact, path)
        return compact
    del document
    return load_plan_or_front(path)  # a front, or a file the readers must name the problem of


def _check_view_steps(steps: int, robots: int) -> None:
    if steps > MAX_VIEW_STEPS:
        raise InvalidInputError(
            f"cannot show the plan: its {robots} robots take {steps:,} robot-steps, more than the "
            f"{MAX_VIEW_STEPS:,} a viewer page can play (validate and render take any plan)"
        )


def plan_cells(plan) -> np.ndarray:
    """Every robot's cell at every step: (robots, steps, 3) ``int32``, of a `Plan` or a
    `CompactPlan` (whose schedules are arrays already). Raises `InvalidInputError` when the
    plan has no robots, schedules of different lengths, or more than `MAX_VIEW_STEPS`
    robot-steps."""
    robots = plan.robots
    if not robots:
        raise InvalidInputError("cannot show the plan: it has no robots")
    _check_view_steps(sum(len(r.schedule) for r in robots), len(robots))
    lengths = {len(r.schedule) for r in robots}
    if len(lengths) > 1:
        short, long = min(robots, key=lambda r: len(r.schedule)), max(robots, key=lambda r: len(r.schedule))
        raise InvalidInputError(
            f"cannot show the plan: the schedule of robot {short.name[:60]!r} has {len(short.schedule)} steps, "
            f"that of {long.name[:60]!r} {len(long.schedule)} (a plan's schedules are all of one length)"
        )
    if isinstance(robots[0].schedule, np.ndarray):
        return np.stack([r.schedule for r in robots]).astype(np.int32, copy=False)
    return np.array([r.schedule for r in robots], dtype=np.int32)


@dataclass(frozen=True)
class Shown:
    """What a page shows of a plan: its fields (``plan``: map, grid, makespan, sum of
    costs), the robots' names and every robot's cell at every step (`plan_cells`)."""

    plan: Plan
    names: list[str]
    cells: np.ndarray
    #: per robot: arrival, path length, steps back along its path (None without a path)
    arrivals: list[int]
    lengths: list[int]
    backs: list[int | None]


def shown(plan) -> Shown:
    """The `Shown` of a `Plan` or of a `CompactPlan` (read by `read_compact_plan`: its
    schedules are arrays, read in a fraction of the time); raises as `plan_cells` does."""
    cells = plan_cells(plan)
    header = getattr(plan, "header", plan)
    waits_moves = robot_counts([r.arrival for r in plan.robots], cells)
    lengths = [
        len(r.path) - 1 if r.path is not None else int(m) for r, m in zip(plan.robots, waits_moves[1], strict=True)
    ]
    backs = [None if r.path is None else _backs(r.path, r.schedule) for r in plan.robots]
    return Shown(header, [r.name for r in plan.robots], cells, [r.arrival for r in plan.robots], lengths, backs)


def _backs(path, schedule) -> int | None:
    """Steps of ``schedule`` back along ``path`` (lists of cells or arrays of them); None
    when the schedule leaves its path (an invalid plan, shown as it is: validate says why)."""
    index = {tuple(map(int, c)): i for i, c in enumerate(path)}
    at = [index.get(tuple(map(int, c))) for c in schedule]
    if None in at:
        return None
    return sum(1 for a, b in zip(at, at[1:], strict=False) if b < a)


def plan_positions(plan, cells: np.ndarray | None = None) -> np.ndarray:
    """Every robot's position (metres) at every step: (robots, steps, 3) of a `Plan` or a
    `Shown`; raises as `plan_cells` does."""
    if isinstance(plan, Shown):
        plan, cells = plan.plan, plan.cells
    cells = plan_cells(plan) if cells is None else cells
    return np.asarray(plan.origin) + cells * np.asarray(plan.cell_size)


def is_top_view(blocked: np.ndarray) -> bool:
    """A one-plane map is shown from the top (2D), any other in a 3D scene."""
    return blocked.shape[2] == 1


def plan_figure(
    plan,
    blocked: np.ndarray,
    step_seconds: float = STEP_SECONDS,
    positions: np.ndarray | None = None,
    drawn: str = "",
):
    """The plotly figure and the positions it shows of a `Plan` or a `Shown`: obstacles
    (trace 0), one trace per robot (1..n; beyond `SEPARATE_TRACES` robots, trace 1 holds
    them all), the robots at step 0; the page makes a frame per time step from the
    positions (`PLAN_FRAMES_JS`). A top view for a one-plane map. ``positions`` (robots,
    frames, 3 m): what to show instead of the cells (a refined flight's frames,
    ``step_seconds`` apart), said in the title by ``drawn``."""
    view = plan if isinstance(plan, Shown) else shown(plan)
    pos = plan_positions(view) if positions is None else positions
    if is_top_view(blocked):
        fig = _top_view(view, blocked, pos, step_seconds)
    else:
        fig = _scene_3d(view, blocked, pos, step_seconds)
    if drawn:
        fig.update_layout(title=f"{fig.layout.title.text}: {drawn}")
    return fig, pos


#: Seconds between a refined flight's frames in the viewer (played in real time at 1x),
#: more for a flight whose frames would pass `MAX_VIEW_STEPS` robot-steps.
FLIGHT_FRAME_SECONDS = 0.1
#: metres: a refined flight's positions are sent to the page in millimetres (`CELL_POSITIONS_JS`)
FLIGHT_QUANTUM = 0.001


def carried_flight(plan):
    """The refined flight (`refine.flight.Flight`) of a `Plan` or a `Shown`, or None."""
    from types import SimpleNamespace

    from ..refine import flight_of

    if isinstance(plan, Shown):  # the flight and the robots' names are all flight_of reads
        robots = [SimpleNamespace(name=name) for name in plan.names]
        plan = SimpleNamespace(flight=plan.plan.flight, robots=robots)
    return flight_of(plan)


def flight_frames(plan, flight=None) -> tuple[np.ndarray, float] | None:
    """The refined flight of a `Plan` or a `Shown` (or ``flight``, when read already) as
    frames: positions (robots, frames, 3 m) every ``dt`` seconds from 0 to its end, and
    ``dt``; None when the plan carries no flight."""
    flight = flight or carried_flight(plan)
    if flight is None:
        return None
    robots = len(flight.names)
    dt = max(FLIGHT_FRAME_SECONDS, flight.duration * robots / MAX_VIEW_STEPS)
    count = int(np.ceil(flight.duration / dt - 1e-9)) + 1
    times = np.minimum(np.arange(count) * dt, flight.duration)
    return flight.sample(times), dt


def scene_title(plan, top_view: bool) -> str:
    """The scene's title of a `Plan` or a `Shown` (text: plotly reads it as HTML, so no
    robot name goes in)."""
    robots = len(plan.names) if isinstance(plan, Shown) else len(plan.robots)
    header = plan.plan if isinstance(plan, Shown) else plan
    view = " (top view)" if top_view else ""
    return f"{robots} robots, makespan {header.makespan} steps, sum of costs {header.sum_of_costs}{view}"


#: Frames are redrawn, without a transition between them: in the top view, plotly drops
#: the obstacle heatmap from the page during a transition or at a frame without redraw (a
#: 3D scene has no transitions anyway).
STILL_FRAME = {"frame": {"duration": 0, "redraw": True}, "transition": {"duration": 0}, "mode": "immediate"}


def play_options(step_seconds: float, speed: float) -> dict:
    """Plotly.animate's options for playing the frames at ``speed``."""
    duration = int(step_seconds * 1000 / speed)
    return {"frame": {"duration": duration, "redraw": True}, "transition": {"duration": 0}, "fromcurrent": True}


def slider_steps(steps: int) -> list[int]:
    """The time steps the slider offers: all of them, or every k-th and the last, at most
    `MAX_SLIDER_STEPS` + 1."""
    stride = max(1, -(-steps // MAX_SLIDER_STEPS))
    chosen = list(range(0, steps, stride))
    return chosen if chosen[-1] == steps - 1 else [*chosen, steps - 1]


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
        "steps": [{"label": str(t), "method": "animate", "args": [[str(t)], STILL_FRAME]} for t in slider_steps(steps)],
    }
    buttons = {"type": "buttons", "direction": "left", "x": 0.0, "y": 0.0, "buttons": [*play, pause]}
    return buttons, slider


def _top_view(view: Shown, blocked: np.ndarray, pos: np.ndarray, step_seconds: float):
    """A one-plane map from above: obstacle cells as a heatmap, robots as labelled markers,
    equal axes spanning the whole map (nothing cropped)."""
    import plotly.graph_objects as go

    cell, origin = np.asarray(view.plan.cell_size), np.asarray(view.plan.origin)
    nx, ny, _ = blocked.shape
    colours = palette(len(view.names))
    obstacles = go.Heatmap(
        z=blocked[:, :, 0].T.astype(int),
        x=origin[0] + np.arange(nx) * cell[0],
        y=origin[1] + np.arange(ny) * cell[1],
        colorscale=[[0, "#ffffff"], [1, "#34495e"]],
        showscale=False,
        hoverinfo="skip",
        name="obstacles",
    )
    size = max(5, min(12, 500 // max(nx, ny)))
    robots = _robots_2d(view.names, pos, size, colours)
    buttons, slider = _controls(pos.shape[1], step_seconds)
    fig = go.Figure(data=[obstacles, *robots])
    half = cell / 2
    fig.update_layout(
        title=scene_title(view, top_view=True),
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


def _robots_2d(names: list[str], pos: np.ndarray, size: int, colours: list[str]) -> list:
    """The robots of the top view at step 0: a labelled trace each, or one for them all."""
    import plotly.graph_objects as go

    if len(names) > SEPARATE_TRACES:
        return [
            go.Scatter(
                x=pos[:, 0, 0].tolist(),  # plain numbers, as the page's frames give them
                y=pos[:, 0, 1].tolist(),
                mode="markers",
                hovertext=[plotly_text(name) for name in names],
                hovertemplate="%{hovertext}<extra></extra>",
                marker={"size": size, "color": colours, "line": {"width": 1}},
                name=f"{len(names)} robots",
                meta="all robots",
            )
        ]
    many = len(names) > 40  # labels would cover the map: names on hover only
    return [
        go.Scatter(
            x=[pos[r, 0, 0]],
            y=[pos[r, 0, 1]],
            mode="markers" if many else "markers+text",
            text=[plotly_text(name)],
            textposition="top center",
            hovertemplate=f"{plotly_text(name)}<extra></extra>",
            marker={"size": size, "color": colours[r], "line": {"width": 1}},
            name=plotly_text(name),
        )
        for r, name in enumerate(names)
    ]


def _robots_3d(names: list[str], pos: np.ndarray, colours: list[str]) -> list:
    """The robots of the 3D scene at step 0: a labelled trace each, or one for them all."""
    import plotly.graph_objects as go

    where = "<br>(%{x:.2f}, %{y:.2f}, %{z:.2f}) m<extra></extra>"
    if len(names) > SEPARATE_TRACES:
        return [
            go.Scatter3d(
                x=pos[:, 0, 0].tolist(),
                y=pos[:, 0, 1].tolist(),
                z=pos[:, 0, 2].tolist(),
                mode="markers",
                hovertext=[plotly_text(name) for name in names],
                hovertemplate="%{hovertext}" + where,
                marker={"size": 4, "color": colours},
                name=f"{len(names)} robots",
                meta="all robots",
            )
        ]
    return [
        go.Scatter3d(
            x=[pos[r, 0, 0]],
            y=[pos[r, 0, 1]],
            z=[pos[r, 0, 2]],
            mode="markers+text",
            # Drawn on the WebGL canvas, where an HTML entity would show as such: the raw
            # name, kept out of the (HTML) hover label by the template.
            text=[name],
            hovertemplate=plotly_text(name) + where,
            marker={"size": 7, "color": colours[r]},
            name=plotly_text(name),
        )
        for r, name in enumerate(names)
    ]


def _scene_3d(view: Shown, blocked: np.ndarray, pos: np.ndarray, step_seconds: float):
    import plotly.graph_objects as go

    cell, origin = np.asarray(view.plan.cell_size), np.asarray(view.plan.origin)
    steps = pos.shape[1]
    colours = palette(len(view.names))
    robots = _robots_3d(view.names, pos, colours)
    buttons, slider = _controls(steps, step_seconds)
    extent = origin + (np.array(blocked.shape) - 1) * cell
    fig = go.Figure(data=[_obstacle_trace(blocked, cell, origin), *robots])
    fig.update_layout(
        title=scene_title(view, top_view=False),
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


def robot_counts(arrivals, cells: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per robot: its waits (steps before its arrival, of ``arrivals``, in which it stays
    where it is) and its moves (steps in which it changes cell), counted
    on ``cells`` (`plan_cells`) all at once: the same numbers as `RobotPlan.waits` and,
    without a path, `RobotPlan.length`."""
    stays = (cells[:, 1:] == cells[:, :-1]).all(axis=2)  # (robots, steps - 1)
    before = np.arange(stays.shape[1])[None, :] < np.asarray(arrivals)[:, None]
    return (stays & before).sum(axis=1), (~stays).sum(axis=1)


def _table(view: Shown, seconds: list[float] | None = None) -> str:
    """Every robot's path length, arrival step, waits and steps back; with ``seconds``
    (a refined flight's arrivals) its arrival in the flight too."""
    waits, _ = robot_counts(view.arrivals, view.cells)
    flown = (lambda k: f"<td>{seconds[k]:.2f}</td>") if seconds is not None else (lambda k: "")
    rows = "".join(
        f"<tr><td>{html.escape(name)}</td><td>{view.lengths[k]}</td><td>{view.arrivals[k]}</td>{flown(k)}"
        f"<td>{int(waits[k])}</td><td>{'—' if view.backs[k] is None else view.backs[k]}</td></tr>"
        for k, name in enumerate(view.names)
    )
    in_flight = "<th>arrival (s of the flight)</th>" if seconds is not None else ""
    head = f"<tr><th>robot</th><th>path length</th><th>arrival (step)</th>{in_flight}<th>waits</th><th>backs</th></tr>"
    return f'<table id="arrivals">{head}{rows}</table>'


PLAN_SCRIPT = """{cell_positions}
window.paretoswarm = {{
  positions: cellPositions({cells}, {bits}, {robots}, {steps}, {origin}, {size}), names: {names}, frame: 0,
  drawn: {drawn}
}};
{track_frame}
{plan_frames}
(function () {{
  var scene = document.getElementById("scene");
  trackFrame(scene, window.paretoswarm);
  Plotly.addFrames(scene, planFrames(scene, window.paretoswarm.positions));
}})();"""


def write_viewer(plan, blocked: np.ndarray, out: str | Path) -> Path:
    """Write the self-contained viewer of ``plan`` (a `Plan`, or a `CompactPlan` as
    ``view`` reads it) to ``out`` (.html): the plan's refined flight when it carries one
    (frames every `FLIGHT_FRAME_SECONDS`, from its polynomials), else its steps; the page
    says which (heading, scene title, ``window.paretoswarm.drawn``)."""
    out = check_html_path(out)
    view = shown(plan)
    header = view.plan
    flight = carried_flight(view)
    frames = flight_frames(view, flight)
    flown = None if flight is None else [flight.arrival(flight.names.index(n)) for n in view.names]
    origin, size = [float(v) for v in header.origin], [float(v) for v in header.cell_size]
    if frames is None:
        drawn, cells = "the plan's steps", view.cells
        fig, _ = plan_figure(view, blocked, drawn=drawn)
    else:
        positions, seconds = frames
        drawn = f"the refined flight, a frame every {seconds:.2f} s"
        fig, _ = plan_figure(view, blocked, seconds, positions=positions, drawn=drawn)
        # millimetres from the origin, decoded by the same script as cells
        cells = np.rint((positions - np.asarray(origin)) / FLIGHT_QUANTUM).astype(np.int64)
        size = [FLIGHT_QUANTUM] * 3
    title = f"paretoswarm plan: {Path(header.map).name if header.map else 'plan'}"
    body = (
        f'<h2>{html.escape(title)}</h2><p id="drawn">Drawn: {html.escape(drawn)}.</p>'
        f"{figure_html(fig, 'scene', with_plotlyjs=True)}{_table(view, flown)}"
    )
    script = PLAN_SCRIPT.format(
        cell_positions=CELL_POSITIONS_JS,
        cells=script_json(cells_base64(cells)),
        bits=cells_bits(cells),
        robots=cells.shape[0],
        steps=cells.shape[1],
        origin=script_json(origin),
        size=script_json(size),
        names=script_json(view.names),
        drawn=script_json(drawn),
        track_frame=TRACK_FRAME_JS,
        plan_frames=PLAN_FRAMES_JS,
    )
    atomic_write(out, page(title, body, script))
    return out
