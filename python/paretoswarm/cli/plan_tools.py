"""Commands that read a plan: ``validate``, ``check``, ``render``, ``coordspace``, ``view``.
Each takes the plan's own fleet (collision model, body, margin, limits); none rebuilds it
from defaults or lets a flag contradict it."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ..errors import FormatError
from .app import Quiet, app, complain, live_display, pair_text, plain, say, state

PlanArgument = Annotated[Path, typer.Argument(metavar="PLAN", help="Plan JSON.")]


def load_plan(plan_file: Path, need_map: str | None = None):
    """The plan, and (with ``need_map``, what the map is needed for) its map's world."""
    from ..formats import plan_world
    from ..plan import Plan

    p = Plan.load(plan_file)
    if need_map is None:
        return p, None
    if p.map is None:
        raise FormatError(plan_file, None, f"the plan names no map {need_map}")
    return p, plan_world(p, plan_file)


@app.command()
def validate(plan_file: PlanArgument, quiet: Quiet = False) -> None:
    """Check a plan with the independent validator under its own collision model; exit
    code 1 with the reason if invalid.

    Besides the schedules and conflicts, it checks that the map is the one the plan was
    made on (by its SHA-256, when the plan records it).
    """
    from ..formats.plan_check import validate_file
    from ..plan import InvalidPlanError

    try:
        report = validate_file(plan_file)
    except InvalidPlanError as e:
        invalid(plan_file, [e.problem])
    if report.problems:
        invalid(plan_file, report.problems)
    for note in report.notes:
        say(f"note: {note}")
    interrupted = " (interrupted: the best plan found until then)" if report.interrupted else ""
    say(f"{plan_file}: valid ({report.robots} robots, makespan {report.makespan}){interrupted}")


def invalid(plan_file: Path, problems: list[str]):
    more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
    complain(f"invalid plan {plan_file}: {problems[0]}{more}")
    raise typer.Exit(1)


def _pairs_table(plan_file: Path, p, report, show: int):
    """The ``show`` closest pairs of `check`'s report, as a table."""
    from rich.table import Table

    traj = report.trajectories
    title = f"{plan_file}: {len(p.robots)} robots, step {traj.step:.3f} s, {traj.duration:.2f} s in all"
    table = Table(title=plain(title))
    for column in ("robot", "robot", "clearance", "distance (m)", "at (s)"):
        table.add_column(column, justify="right")
    for c in report.pairs[:show]:
        table.add_row(plain(c.a), plain(c.b), f"{c.clearance:.3f}", f"{c.distance:.3f}", f"{c.time:.2f}")
    return table


@app.command()
def check(
    plan_file: PlanArgument,
    show: Annotated[int, typer.Option(min=0, help="Pairs to list, closest first.")] = 10,
    quiet: Quiet = False,
) -> None:
    """Continuous-time safety of a plan flown with synchronized steps, under its own fleet:
    the closest approach of every pair against the body grown by twice the plan's margin
    (each of two robots may be off by it: what the plan keeps clear); exit code 1 on any
    intrusion."""
    from ..execution.check import check_plan

    p, _ = load_plan(plan_file)
    report = check_plan(p)
    kept = report.kept
    if report.pairs and show:
        say(lambda: _pairs_table(plan_file, p, report, show))  # made only when shown: rich is slow to import
    body = report.body
    envelope = f"{kept.radius_xy:.3g} m x {kept.radius_z:.3g} m (the body {body.radius_xy:g} x {body.radius_z:g} m"
    envelope += f" grown by {p.fleet.margin.describe()})" if p.margin else ")"
    say(
        f"cells of {' x '.join(f'{c:.3g}' for c in p.cell_size)} m are "
        f"{'' if report.cells_safe else 'not '}safe for every {p.collision}-model plan with the envelope {envelope}"
    )
    if report.intrusions:
        c = report.intrusions[0]
        more = f"; {len(report.intrusions) - 1} more pairs intrude" if len(report.intrusions) > 1 else ""
        complain(
            f"{plan_file}: {c.a} and {c.b} come within {c.distance:.3f} m at t = {c.time:.2f} s "
            f"(clearance {c.clearance:.2f} of the envelope {envelope}){more}"
        )
        raise typer.Exit(1)
    # Pairs are measured only within twice the envelope (`safety.pair_clearances`).
    body = report.body_clearance
    least = f"least clearance of the bodies {body:.2f}" if body < 2 else "no pair within twice the bodies"
    say(f"{plan_file}: no pair comes inside the envelope {envelope}; {least}")
    if p.flight is not None:
        _check_flight(plan_file, p)


def _check_flight(plan_file: Path, p) -> None:
    """The refined flight the plan carries, certified again (`paretoswarm.refine.certify`)."""
    from ..formats import plan_world
    from ..refine import certify, flight_of

    flight = flight_of(p, str(plan_file))
    c = certify(p, flight, plan_world(p, plan_file).blocked if p.map else None)
    peaks = ", ".join(f"{x:.3g}/{lim:g}" for x, lim in zip(c.peaks, c.limits, strict=True))
    pair = pair_text(c.pair)
    clearance = f"certified clearance {c.clearance:.3f} (required {c.required:.3f}, {pair})"
    text = f"flight {flight.duration:.2f} s: {clearance if pair else 'one robot, no pair'}"
    text += f", speed/acceleration/jerk peaks {peaks}"
    say(f"{plan_file}: {text}")
    if not c.holds:
        where = f"; wall contact: {c.wall[0]} at {c.wall[1]:.2f} s" if c.wall else ""
        where += f"; off their start or goal: {', '.join(c.misplaced)}" if c.misplaced else ""
        complain(f"{plan_file}: the refined flight is not certified{where}")
        raise typer.Exit(1)


@app.command()
def render(
    plan_file: PlanArgument,
    output: Annotated[Path, typer.Option("-o", "--output", help="Animation to write (.gif or .mp4).")] = Path(
        "plan.gif"
    ),
    frames_per_step: Annotated[int, typer.Option(min=1, max=100, help="Frames per plan step.")] = 4,
    fps: Annotated[int, typer.Option(min=1, max=120, help="Frames per second.")] = 8,
    quiet: Quiet = False,
) -> None:
    """Animate a plan: obstacles (3D cubes, or a top view for 2D maps), robots with trails
    and the time; GIF, or MP4 with the ffmpeg bundled by imageio-ffmpeg."""
    from ..output import check_output_file
    from ..viz.render import check_animation

    check_output_file(output)
    check_animation(output, frames_per_step, fps)  # before the display, so an error is one line
    p, world = load_plan(plan_file, "to draw")
    from ..viz import render_plan

    if not live_display():
        report = render_plan(p, world.blocked, output, frames_per_step, fps)
    else:
        from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

        columns = (SpinnerColumn(), TextColumn("rendering {task.completed}/{task.total} frames"), TimeElapsedColumn())
        with Progress(*columns, console=state.err, transient=True) as display:
            task = display.add_task("render", total=None)
            report = render_plan(
                p,
                world.blocked,
                output,
                frames_per_step,
                fps,
                progress=lambda k, n: display.update(task, completed=k, total=n),
            )
    for note in report.notes:
        say(f"note: {note}")
    say(f"wrote {report.path} ({report.frames} frames, {report.size[0]}x{report.size[1]})")


@app.command()
def coordspace(
    plan_file: PlanArgument,
    pair: Annotated[tuple[str, str] | None, typer.Option(help="Two robots, by name or index.")] = None,
    robots: Annotated[
        tuple[str, str, str] | None, typer.Option(help="Three robots for the 3D view (seed's Figure 9).")
    ] = None,
    output: Annotated[Path, typer.Option("-o", "--output", help="Figure to write (.png, .svg, .pdf).")] = Path(
        "coordspace.png"
    ),
    quiet: Quiet = False,
) -> None:
    """The coordination space of two robots as in the seed's Figures 6-7: collisions
    (blue), convexification (green), critical events (red), the monotone reference and the
    plan's coordination; or, with --robots, of three robots in 3D (Figure 9). A plan of the
    MAPF planner is drawn on its routes (each robot's schedule without its waits)."""
    from ..output import check_output_file

    if (pair is None) == (robots is None):
        raise typer.BadParameter("give --pair A B or --robots A B C")
    check_output_file(output, (".png", ".svg", ".pdf"))
    p, world = load_plan(plan_file, "for the coordination space")
    from ..viz import coordspace_figure, coordspace_figure_3d

    if pair is not None:
        written, notes = coordspace_figure(p, world.grid, pair[0], pair[1], output), []
    else:
        written, notes = coordspace_figure_3d(p, world.grid, list(robots), output)
    for note in notes:
        say(f"note: {note}")
    say(f"wrote {written}")


@app.command()
def view(
    source: Annotated[
        Path,
        typer.Argument(metavar="PLAN_OR_FRONT", help="Plan JSON, or a Pareto front JSON (from paretoswarm pareto)."),
    ],
    output: Annotated[Path, typer.Option("-o", "--output", help="HTML file to write.")] = Path("viewer.html"),
    serve: Annotated[bool, typer.Option("--serve", help="Also serve it on localhost until Ctrl-C.")] = False,
    port: Annotated[int, typer.Option(min=0, max=65535, help="With --serve: the port (0 picks a free one).")] = 0,
    quiet: Quiet = False,
) -> None:
    """An interactive, self-contained HTML viewer (works offline) of a plan or of a Pareto
    front, told apart by the file's format field.

    A plan: the 3D scene (a top view for a one-plane map), play and pause, speed, a
    timeline slider, robots to hide or isolate, a table of arrivals.

    A front (paretoswarm pareto -o front.json): its chart (two robots' arrivals, or makespan
    against sum of arrivals), a table of its points, and the scene of the chosen point's
    plan; clicking a point or a row plays its plan."""
    from ..formats import load_map
    from ..front import Front
    from ..output import check_output_file
    from ..viz.viewer import check_view_file, load_viewable

    check_output_file(output, (".html", ".htm"))
    check_view_file(source)  # before reading: a plan too big for a page is refused at once
    shown = load_viewable(source)
    kind = "front" if isinstance(shown, Front) else "plan"
    shown_map = shown.map if kind == "front" else shown.header.map
    if shown_map is None:
        raise FormatError(source, None, f"the {kind} names no map to show")
    world = load_map(shown_map)
    from ..viz import write_front_viewer, write_viewer

    write = write_front_viewer if kind == "front" else write_viewer
    written = write(shown, world.blocked, output)
    say(f"wrote {written}")
    if serve:
        from ..viz.serve import serve_page

        serve_page(written, port, lambda url: state.out.print(f"serving {url} (Ctrl-C stops)", markup=False))
