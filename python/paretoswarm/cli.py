"""The ``paretoswarm`` command line: a thin layer over `paretoswarm.api`.

Every user error prints one line on stderr and exits 2 (bad input) or 3 (no solution).
"""

from __future__ import annotations

import json
import sys
from contextlib import contextmanager
from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn
from rich.table import Table

from .api import CandidatePaths, candidate_paths
from .api import plan as make_plan
from .compare import compare, plot_summary, random_room, summary, write_csv
from .errors import FormatError, ParetoswarmError
from .examples import example_path
from .export import EXPORTERS
from .export.crazyswarm2 import FIRMWARE_PIECES, too_long
from .force import ForceParams, simulate_force
from .formats import detect_map_format, load_map, save_map
from .formats.thesis_map import has_ring
from .plan import Plan
from .ros2 import run_node as run_ros2_node
from .safety import Envelope, cell_model_is_safe, pair_clearances
from .scenario import load_scenario, scenario_from_movingai, scenario_json_schema
from .sim import simulate as run_simulation
from .trajectory import Limits, time_parametrize
from .validate import validate_plan
from .viz import coordspace_figure, coordspace_figure_3d, plot_candidate_paths, render_plan, write_viewer
from .viz.render import MAX_FRAMES, check_animation, render_positions

app = typer.Typer(
    name="paretoswarm",
    help="Plan collision-free, time-optimal coordinations for robot fleets in 3D grid worlds.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
out = Console(highlight=False, soft_wrap=True)  # one message, one line, whatever the path lengths
err = Console(stderr=True, highlight=False, soft_wrap=True)


class HeuristicName(StrEnum):
    l1 = "l1"
    l2 = "l2"


class SolverName(StrEnum):
    auto = "auto"
    exact = "exact"
    lg = "lg"
    lg2 = "lg2"
    pp = "pp"


class MapFormat(StrEnum):
    thesis = "thesis"
    movingai = "movingai"
    voxel = "3dmap"


def _paths_table(found: CandidatePaths) -> Table:
    table = Table(title=f"candidate paths (k={found.k}, penalty={found.penalty:g}, heuristic={found.heuristic})")
    for column in ("robot", "start", "goal", "paths", "lengths (steps)"):
        table.add_column(column)
    for r in found.scenario.robots:
        lengths = [len(p) - 1 for p in found.paths[r.name]]
        table.add_row(r.name, str(r.start), str(r.goal), str(len(lengths)), " ".join(map(str, lengths)))
    return table


@app.command()
def paths(
    scenario: Annotated[Path, typer.Argument(metavar="SCENARIO", help="scenario YAML file")],
    k: Annotated[int | None, typer.Option("--k", help="distinct paths per robot [scenario, else 4]")] = None,
    penalty: Annotated[float | None, typer.Option(help="reuse penalty p of f = g + h + b(n)·p [2]")] = None,
    heuristic: Annotated[HeuristicName | None, typer.Option(help="A* heuristic [l1]")] = None,
    output: Annotated[Path | None, typer.Option("-o", "--output", help="write the paths as JSON")] = None,
    plot: Annotated[Path | None, typer.Option(help="draw them (the seed's Figure 4) into this image")] = None,
) -> None:
    """Candidate paths for every robot: A* plus alternatives under the reuse penalty."""
    sc = load_scenario(scenario)
    found = candidate_paths(sc, paths=k, penalty=penalty, heuristic=heuristic.value if heuristic else None)
    out.print(_paths_table(found))
    if output is not None:
        found.save(output)
        out.print(f"wrote {output}")
    if plot is not None:
        written, notes = plot_candidate_paths(found, plot)
        for note in notes:
            out.print(f"note: {note}", soft_wrap=True)
        out.print(f"wrote {written}", soft_wrap=True)


def _plan_table(p: Plan) -> Table:
    s = p.solver
    bound = s.get("lower_bound_all_combinations", p.lower_bound)
    proof = "proven minimal" if s.get("proven_optimal") else f"not proven minimal (bound {bound})"
    used = "+".join(s.get("solvers_used", [])) or s.get("solver")
    table = Table(
        title=f"makespan {p.makespan}, {proof} over {s.get('combinations_total', 1):.0f} combinations; "
        f"sum of costs {p.sum_of_costs}; {used} in {s.get('time_s', 0):.3f} s"
    )
    for column in ("robot", "path", "path length", "arrival", "waits", "backs"):
        table.add_column(column, justify="right")
    for r in p.robots:
        table.add_row(r.name, str(r.path_index), str(len(r.path) - 1), str(r.arrival), str(r.waits), str(r.backs))
    return table


@contextmanager
def _planning_display():
    """A spinner with the elapsed time on stderr; yields the progress callback of
    `paretoswarm.plan` that shows the search's phase, combinations and best makespan."""
    columns = (SpinnerColumn(), TextColumn("{task.description}"), TimeElapsedColumn())
    with Progress(*columns, console=err, transient=True) as display:
        task = display.add_task("planning: candidate paths")

        def show(phase: str, evaluated: int, best: int | None, elapsed: float) -> bool:
            best_text = f"best makespan {best}" if best is not None else "no plan yet"
            display.update(task, description=f"planning: {phase}, {evaluated} combinations, {best_text}")
            return False

        yield show


@app.command()
def plan(
    scenario: Annotated[Path | None, typer.Argument(metavar="SCENARIO", help="scenario YAML file")] = None,
    output: Annotated[Path, typer.Option("-o", "--output", help="plan JSON to write")] = Path("plan.json"),
    solver: Annotated[SolverName | None, typer.Option(help="coordination solver [scenario, else auto]")] = None,
    paths_per_robot: Annotated[int | None, typer.Option("--paths", help="candidate paths per robot m [4]")] = None,
    penalty: Annotated[float | None, typer.Option(help="reuse penalty p [2]")] = None,
    strict: Annotated[bool, typer.Option("--strict", help="also forbid following conflicts")] = False,
    time_limit: Annotated[float | None, typer.Option(help="seconds before giving up [60]")] = None,
    map_file: Annotated[Path | None, typer.Option("--map", help="MovingAI map (with --scen)")] = None,
    scen: Annotated[Path | None, typer.Option("--scen", help="MovingAI .scen or .3dscen (with --map)")] = None,
    agents: Annotated[int, typer.Option(help="with --scen: use its first N rows")] = 10,
) -> None:
    """Plan a coordination: candidate paths, best combination, validated plan JSON.

    Exit code 3 (with the reason) when no coordination exists or the time limit is reached.
    """
    if scenario is not None:
        sc = load_scenario(scenario)
    elif map_file is not None and scen is not None:
        sc = scenario_from_movingai(map_file, scen, agents)
    else:
        raise typer.BadParameter("give a SCENARIO, or --map and --scen")
    with _planning_display() as show:
        p = make_plan(
            sc,
            solver=solver.value if solver else None,
            paths=paths_per_robot,
            penalty=penalty,
            strict=strict or None,
            time_limit=time_limit,
            progress=show,
        )
    out.print(_plan_table(p))
    p.save(output)
    out.print(f"wrote {output} (validated)")


@app.command()
def pareto(
    scenario: Annotated[Path, typer.Argument(metavar="SCENARIO", help="scenario YAML file")],
    output: Annotated[Path, typer.Option("-o", "--output", help="front JSON to write")] = Path("front.json"),
    plot: Annotated[Path | None, typer.Option(help="draw the front (PNG) into this image")] = None,
    time_limit: Annotated[float | None, typer.Option(help="seconds for the whole command; then approximate")] = None,
    max_points: Annotated[int, typer.Option(help="stop at this many points (then approximate)")] = 1000,
    over_combinations: Annotated[
        bool, typer.Option("--over-combinations", help="the front over all combinations of candidate paths")
    ] = False,
    paths_per_robot: Annotated[int | None, typer.Option("--paths", help="candidate paths per robot m [4]")] = None,
    no_backing_up: Annotated[bool, typer.Option("--no-backing-up", help="robots never back up")] = False,
    strict: Annotated[bool, typer.Option("--strict", help="also forbid following conflicts")] = False,
) -> None:
    """The Pareto front of arrival vectors: every point a validated plan (paretoswarm.front/1).

    Without --over-combinations each robot keeps to its shortest path."""
    from .pareto import pareto_front, plot_front

    sc = load_scenario(scenario)
    front = pareto_front(
        sc,
        time_limit=time_limit,
        max_points=max_points,
        over_combinations=over_combinations,
        backing_up=not no_backing_up,
        paths=paths_per_robot,
        strict=strict or None,
    )
    status = "exact" if front.exact else f"approximate ({', '.join(front.approximations)})"
    table = Table(title=f"Pareto front: {len(front.points)} points, {status}, {front.stats['time_s']:.3f} s")
    for column in ("point", *front.robots, "makespan", "sum"):
        table.add_column(column, justify="right")
    for p in front.points[:50]:
        table.add_row(str(p.index), *(str(p.arrivals[n]) for n in front.robots), str(p.makespan), str(p.sum_of_costs))
    out.print(table)
    if len(front.points) > 50:
        out.print(f"({len(front.points) - 50} more points in the file)")
    out.print(f"wrote {front.save(output)} ({len(front.points)} validated plans)")
    if plot is not None:
        out.print(f"wrote {plot_front(front, plot)}")
    if "cancelled" in front.approximations:
        err.print("paretoswarm: interrupted (the front so far was written)")
        raise typer.Exit(130)


@app.command()
def validate(plan_file: Annotated[Path, typer.Argument(metavar="PLAN", help="plan JSON")]) -> None:
    """Check a plan with the independent validator; exit code 1 with the reason if invalid."""
    p = Plan.load(plan_file)
    if p.map is None:
        raise FormatError(plan_file, None, "the plan names no map to check it against")
    problems = validate_plan(p, load_map(p.map).blocked)
    if problems:
        err.print(
            f"paretoswarm: invalid plan {plan_file}: {problems[0]}"
            + (f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""),
            markup=False,
            soft_wrap=True,
        )
        raise typer.Exit(1)
    out.print(f"{plan_file}: valid ({len(p.robots)} robots, makespan {p.makespan})")


def _envelope(p: Plan, radius_xy: float | None, radius_z: float | None) -> Envelope:
    """The envelope of the options, else the plan's, else a Crazyflie's."""
    default = Envelope(*p.envelope) if p.envelope else Envelope()
    return Envelope(radius_xy or default.radius_xy, radius_z or default.radius_z)


@app.command()
def check(
    plan_file: Annotated[Path, typer.Argument(metavar="PLAN", help="plan JSON")],
    radius_xy: Annotated[float | None, typer.Option(help="envelope radius in x and y, m [plan's, else 0.15]")] = None,
    radius_z: Annotated[float | None, typer.Option(help="envelope half-height in z, m [plan's, else 0.30]")] = None,
    v_max: Annotated[float, typer.Option(help="speed limit, m/s")] = 1.0,
    a_max: Annotated[float, typer.Option(help="acceleration limit, m/s^2")] = 2.0,
    show: Annotated[int, typer.Option(help="pairs to list, closest first")] = 10,
) -> None:
    """Continuous-time safety of a plan flown with synchronized steps: the closest approach
    of every pair against the collision ellipsoid; exit code 1 on any intrusion."""
    p = Plan.load(plan_file)
    traj = time_parametrize(p, Limits(v_max, a_max))
    envelope = _envelope(p, radius_xy, radius_z)
    pairs = pair_clearances(traj, envelope)
    table = Table(title=f"{plan_file}: {len(p.robots)} robots, step {traj.step:.3f} s, {traj.duration:.2f} s in all")
    for column in ("robot", "robot", "clearance", "distance (m)", "at (s)"):
        table.add_column(column, justify="right")
    for c in pairs[:show]:
        table.add_row(c.a, c.b, f"{c.clearance:.3f}", f"{c.distance:.3f}", f"{c.time:.2f}")
    out.print(table)
    model_safe = cell_model_is_safe(p.cell_size, envelope, strict=p.collision == "strict")
    out.print(
        f"cells of {' x '.join(f'{c:.3g}' for c in p.cell_size)} m are "
        f"{'' if model_safe else 'not '}safe for every {p.collision}-model plan with this envelope",
        soft_wrap=True,
    )
    bad = [c for c in pairs if c.intrudes]
    if bad:
        c = bad[0]
        err.print(
            f"paretoswarm: {plan_file}: {c.a} and {c.b} come within {c.distance:.3f} m at t = {c.time:.2f} s "
            f"(clearance {c.clearance:.2f} of the envelope {envelope.radius_xy} m x {envelope.radius_z} m)"
            + (f"; {len(bad) - 1} more pairs intrude" if len(bad) > 1 else ""),
            markup=False,
            soft_wrap=True,
        )
        raise typer.Exit(1)
    out.print(f"{plan_file}: no pair comes inside the envelope", soft_wrap=True)


@app.command()
def render(
    plan_file: Annotated[Path, typer.Argument(metavar="PLAN", help="plan JSON")],
    output: Annotated[Path, typer.Option("-o", "--output", help="animation to write (.gif or .mp4)")] = Path(
        "plan.gif"
    ),
    frames_per_step: Annotated[int, typer.Option(help="frames per plan step")] = 4,
    fps: Annotated[int, typer.Option(help="frames per second")] = 8,
) -> None:
    """Animate a plan: obstacles (3D cubes, or a top view for 2D maps), robots with trails
    and the time; GIF, or MP4 with the ffmpeg bundled by imageio-ffmpeg."""
    p = Plan.load(plan_file)
    if p.map is None:
        raise FormatError(plan_file, None, "the plan names no map to draw")
    blocked = load_map(p.map).blocked
    check_animation(output, frames_per_step, fps)  # before the display, so an error is one line
    columns = (SpinnerColumn(), TextColumn("rendering {task.completed}/{task.total} frames"), TimeElapsedColumn())
    with Progress(*columns, console=err, transient=True) as display:
        task = display.add_task("render", total=None)
        report = render_plan(
            p, blocked, output, frames_per_step, fps, progress=lambda k, n: display.update(task, completed=k, total=n)
        )
    for note in report.notes:
        out.print(f"note: {note}", soft_wrap=True)
    out.print(f"wrote {report.path} ({report.frames} frames, {report.size[0]}x{report.size[1]})", soft_wrap=True)


@app.command()
def coordspace(
    plan_file: Annotated[Path, typer.Argument(metavar="PLAN", help="plan JSON")],
    pair: Annotated[tuple[str, str] | None, typer.Option(help="two robots, by name or index")] = None,
    robots: Annotated[
        tuple[str, str, str] | None, typer.Option(help="three robots for the 3D view (seed's Figure 9)")
    ] = None,
    output: Annotated[Path, typer.Option("-o", "--output", help="figure to write (.png, .svg, .pdf)")] = Path(
        "coordspace.png"
    ),
) -> None:
    """The coordination space of two robots as in the seed's Figures 6-7: collisions
    (blue), convexification (green), critical events (red), the monotone reference and the
    plan's coordination; or, with --robots, of three robots in 3D (Figure 9)."""
    p = Plan.load(plan_file)
    if p.map is None:
        raise FormatError(plan_file, None, "the plan names no map")
    if (pair is None) == (robots is None):
        raise typer.BadParameter("give --pair A B or --robots A B C")
    grid = load_map(p.map).grid
    if pair is not None:
        written, notes = coordspace_figure(p, grid, pair[0], pair[1], output), []
    else:
        written, notes = coordspace_figure_3d(p, grid, list(robots), output)
    for note in notes:
        out.print(f"note: {note}", soft_wrap=True)
    out.print(f"wrote {written}", soft_wrap=True)


@app.command()
def view(
    plan_file: Annotated[Path, typer.Argument(metavar="PLAN", help="plan JSON")],
    output: Annotated[Path, typer.Option("-o", "--output", help="HTML file to write")] = Path("viewer.html"),
    serve: Annotated[bool, typer.Option("--serve", help="also serve it on localhost until Ctrl-C")] = False,
    port: Annotated[int, typer.Option(help="with --serve: the port (0 picks a free one)")] = 0,
) -> None:
    """An interactive, self-contained HTML viewer (works offline): the 3D scene, play and
    pause, speed, a timeline slider, robots to hide or isolate, a table of arrivals."""
    p = Plan.load(plan_file)
    if p.map is None:
        raise FormatError(plan_file, None, "the plan names no map")
    written = write_viewer(p, load_map(p.map).blocked, output)
    out.print(f"wrote {written}", soft_wrap=True)
    if serve:
        import functools
        import http.server

        handler = functools.partial(http.server.SimpleHTTPRequestHandler, directory=str(written.parent.resolve()))
        with http.server.ThreadingHTTPServer(("127.0.0.1", port), handler) as server:
            out.print(f"serving http://127.0.0.1:{server.server_address[1]}/{written.name} (Ctrl-C stops)")
            server.serve_forever()


class SimMethod(StrEnum):
    plan = "plan"
    force = "force"


class SimMode(StrEnum):
    protocol = "protocol"
    trajectory = "trajectory"


@app.command()
def simulate(
    source: Annotated[Path, typer.Argument(metavar="PLAN", help="plan JSON, or a scenario YAML to plan first")],
    noise: Annotated[float, typer.Option(help="position noise sigma, metres (Loco: 0.10)")] = 0.10,
    seed: Annotated[int, typer.Option(help="random seed of the noise")] = 1,
    mode: Annotated[SimMode, typer.Option(help="seed's waypoint protocol, or trajectory following")] = SimMode.protocol,
    tolerance: Annotated[float, typer.Option(help="protocol: metres from a waypoint that count as reached")] = 0.15,
    radius_xy: Annotated[float | None, typer.Option(help="envelope radius in x and y, m [plan's, else 0.15]")] = None,
    radius_z: Annotated[float | None, typer.Option(help="envelope half-height in z, m [plan's, else 0.30]")] = None,
    method: Annotated[SimMethod, typer.Option(help="fly a plan, or the decentralized force method")] = SimMethod.plan,
    render_to: Annotated[Path | None, typer.Option("--render", help="force method: animate it (.gif/.mp4)")] = None,
) -> None:
    """Fly a plan (or, with --method force, the decentralized force method) in simulation.

    Double integrators with limits, noisy positions; reports completion time, minimal
    separation and every intrusion. Exit code 1 on an intrusion or when the fleet does not
    finish. --method force takes a scenario only."""
    if method is SimMethod.force:
        if source.suffix.lower() not in (".yaml", ".yml"):
            raise typer.BadParameter("--method force flies a scenario YAML, not a plan")
        _simulate_force(source, noise, seed, radius_xy, radius_z, render_to)
        return
    if source.suffix.lower() in (".yaml", ".yml"):
        p = make_plan(load_scenario(source))
    else:
        p = Plan.load(source)
    result = run_simulation(
        p, mode=mode.value, noise=noise, seed=seed, tolerance=tolerance, envelope=_envelope(p, radius_xy, radius_z)
    )
    state = f"completed in {result.completion_time:.2f} s" if result.completed else "did not complete"
    out.print(
        f"{source}: {mode.value}, noise {noise} m: {state} ({result.advances} waypoint advances); "
        f"closest {result.min_separation:.3f} m ({' and '.join(result.min_separation_pair)}), "
        f"envelope clearance {result.min_clearance:.2f}",
        soft_wrap=True,
    )
    for a, b, t, c in result.intrusions:
        err.print(f"paretoswarm: intrusion: {a} and {b} at t = {t:.2f} s (clearance {c:.2f})", markup=False)
    if result.intrusions or not result.completed:
        raise typer.Exit(1)


def _simulate_force(source: Path, noise: float, seed: int, radius_xy, radius_z, render_to: Path | None) -> None:
    sc = load_scenario(source)
    envelope = Envelope(radius_xy or sc.collision.radius_xy, radius_z or sc.collision.radius_z)
    result = simulate_force(sc, noise=noise, seed=seed, envelope=envelope)
    if render_to is not None:
        every = max(1, result.trajectories.shape[1] // MAX_FRAMES + 1)
        frames = result.trajectories[:, ::every, :]
        dt = ForceParams().dt * every
        labels = [f"force method, t = {k * dt:.1f} s" for k in range(frames.shape[1])]
        report = render_positions(frames, labels, sc.world.blocked, sc.world.cell_size, sc.world.origin, render_to)
        out.print(f"wrote {report.path} ({report.frames} frames)", soft_wrap=True)
    state = f"all at their goals in {result.completion_time:.2f} s" if result.success else "did not finish"
    out.print(
        f"{source}: force method, noise {noise} m: {state}; closest {result.min_separation:.3f} m, "
        f"envelope clearance {result.min_clearance:.2f}, {sum(result.distance.values()):.1f} m flown",
        soft_wrap=True,
    )
    for a, b, t, c in result.intrusions:
        err.print(f"paretoswarm: intrusion: {a} and {b} at t = {t:.2f} s (clearance {c:.2f})", markup=False)
    for r, t in result.obstacle_contacts:
        err.print(f"paretoswarm: obstacle contact: {r} at t = {t:.2f} s", markup=False)
    if result.intrusions or result.obstacle_contacts or not result.success:
        raise typer.Exit(1)


@app.command(name="compare")
def compare_methods(
    scenarios: Annotated[list[Path] | None, typer.Argument(metavar="SCENARIO...", help="scenario YAML files")] = None,
    random_rooms: Annotated[int, typer.Option(help="also this many random 3D rooms (5 drones each)")] = 0,
    seeds: Annotated[int, typer.Option(help="noise seeds per scenario and method")] = 20,
    noise: Annotated[float, typer.Option(help="position noise sigma, metres")] = 0.10,
    output: Annotated[Path, typer.Option("-o", "--output", help="plot to write")] = Path("compare.png"),
    csv_file: Annotated[Path | None, typer.Option("--csv", help="also write the table as CSV")] = None,
) -> None:
    """The planner against the force method: success rate, collisions, completion time,
    distance and planning time over the scenarios and seeds; a table and a plot."""
    cases = {path.stem: load_scenario(path) for path in scenarios or []}
    cases.update({f"room {k}": random_room(k) for k in range(random_rooms)})
    if not cases:
        raise typer.BadParameter("give scenarios or --random-rooms")
    rows = summary(compare(cases, seeds=seeds, noise=noise))
    table = Table(title=f"plan vs force, {seeds} seeds, noise {noise} m")
    for key in rows[0]:
        table.add_column(key, justify="right")
    for row in rows:
        table.add_row(*("—" if v is None else str(v) for v in row.values()))
    out.print(table)
    out.print(f"wrote {plot_summary(rows, output)}", soft_wrap=True)
    if csv_file is not None:
        out.print(f"wrote {write_csv(rows, csv_file)}", soft_wrap=True)


@app.command()
def ros2(
    plan_file: Annotated[Path, typer.Argument(metavar="PLAN", help="plan JSON")],
    tolerance: Annotated[float, typer.Option(help="metres from a waypoint that count as reached")] = 0.15,
    frame: Annotated[str, typer.Option(help="frame_id of the published goals")] = "world",
) -> None:
    """Run the seed's waypoint protocol as a ROS 2 node (needs a sourced ROS 2).

    PoseStamped goals on /<name>/goal, poses from /<name>/pose; the fleet advances when
    everyone has reached its waypoint."""
    run_ros2_node(Plan.load(plan_file), tolerance=tolerance, frame=frame)


class ExportFormat(StrEnum):
    cflib = "cflib"
    crazyswarm2 = "crazyswarm2"
    gazebo = "gazebo"
    lacam = "lacam"
    libmrp = "libmrp"
    rosbag = "rosbag"


@app.command()
def export(
    format: Annotated[
        ExportFormat, typer.Argument(metavar="FORMAT", help="cflib, crazyswarm2, gazebo, lacam, libmrp or rosbag")
    ],
    plan_file: Annotated[Path, typer.Argument(metavar="PLAN", help="plan JSON")],
    out_dir: Annotated[Path, typer.Option("--out", help="directory to write into")] = Path("."),
) -> None:
    """Write a plan for other tools: cflib (trajectory CSVs and fly_cflib.py for cflib's
    high-level commander), crazyswarm2 (trajectory CSVs, crazyflies.yaml, fly.py),
    gazebo (world.sdf: obstacles as merged boxes, a spawn pose per robot), lacam
    (solution.txt, read by mapf-visualizer), libmrp (schedule.yaml,
    libMultiRobotPlanning's output) or rosbag (rosbag2 of poses and waypoints)."""
    p = Plan.load(plan_file)
    out_dir.mkdir(parents=True, exist_ok=True)
    for path in EXPORTERS[format.value](p, out_dir):
        out.print(f"wrote {path}", soft_wrap=True)
    if format in (ExportFormat.crazyswarm2, ExportFormat.cflib):
        long = too_long(p)
        if long:
            err.print(
                f"paretoswarm: warning: {', '.join(long)} need more than {FIRMWARE_PIECES} trajectory pieces, "
                "more than a Crazyflie's trajectory memory holds: fly the plan in parts",
                markup=False,
                soft_wrap=True,
            )


@app.command()
def info(
    map_file: Annotated[Path, typer.Argument(metavar="MAP", help="a .map (seed or MovingAI) or .3dmap")],
) -> None:
    """Dimensions, free cells and connected components of a map."""
    world = load_map(map_file)
    _, sizes = world.components
    nx, ny, nz = world.dims
    rows = [
        ("format", world.format),
        ("dims (x, y, z)", f"{nx} x {ny} x {nz}"),
        ("cells", f"{nx * ny * nz}"),
        ("free cells", f"{world.free_count}"),
        ("components", f"{len(sizes)}" + (f" (largest {max(sizes)} cells)" if sizes else "")),
        ("cell size (m)", " x ".join(f"{c:.4g}" for c in world.cell_size)),
        ("centre of cell (0,0,0) (m)", ", ".join(f"{c:.4g}" for c in world.origin)),
    ]
    table = Table(title=str(map_file), show_header=False)
    for key, value in rows:
        table.add_row(key, value)
    out.print(table)


@app.command()
def convert(
    source: Annotated[Path, typer.Argument(metavar="IN", help="map to read")],
    target: Annotated[Path, typer.Argument(metavar="OUT", help="map to write")],
    to: Annotated[MapFormat | None, typer.Option(help="output format [by OUT's suffix; .map: the other one]")] = None,
) -> None:
    """Convert maps: seed .map <-> MovingAI 2D .map (one plane), .3dmap -> seed .map.

    Writing a seed .map adds the boundary ring when the map lacks it (cells then shift by
    +1 in x and y); a seed map written as MovingAI keeps its ring, so cells stay the same.
    """
    kind = detect_map_format(source)
    world = load_map(source)
    if to is not None:
        fmt = to.value
    elif target.suffix.lower() == ".3dmap":
        fmt = "3dmap"
    else:
        fmt = "movingai" if kind == "thesis" else "thesis"
    shifted = fmt == "thesis" and not has_ring(world.blocked)
    save_map(world, target, fmt)
    note = " (boundary ring added: cells shift by +1 in x and y)" if shifted else ""
    out.print(f"wrote {target} as {fmt} from {kind} {source}{note}")


@app.command()
def schema() -> None:
    """Print the JSON schema of the scenario YAML format."""
    out.print_json(json.dumps(scenario_json_schema()))


@app.command()
def demo() -> None:
    """Run the built-in example: the seed's doughnut, four drones through one hole.

    Prints the candidate paths and the plan, and writes ./paretoswarm-demo/plan.json, an
    animation (plan.gif) and an offline viewer (viewer.html)."""
    scenario_file = example_path("doughnut.yaml")
    sc = load_scenario(scenario_file)
    out.print(f"scenario {scenario_file} on map {sc.world.source} ({' x '.join(map(str, sc.world.dims))} cells)")
    out.print(_paths_table(candidate_paths(sc)))
    p = make_plan(sc)
    out.print(_plan_table(p))
    folder = Path("paretoswarm-demo")
    folder.mkdir(exist_ok=True)
    p.save(folder / "plan.json")
    out.print(f"wrote {folder / 'plan.json'} (validated)")
    report = render_plan(p, sc.world.blocked, folder / "plan.gif")
    out.print(f"wrote {report.path} ({report.frames} frames)")
    out.print(f"wrote {write_viewer(p, sc.world.blocked, folder / 'viewer.html')} (open it in a browser)")


def main(argv: list[str] | None = None) -> None:
    """Entry point: run the app; every user error becomes one line on stderr and an exit
    code (2 bad input or usage, 3 no solution)."""
    args = sys.argv[1:] if argv is None else list(argv)
    try:
        code = app(args=args or ["--help"], prog_name="paretoswarm", standalone_mode=False)
    except typer.TyperException as e:  # usage errors: unknown option, bad value, ...
        err.print(f"paretoswarm: error: {e.format_message()} (see --help)", soft_wrap=True, markup=False)
        sys.exit(e.exit_code)
    except ParetoswarmError as e:
        err.print(f"paretoswarm: error: {e}", soft_wrap=True, markup=False)
        sys.exit(e.exit_code)
    except (KeyboardInterrupt, typer.Abort):
        err.print("paretoswarm: interrupted")
        sys.exit(130)
    sys.exit(code if isinstance(code, int) else 0)


if __name__ == "__main__":
    main()
