"""Commands that fly a plan: ``simulate``, ``compare``, ``ros2``, ``export``. Each flies
the plan's own fleet (body, margin, limits); ``simulate`` flies with the plan's
localization noise unless told another."""

from __future__ import annotations

from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer

from .app import LocalizationSystem, Quiet, app, complain, metres, pair_text, say, seed_option
from .plan_tools import PlanArgument, load_plan


class SimMethod(StrEnum):
    plan = "plan"
    force = "force"


class SimMode(StrEnum):
    protocol = "protocol"
    trajectory = "trajectory"
    adg = "adg"
    flight = "flight"


@app.command()
def simulate(
    source: Annotated[Path, typer.Argument(metavar="PLAN", help="Plan JSON, or a scenario YAML to plan first.")],
    noise: Annotated[
        float | None,
        typer.Option(callback=metres(), help="Position noise sigma, metres.", show_default="the plan's localization"),
    ] = None,
    localization: Annotated[
        LocalizationSystem | None,
        typer.Option(
            help="Fly with the noise of mocap (0.005 m), lighthouse (0.02 m) or loco (0.10 m).",
            show_default="the plan's",
        ),
    ] = None,
    seed: Annotated[int, seed_option("Random seed of the noise.")] = 1,
    mode: Annotated[
        SimMode | None,
        typer.Option(
            help="Seed's waypoint protocol, trajectory following, the dependency graph (these three fly the "
            "plan's steps), or the plan's refined flight under delays (speed 0.5-1.5x per node, stalls).",
            show_default="flight when the plan carries one, else protocol",
        ),
    ] = None,
    tolerance: Annotated[
        float | None,
        typer.Option(
            callback=metres(above=True),
            help="Metres from a waypoint that count as reached.",
            show_default="the plan's margin, at least 0.05",
        ),
    ] = None,
    method: Annotated[SimMethod, typer.Option(help="Fly a plan, or the decentralized force method.")] = SimMethod.plan,
    render_to: Annotated[Path | None, typer.Option("--render", help="Force method: animate it (.gif/.mp4).")] = None,
    quiet: Quiet = False,
) -> None:
    """Fly a plan (or, with --method force, the decentralized force method) in simulation,
    under the plan's fleet: its body, limits and localization noise.

    Double integrators with limits, PD control on noisy positions; reports completion time,
    minimal separation and every intrusion into the body. Exit code 1 on an intrusion, a
    wall contact or when the fleet does not finish. --method force takes a scenario only."""
    from ..execution.sim import noise_of
    from ..execution.sim import simulate as run_simulation
    from ..formats import load_scenario, plan_world

    if render_to is not None:
        from ..output import check_output_file

        check_output_file(render_to, (".gif", ".mp4"))
    system = localization.value if localization else None
    if method is SimMethod.force:
        if source.suffix.lower() not in (".yaml", ".yml"):
            raise typer.BadParameter("--method force flies a scenario YAML, not a plan")
        sc = load_scenario(source)
        _simulate_force(source, sc, noise_of(sc.fleet, system, noise), seed, render_to)
        return
    if source.suffix.lower() in (".yaml", ".yml"):
        from ..planning import plan as make_plan

        sc = load_scenario(source)
        p, blocked = make_plan(sc), sc.world.blocked
    else:
        p, _ = load_plan(source)
        blocked = plan_world(p, source).blocked if p.map else None
    sigma = noise_of(p.fleet, system, noise)
    mode = _mode_for(p, mode)
    if mode is SimMode.flight:
        _simulate_flight(source, p, sigma, seed, blocked)
        return
    result = run_simulation(p, mode=mode.value, noise=sigma, seed=seed, tolerance=tolerance, blocked=blocked)
    state_text = f"completed in {result.completion_time:.2f} s" if result.completed else "did not complete"
    say(
        f"{source}: {mode.value}, noise {sigma:g} m: {state_text} ({result.advances} waypoint advances); "
        f"{_closest(result.min_separation, result.min_separation_pair, result.min_clearance)}"
    )
    if sigma > p.fleet.margin.noise and p.fleet.margin.given is None:
        say(f"note: noise {sigma:g} m is more than the plan's margin allows for ({p.fleet.margin.describe()})")
    for a, b, t, c in result.intrusions:
        complain(f"intrusion: {a} and {b} at t = {t:.2f} s (clearance {c:.2f})")
    for r, t in result.obstacle_contacts:
        complain(f"wall contact: {r} at t = {t:.2f} s")
    if result.intrusions or result.obstacle_contacts or not result.completed:
        raise typer.Exit(1)


def _closest(distance: float | None, pair, clearance: float) -> str:
    """The closest pair of a simulated flight, or that one robot has none."""
    named = pair_text(pair)
    if named is None:
        return "one robot, no pair"
    metres_apart = f"closest {distance:.3f} m, " if distance is not None else ""
    return f"{metres_apart}clearance of the bodies {clearance:.2f} ({named})"


def _mode_for(p, mode: SimMode | None) -> SimMode:
    """The mode asked, or by default the plan's refined flight when it carries one (else
    the protocol); a step mode asked of a plan that carries a flight says so in one line."""
    carries = p.flight is not None
    if mode is None:
        return SimMode.flight if carries else SimMode.protocol
    if carries and mode is not SimMode.flight:
        say(f"note: --mode {mode.value} flies the plan's steps, not its refined flight (--mode flight, the default)")
    return mode


def _simulate_flight(source: Path, p, sigma: float, seed: int, blocked) -> None:
    """Fly the plan's refined flight under delays with the PD controller (`refine.execute`)."""
    from ..refine import flight_of
    from ..refine.execute import fly

    flight = flight_of(p, str(source))
    if flight is None:
        complain(f"{source}: the plan carries no refined flight (plan it again without --no-smooth)")
        raise typer.Exit(2)
    run = fly(flight, noise=sigma, seed=seed, blocked=blocked, cell_size=p.cell_size, origin=p.origin)
    state_text = f"completed in {run.completion_time:.2f} s" if run.completed else "did not complete"
    say(
        f"{source}: flight under delays, noise {sigma:g} m: {state_text} (planned {flight.duration:.2f} s, "
        f"{run.waits} ticks waiting for the order); {_closest(None, run.min_pair, run.min_clearance)}"
    )
    if run.intrusions:
        complain(f"intrusion: {run.intrusions} pairs came inside their bodies")
    if run.obstacle_contacts:
        complain(f"wall contact: {run.obstacle_contacts} robots")
    if run.intrusions or run.obstacle_contacts or not run.completed:
        raise typer.Exit(1)


def _simulate_force(source: Path, sc, noise: float, seed: int, render_to: Path | None) -> None:
    from ..baselines.force import ForceParams, simulate_force
    from ..viz.render import MAX_FRAMES, render_positions

    result = simulate_force(sc, noise=noise, seed=seed)
    if render_to is not None:
        every = max(1, result.trajectories.shape[1] // MAX_FRAMES + 1)
        frames = result.trajectories[:, ::every, :]
        dt = ForceParams().dt * every
        labels = [f"force method, t = {k * dt:.1f} s" for k in range(frames.shape[1])]
        report = render_positions(frames, labels, sc.world.blocked, sc.world.cell_size, sc.world.origin, render_to)
        say(f"wrote {report.path} ({report.frames} frames)")
    state_text = f"all at their goals in {result.completion_time:.2f} s" if result.success else "did not finish"
    say(
        f"{source}: force method, noise {noise:g} m: {state_text}; closest {result.min_separation:.3f} m, "
        f"clearance of the bodies {result.min_clearance:.2f}, {sum(result.distance.values()):.1f} m flown"
    )
    for a, b, t, c in result.intrusions:
        complain(f"intrusion: {a} and {b} at t = {t:.2f} s (clearance {c:.2f})")
    for r, t in result.obstacle_contacts:
        complain(f"obstacle contact: {r} at t = {t:.2f} s")
    if result.intrusions or result.obstacle_contacts or not result.success:
        raise typer.Exit(1)


#: compare's counts at most: each seed flies every scenario twice (about a second a flight
#: for the seed's scenarios), so a thousand seeds is already hours; a larger count would
#: only look like a hang. A random room is planned first (seconds each).
MAX_COMPARE_SEEDS = 1000
MAX_COMPARE_ROOMS = 100


@app.command(name="compare")
def compare_methods(
    scenarios: Annotated[list[Path] | None, typer.Argument(metavar="SCENARIO...", help="Scenario YAML files.")] = None,
    random_rooms: Annotated[
        int, typer.Option(min=0, max=MAX_COMPARE_ROOMS, help="Also this many random 3D rooms (5 drones each).")
    ] = 0,
    seeds: Annotated[int, typer.Option(min=1, max=MAX_COMPARE_SEEDS, help="Noise seeds per scenario and method.")] = 20,
    noise: Annotated[
        float | None,
        typer.Option(
            callback=metres(), help="Position noise sigma, metres (default: each scenario fleet's localization's)."
        ),
    ] = None,
    output: Annotated[Path, typer.Option("-o", "--output", help="Plot to write.")] = Path("compare.png"),
    csv_file: Annotated[Path | None, typer.Option("--csv", help="Also write the table as CSV.")] = None,
    quiet: Quiet = False,
) -> None:
    """The planner against the force method: success rate, collisions, completion time,
    distance and planning time over the scenarios and seeds; a table and a plot."""
    from rich.table import Table

    from ..output import check_output_file
    from ..sweep.compare import compare, plot_summary, room_instance, scenario_instance, summary, write_csv

    for target in (output, csv_file):
        if target is not None:
            check_output_file(target)
    cases = {path.stem: scenario_instance(path) for path in scenarios or []}
    cases.update({f"room {k}": room_instance(k) for k in range(random_rooms)})
    if not cases:
        raise typer.BadParameter("give scenarios or --random-rooms")
    rows = summary(compare(cases, seeds=seeds, noise=noise))
    sigma = f"noise {noise:g} m" if noise is not None else "each fleet's localization noise"
    table = Table(title=f"plan vs force, {seeds} seeds, {sigma}")
    for key in rows[0]:
        table.add_column(key, justify="right")
    for row in rows:
        table.add_row(*("—" if v is None else str(v) for v in row.values()))
    say(table)
    say(f"wrote {plot_summary(rows, output)}")
    if csv_file is not None:
        say(f"wrote {write_csv(rows, csv_file)}")


@app.command()
def ros2(
    plan_file: PlanArgument,
    tolerance: Annotated[
        float, typer.Option(callback=metres(above=True), help="Metres from a waypoint that count as reached.")
    ] = 0.15,
    frame: Annotated[str, typer.Option(help="frame_id of the published goals.")] = "world",
    adg: Annotated[bool, typer.Option("--adg", help="Run the action dependency graph instead.")] = False,
    quiet: Quiet = False,
) -> None:
    """Run the seed's waypoint protocol (or, with --adg, the dependency graph) as a ROS 2
    node (needs a sourced ROS 2).

    PoseStamped goals on /<name>/goal, poses from /<name>/pose; the fleet advances when
    everyone has reached its waypoint (--adg: each robot as soon as those it depends on
    have passed)."""
    from ..execution.ros2 import run_node as run_ros2_node

    p, _ = load_plan(plan_file)
    run_ros2_node(p, tolerance=tolerance, frame=frame, mode="adg" if adg else "protocol")


class ExportFormat(StrEnum):
    adg = "adg"
    cflib = "cflib"
    crazyswarm2 = "crazyswarm2"
    gazebo = "gazebo"
    lacam = "lacam"
    libmrp = "libmrp"
    rosbag = "rosbag"


@app.command()
def export(
    format: Annotated[
        ExportFormat,
        typer.Argument(metavar="FORMAT", help="adg, cflib, crazyswarm2, gazebo, lacam, libmrp or rosbag."),
    ],
    plan_file: PlanArgument,
    out_dir: Annotated[
        Path | None,
        typer.Option("--out", help="Folder to write into (made when missing).", show_default="PLAN-FORMAT beside it"),
    ] = None,
    height: Annotated[
        float | None,
        typer.Option(callback=metres(above=True), help="cflib/crazyswarm2/rosbag: metres a 2D plan is flown at."),
    ] = None,
    quiet: Quiet = False,
) -> None:
    """Write a plan for other tools: adg (adg.json, the action dependency graph for
    delay-robust execution), cflib (trajectory CSVs and fly_cflib.py for cflib's
    high-level commander), crazyswarm2 (trajectory CSVs, crazyflies.yaml, fly.py),
    gazebo (world.sdf: obstacles as merged boxes, a spawn pose per robot), lacam
    (solution.txt, read by mapf-visualizer), libmrp (schedule.yaml,
    libMultiRobotPlanning's output) or rosbag (rosbag2 of poses and waypoints).

    Files are named after robots only through a sanitizer: a name that is not a plain file
    name gets a safe one, and nothing is ever written outside the folder."""
    from ..export import check_export_target, export_plan

    out_dir = out_dir or Path(f"{plan_file.stem}-{format.value}")
    check_export_target(format.value, out_dir)
    p, _ = load_plan(plan_file)
    report = export_plan(format.value, p, out_dir, height)
    for path in report.paths:
        say(f"wrote {path}")
    for note in report.notes:
        say(note)
