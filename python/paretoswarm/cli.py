"""The ``paretoswarm`` command line: a thin layer over `paretoswarm.api`.

Every user error prints one line on stderr and exits 2 (bad input, or an output location
that cannot be written) or 3 (no solution); ``validate`` exits 1 for an invalid plan, and
an interrupted ``plan`` exits 130 after saving its best plan so far.

Start-up is kept short: this module imports only typer and the standard library; each
command imports what it needs (numpy, pydantic, matplotlib, plotly, the core) when it runs.
"""

from __future__ import annotations

import dataclasses
import signal
import sys
import threading
from contextlib import contextmanager
from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from . import _core
from .errors import FormatError, InvalidInputError, ParetoswarmError

if TYPE_CHECKING:
    from .api import CandidatePaths
    from .plan import Plan

app = typer.Typer(
    name="paretoswarm",
    help="Plan collision-free, time-optimal coordinations for robot fleets in 3D grid worlds.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    # Plain help (click's formatter): rich's help renderer imports markdown-it and takes
    # half a second before anything is printed.
    rich_markup_mode=None,
    # Click wraps help at 80 columns by default, even on a wide terminal.
    context_settings={"max_content_width": 120},
)

#: Rows of a robot table printed on the terminal; the plan file has them all.
TABLE_ROWS = 20


class _State:
    quiet = False
    _out = None
    _err = None

    @property
    def out(self):
        """The console for results (stdout); created on first use, since rich is slow to import."""
        if self._out is None:
            self._out = _console(sys.stdout, stderr=False)
        return self._out

    @property
    def err(self):
        if self._err is None:
            self._err = _console(sys.stderr, stderr=True)
        return self._err


def _console(stream, stderr: bool):
    from rich.console import Console

    # One message, one line, whatever the path lengths; a table piped to a file or another
    # program is not cut at 80 columns (rich's default width without a terminal).
    width = None if stream.isatty() else 10_000
    return Console(stderr=stderr, highlight=False, soft_wrap=True, width=width)


state = _State()


def say(*items, **kwargs) -> None:
    """Print a result line or table unless --quiet. An item may be a function that makes
    it (a table), so that --quiet does not even import rich."""
    if not state.quiet:
        state.out.print(*(item() if callable(item) else item for item in items), **kwargs)


def warn(message: str) -> None:
    """A warning on stderr (shown even with --quiet)."""
    state.err.print(f"paretoswarm: warning: {message}", markup=False, soft_wrap=True)


def _version(value: bool) -> None:
    if value:
        from . import _core

        print(f"paretoswarm {_core.__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version and exit.")
    ] = False,
    quiet: Annotated[
        bool, typer.Option("--quiet", "-q", help="Print only errors and warnings (no tables, progress or notes).")
    ] = False,
) -> None:
    """Plan collision-free, time-optimal coordinations for robot fleets in 3D grid worlds."""
    state.quiet = quiet


def _finite(low: float | None = None, high: float | None = None, above: bool = False):
    """A typer callback accepting a finite number within the bounds (None passes)."""

    def check(value):
        if value is None:
            return value
        import math

        bad = not math.isfinite(value) or (low is not None and (value <= low if above else value < low))
        bad = bad or (high is not None and value > high)
        if bad:
            lower = "" if low is None else (f"above {low:g}" if above else f"at least {low:g}")
            upper = "" if high is None else f"at most {high:g}"
            raise typer.BadParameter(
                f"must be a finite number {' and '.join(x for x in (lower, upper) if x)}, got {value}"
            )
        return value

    return check


def _time_limit(value):
    if value is None:
        return value
    from .limits import check_time_limit

    try:
        return check_time_limit(value, "the time limit")
    except InvalidInputError as e:
        raise typer.BadParameter(str(e)) from None


def _count(n) -> str:
    """A count for people: exact up to a million, then like 1.2e31."""
    n = float(n)
    return f"{n:.0f}" if n < 1e6 else f"{n:.2g}".replace("e+", "e")


class HeuristicName(StrEnum):
    l1 = "l1"
    l2 = "l2"


#: The planner names the core lists, as a choice of the command line.
SolverName = StrEnum("SolverName", {name: name for name, _family, _summary in _core.planners()})


class CollisionName(StrEnum):
    cell = "cell"
    strict = "strict"
    envelope = "envelope"


class ObjectiveName(StrEnum):
    makespan = "makespan"
    sum = "sum"
    lexicographic = "lexicographic"


class MapFormat(StrEnum):
    thesis = "thesis"
    movingai = "movingai"
    voxel = "3dmap"


def _robot_rows(table, rows: list, total: int) -> None:
    for row in rows[:TABLE_ROWS]:
        table.add_row(*row)
    if total > TABLE_ROWS:
        table.caption = f"{TABLE_ROWS} of {total} robots shown; the file has them all"


def _paths_table(found: CandidatePaths):
    from rich.table import Table

    table = Table(title=f"candidate paths (k={found.k}, penalty={found.penalty:g}, heuristic={found.heuristic})")
    for column in ("robot", "start", "goal", "paths", "lengths (steps)"):
        table.add_column(column)
    rows = []
    for r in found.scenario.robots:
        lengths = [len(p) - 1 for p in found.paths[r.name]]
        rows.append((r.name, str(r.start), str(r.goal), str(len(lengths)), " ".join(map(str, lengths))))
    _robot_rows(table, rows, len(rows))
    return table


@app.command()
def paths(
    scenario: Annotated[Path, typer.Argument(metavar="SCENARIO", help="Scenario YAML file.")],
    k: Annotated[
        int | None,
        typer.Option("--k", min=1, max=64, help="Distinct paths per robot.", show_default="scenario's, else 4"),
    ] = None,
    penalty: Annotated[
        float | None,
        typer.Option(
            callback=_finite(0), help="Reuse penalty p of f = g + h + b(n)·p.", show_default="scenario's, else 2"
        ),
    ] = None,
    heuristic: Annotated[
        HeuristicName | None, typer.Option(help="A* heuristic.", show_default="scenario's, else l1")
    ] = None,
    output: Annotated[Path | None, typer.Option("-o", "--output", help="Write the paths as JSON.")] = None,
    plot: Annotated[Path | None, typer.Option(help="Draw them (the seed's Figure 4) into this image.")] = None,
) -> None:
    """Candidate paths for every robot: A* plus alternatives under the reuse penalty."""
    from .api import candidate_paths
    from .output import check_output_file
    from .scenario import load_scenario

    for target in (output, plot):
        if target is not None:
            check_output_file(target)
    sc = load_scenario(scenario)
    found = candidate_paths(sc, paths=k, penalty=penalty, heuristic=heuristic.value if heuristic else None)
    say(lambda: _paths_table(found))
    if output is not None:
        found.save(output)
        say(f"wrote {output}")
    if plot is not None:
        from .viz import plot_candidate_paths

        written, notes = plot_candidate_paths(found, plot)
        for note in notes:
            say(f"note: {note}")
        say(f"wrote {written}")


def _plan_table(p: Plan):
    from rich.table import Table

    s = p.solver
    bound = s.get("lower_bound_all_combinations", p.lower_bound)
    proof = "proven minimal" if s.get("proven_optimal") else f"not proven minimal (bound {bound})"
    asked = p.planner.get("asked") or s.get("name")
    ran = p.planner.get("ran") or "+".join(s.get("solvers_used", [])) or s.get("solver")
    which = f"asked {asked}, ran {ran}" if asked and asked != ran else f"ran {ran}"
    bounds = ""
    if p.lower_bound_sum is not None:
        bounds = f" (on any paths at least: makespan {p.lower_bound_makespan}, sum {p.lower_bound_sum})"
    state_text = "; INTERRUPTED: best plan so far" if p.interrupted else ""
    table = Table(
        title=f"makespan {p.makespan}, {proof} over {_count(s.get('combinations_total', 1))} combinations; "
        f"sum of costs {p.sum_of_costs}{bounds}; {which} in {s.get('time_s', 0):.3f} s{state_text}"
    )
    for column in ("robot", "path", "path length", "arrival", "waits", "backs"):
        table.add_column(column, justify="right")
    rows = [
        (
            r.name,
            "—" if r.path_index is None else str(r.path_index),
            str(r.length),
            str(r.arrival),
            str(r.waits),
            "—" if r.backs is None else str(r.backs),
        )
        for r in p.robots
    ]
    _robot_rows(table, rows, len(rows))
    return table


class _Interrupt:
    """The first Ctrl-C during planning asks the search to stop (the progress callback
    returns True, and the core then returns its best plan so far); a second one quits."""

    def __init__(self) -> None:
        self.requested = False

    @contextmanager
    def catching(self):
        if threading.current_thread() is not threading.main_thread():
            yield self
            return

        def handler(signum, frame):
            if self.requested:
                raise KeyboardInterrupt
            self.requested = True

        previous = signal.signal(signal.SIGINT, handler)
        try:
            yield self
        finally:
            signal.signal(signal.SIGINT, previous)


@contextmanager
def _planning_display(stop: _Interrupt):
    """A spinner with the elapsed time on stderr (none with --quiet); yields the progress
    callback of `paretoswarm.plan`, which shows the search's phase, combinations and best
    makespan, and returns True (stop) once the user pressed Ctrl-C."""
    if state.quiet:
        yield lambda *args: stop.requested
        return
    from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

    columns = (SpinnerColumn(), TextColumn("{task.description}"), TimeElapsedColumn())
    with Progress(*columns, console=state.err, transient=True) as display:
        task = display.add_task("planning: candidate paths")

        def show(phase: str, evaluated: int, best: int | None, elapsed: float) -> bool:
            best_text = f"best makespan {best}" if best is not None else "no plan yet"
            stopping = "; stopping (Ctrl-C)" if stop.requested else ""
            display.update(
                task, description=f"planning: {phase}, {_count(evaluated)} combinations, {best_text}{stopping}"
            )
            return stop.requested

        yield show


@app.command()
def plan(
    scenario: Annotated[Path | None, typer.Argument(metavar="SCENARIO", help="Scenario YAML file.")] = None,
    output: Annotated[Path, typer.Option("-o", "--output", help="Plan JSON to write.")] = Path("plan.json"),
    solver: Annotated[
        SolverName | None,
        typer.Option(help="Planner: auto, a fixed-path solver, or mapf.", show_default="scenario's, else auto"),
    ] = None,
    paths_per_robot: Annotated[
        int | None,
        typer.Option("--paths", min=1, max=64, help="Candidate paths per robot m.", show_default="scenario's, else 4"),
    ] = None,
    penalty: Annotated[
        float | None, typer.Option(callback=_finite(0), help="Reuse penalty p.", show_default="scenario's, else 2")
    ] = None,
    strict: Annotated[bool, typer.Option("--strict", help="Also forbid following conflicts.")] = False,
    time_limit: Annotated[
        float | None,
        typer.Option(
            callback=_time_limit,
            help="Seconds for the search (a finite number above 0); then the best plan so far.",
            show_default="scenario's, else 60",
        ),
    ] = None,
    map_file: Annotated[Path | None, typer.Option("--map", help="MovingAI map (with --scen).")] = None,
    scen: Annotated[Path | None, typer.Option("--scen", help="MovingAI .scen or .3dscen (with --map).")] = None,
    agents: Annotated[
        int | None, typer.Option(min=1, help="With --scen: plan for its first N rows (required with --scen).")
    ] = None,
    collision: Annotated[
        CollisionName | None,
        typer.Option(help="Collision model (envelope: the scenario's radii).", show_default="scenario's, else cell"),
    ] = None,
    cell_size: Annotated[
        float | None,
        typer.Option(
            callback=_finite(0, above=True), help="Metres between cell centres, all axes.", show_default="map's"
        ),
    ] = None,
    objective: Annotated[
        ObjectiveName,
        typer.Option(
            help="Makespan, sum of arrivals, or lexicographic in robot order: the Pareto point of a fixed-path "
            "plan, what the MAPF planner's improvement minimises."
        ),
    ] = ObjectiveName.makespan,
    priority: Annotated[
        str | None,
        typer.Option(help="Robots by importance, e.g. r3,r1: the Pareto point best for r3, then for r1."),
    ] = None,
    weights: Annotated[
        str | None,
        typer.Option(help="Weights of arrival times, e.g. r1=2,r2=1: the Pareto point of least weighted sum."),
    ] = None,
    seed: Annotated[int, typer.Option(min=0, help="Seed of the MAPF planner: same input and seed, same plan.")] = 0,
) -> None:
    """Plan paths and timing: a validated plan JSON.

    --solver auto (the default) uses the seed's fixed-path coordination for up to 16 robots
    and the MAPF planner (LaCAM* with PIBT) beyond, or where the fixed paths admit no
    coordination in half the time limit; the plan says which ran and why. The time limit
    holds for the whole command.

    Exit code 3 (with the reason) when no plan exists or the time limit is reached before a
    plan is found. Ctrl-C stops the search and saves the best plan so far, marked
    interrupted (exit code 130); a second Ctrl-C quits at once.
    """
    import time

    from .output import check_output_file

    started = time.perf_counter()  # the time limit counts from here: reading the input is part of it
    check_output_file(output)  # before planning: a bad location must not cost the search
    sc = _with_overrides(_plan_input(scenario, map_file, scen, agents), collision, cell_size)
    from .api import plan as make_plan
    from .errors import NoSolutionError

    stop = _Interrupt()
    with stop.catching(), _planning_display(stop) as show:
        try:
            p = make_plan(
                sc,
                solver=solver.value if solver else None,
                paths=paths_per_robot,
                penalty=penalty,
                strict=strict or None,
                time_limit=time_limit,
                progress=show,
                objective=objective.value,
                seed=seed,
                started=started,
                priority=_names(priority),
                weights=_weights(weights),
            )
        except NoSolutionError as e:
            if stop.requested:
                raise Interrupted(f"interrupted before any plan was found ({e})") from None
            raise
    if not p.planner:  # what was asked and what ran, in the plan file too
        ran = "+".join(p.solver.get("solvers_used", [])) or p.solver.get("solver")
        p = dataclasses.replace(p, planner={"asked": solver.value if solver else sc.planner.solver, "ran": ran})
    if stop.requested:
        p = dataclasses.replace(p, interrupted=True)
    say(lambda: _plan_table(p))
    p.save(output)
    say(f"wrote {output} (validated{', interrupted: the best plan found until then' if p.interrupted else ''})")
    if p.interrupted:
        raise typer.Exit(130)


class Interrupted(ParetoswarmError):
    """The user interrupted a command before it had a result."""

    exit_code = 130


def _plan_input(scenario: Path | None, map_file: Path | None, scen: Path | None, agents: int | None):
    from .scenario import load_scenario, scenario_from_movingai

    if scenario is not None:
        if map_file is not None or scen is not None or agents is not None:
            raise typer.BadParameter("--map, --scen and --agents go without a SCENARIO; give one or the other")
        return load_scenario(scenario)
    if map_file is None or scen is None:
        raise typer.BadParameter("give a SCENARIO, or --map, --scen and --agents")
    if agents is None:
        raise typer.BadParameter("with --scen, say how many of its rows to plan for: --agents N")
    return scenario_from_movingai(map_file, scen, agents)


def _names(text: str | None) -> list[str] | None:
    """``r3,r1`` as a list of robot names."""
    if text is None:
        return None
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise typer.BadParameter("--priority needs robot names, e.g. r3,r1")
    return names


def _weights(text: str | None) -> dict[str, float] | None:
    """``r1=2,r2=1`` as {name: weight}."""
    if text is None:
        return None
    import math

    out = {}
    for item in text.split(","):
        name, sep, value = item.partition("=")
        try:
            weight = float(value)
        except ValueError:
            weight = math.nan
        if not sep or not name.strip() or not math.isfinite(weight) or weight < 0:
            raise typer.BadParameter(f"--weights takes name=weight pairs with finite weights >= 0, got {item!r}")
        out[name.strip()] = weight
    return out


def _with_overrides(sc, collision: CollisionName | None, cell_size: float | None):
    """The scenario with the command line's collision model and cell size."""
    if collision is not None:
        sc = dataclasses.replace(sc, collision=sc.collision.model_copy(update={"model": collision.value}))
    if cell_size is not None:
        world = dataclasses.replace(sc.world, cell_size=(cell_size,) * 3)
        sc = dataclasses.replace(sc, world=world)
    return sc


def _load_plan(plan_file: Path, need_map: str | None = None):
    """The plan, and (with ``need_map``, what the map is needed for) its map's world."""
    from .plan import Plan

    p = Plan.load(plan_file)
    return p, None if need_map is None else _map_world(p.map, plan_file, f"the plan names no map {need_map}")


def _map_world(map_name: str | None, source: Path, missing: str):
    """The world of the map a file names (already resolved against the file's folder)."""
    if map_name is None:
        raise FormatError(source, None, missing)
    from .formats import load_map

    return load_map(map_name)


@app.command()
def pareto(
    scenario: Annotated[Path, typer.Argument(metavar="SCENARIO", help="Scenario YAML file.")],
    output: Annotated[Path, typer.Option("-o", "--output", help="Front JSON to write.")] = Path("front.json"),
    plot: Annotated[Path | None, typer.Option(help="Draw the front (PNG) into this image.")] = None,
    time_limit: Annotated[float | None, typer.Option(help="Seconds for the whole command (then approximate).")] = None,
    max_points: Annotated[int, typer.Option(help="Stop at this many points (then approximate).")] = 1000,
    over_combinations: Annotated[
        bool, typer.Option("--over-combinations", help="The front over all combinations of candidate paths.")
    ] = False,
    paths_per_robot: Annotated[int | None, typer.Option("--paths", help="Candidate paths per robot m [4].")] = None,
    no_backing_up: Annotated[bool, typer.Option("--no-backing-up", help="Robots never back up.")] = False,
    strict: Annotated[bool, typer.Option("--strict", help="Also forbid following conflicts.")] = False,
) -> None:
    """The Pareto front of arrival vectors: every point a validated plan (paretoswarm.front/1).

    The planner chooses the paths first; without --over-combinations the front is that of
    its paths, with it the front over all combinations of candidate paths."""
    from rich.table import Table

    from .pareto import pareto_front, plot_front
    from .scenario import load_scenario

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
    say(table)
    if len(front.points) > 50:
        say(f"({len(front.points) - 50} more points in the file)")
    say(f"wrote {front.save(output)} ({len(front.points)} validated plans)")
    if plot is not None:
        say(f"wrote {plot_front(front, plot)}")
    if "cancelled" in front.approximations:
        state.err.print("paretoswarm: interrupted (the front so far was written)")
        raise typer.Exit(130)


@app.command()
def validate(plan_file: Annotated[Path, typer.Argument(metavar="PLAN", help="Plan JSON.")]) -> None:
    """Check a plan with the independent validator; exit code 1 with the reason if invalid.

    Besides the schedules and conflicts under the plan's collision model, it checks that
    the map is the one the plan was made on (by its SHA-256, when the plan records it).
    """
    from .plan import InvalidPlanError, Plan, map_digest

    try:
        p = Plan.load(plan_file)
    except InvalidPlanError as e:
        _invalid(plan_file, [e.problem])
    if p.map is None:
        raise FormatError(plan_file, None, "the plan names no map to check it against")
    from .formats import load_map
    from .validate import validate_plan

    world = load_map(p.map)
    problems = validate_plan(p, world.blocked, map_sha256=map_digest(p.map))
    if problems:
        _invalid(plan_file, problems)
    note = " (interrupted: the best plan found until then)" if p.interrupted else ""
    say(f"{plan_file}: valid ({len(p.robots)} robots, makespan {p.makespan}){note}")


def _invalid(plan_file: Path, problems: list[str]):
    state.err.print(
        f"paretoswarm: invalid plan {plan_file}: {problems[0]}"
        + (f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""),
        markup=False,
        soft_wrap=True,
    )
    raise typer.Exit(1)


def _envelope(p: Plan, radius_xy: float | None, radius_z: float | None):
    """The envelope of the options, else the plan's (without the margin it was planned with:
    the margin is the room for tracking error, not part of the drone), else a Crazyflie's."""
    from .execution.safety import Envelope

    m = float(p.solver.get("margin", 0.0))
    default = Envelope(p.envelope[0] - m, p.envelope[1] - m) if p.envelope else Envelope()
    return Envelope(radius_xy or default.radius_xy, radius_z or default.radius_z)


_RADIUS_XY = "Envelope radius in x and y, m."
_RADIUS_Z = "Envelope half-height in z, m."


@app.command()
def check(
    plan_file: Annotated[Path, typer.Argument(metavar="PLAN", help="Plan JSON.")],
    radius_xy: Annotated[
        float | None, typer.Option(callback=_finite(0, above=True), help=_RADIUS_XY, show_default="plan's, else 0.15")
    ] = None,
    radius_z: Annotated[
        float | None, typer.Option(callback=_finite(0, above=True), help=_RADIUS_Z, show_default="plan's, else 0.30")
    ] = None,
    v_max: Annotated[float, typer.Option(callback=_finite(0, above=True), help="Speed limit, m/s.")] = 1.0,
    a_max: Annotated[float, typer.Option(callback=_finite(0, above=True), help="Acceleration limit, m/s².")] = 2.0,
    show: Annotated[int, typer.Option(min=0, help="Pairs to list, closest first.")] = 10,
) -> None:
    """Continuous-time safety of a plan flown with synchronized steps: the closest approach
    of every pair against the collision ellipsoid; exit code 1 on any intrusion."""
    from rich.table import Table

    from .execution.safety import cell_model_is_safe, pair_clearances
    from .execution.trajectory import Limits, time_parametrize

    p, _ = _load_plan(plan_file)
    traj = time_parametrize(p, Limits(v_max, a_max))
    envelope = _envelope(p, radius_xy, radius_z)
    pairs = pair_clearances(traj, envelope)
    table = Table(title=f"{plan_file}: {len(p.robots)} robots, step {traj.step:.3f} s, {traj.duration:.2f} s in all")
    for column in ("robot", "robot", "clearance", "distance (m)", "at (s)"):
        table.add_column(column, justify="right")
    for c in pairs[:show]:
        table.add_row(c.a, c.b, f"{c.clearance:.3f}", f"{c.distance:.3f}", f"{c.time:.2f}")
    say(table)
    model_safe = cell_model_is_safe(p.cell_size, envelope, strict=p.collision == "strict")
    say(
        f"cells of {' x '.join(f'{c:.3g}' for c in p.cell_size)} m are "
        f"{'' if model_safe else 'not '}safe for every {p.collision}-model plan with this envelope"
    )
    bad = [c for c in pairs if c.intrudes]
    if bad:
        c = bad[0]
        state.err.print(
            f"paretoswarm: {plan_file}: {c.a} and {c.b} come within {c.distance:.3f} m at t = {c.time:.2f} s "
            f"(clearance {c.clearance:.2f} of the envelope {envelope.radius_xy} m x {envelope.radius_z} m)"
            + (f"; {len(bad) - 1} more pairs intrude" if len(bad) > 1 else ""),
            markup=False,
            soft_wrap=True,
        )
        raise typer.Exit(1)
    say(f"{plan_file}: no pair comes inside the envelope")


@app.command()
def render(
    plan_file: Annotated[Path, typer.Argument(metavar="PLAN", help="Plan JSON.")],
    output: Annotated[Path, typer.Option("-o", "--output", help="Animation to write (.gif or .mp4).")] = Path(
        "plan.gif"
    ),
    frames_per_step: Annotated[int, typer.Option(min=1, max=100, help="Frames per plan step.")] = 4,
    fps: Annotated[int, typer.Option(min=1, max=120, help="Frames per second.")] = 8,
) -> None:
    """Animate a plan: obstacles (3D cubes, or a top view for 2D maps), robots with trails
    and the time; GIF, or MP4 with the ffmpeg bundled by imageio-ffmpeg."""
    from .output import check_output_file
    from .viz.render import check_animation

    check_output_file(output)
    check_animation(output, frames_per_step, fps)  # before the display, so an error is one line
    p, world = _load_plan(plan_file, "to draw")
    from .viz import render_plan

    if state.quiet:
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
    plan_file: Annotated[Path, typer.Argument(metavar="PLAN", help="Plan JSON.")],
    pair: Annotated[tuple[str, str] | None, typer.Option(help="Two robots, by name or index.")] = None,
    robots: Annotated[
        tuple[str, str, str] | None, typer.Option(help="Three robots for the 3D view (seed's Figure 9).")
    ] = None,
    output: Annotated[Path, typer.Option("-o", "--output", help="Figure to write (.png, .svg, .pdf).")] = Path(
        "coordspace.png"
    ),
) -> None:
    """The coordination space of two robots as in the seed's Figures 6-7: collisions
    (blue), convexification (green), critical events (red), the monotone reference and the
    plan's coordination; or, with --robots, of three robots in 3D (Figure 9)."""
    from .output import check_output_file

    if (pair is None) == (robots is None):
        raise typer.BadParameter("give --pair A B or --robots A B C")
    check_output_file(output, (".png", ".svg", ".pdf"))
    p, world = _load_plan(plan_file, "for the coordination space")
    if any(r.path is None for r in p.robots):
        raise InvalidInputError(f"{plan_file}: coordination spaces need fixed paths; this plan has none")
    from .viz import coordspace_figure, coordspace_figure_3d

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
) -> None:
    """An interactive, self-contained HTML viewer (works offline) of a plan or of a Pareto
    front, told apart by the file's format field.

    A plan: the 3D scene (a top view for a one-plane map), play and pause, speed, a
    timeline slider, robots to hide or isolate, a table of arrivals.

    A front (paretoswarm pareto -o front.json): its chart (two robots' arrivals, or makespan
    against sum of arrivals), a table of its points, and the scene of the chosen point's
    plan; clicking a point or a row plays its plan."""
    from .output import check_output_file

    check_output_file(output, (".html", ".htm"))
    from .pareto import Front, load_plan_or_front

    shown = load_plan_or_front(source)
    kind = "front" if isinstance(shown, Front) else "plan"
    world = _map_world(shown.map, source, f"the {kind} names no map to show")
    from .viz import write_front_viewer, write_viewer

    write = write_front_viewer if kind == "front" else write_viewer
    written = write(shown, world.blocked, output)
    say(f"wrote {written}")
    if serve:
        import functools
        import http.server

        handler = functools.partial(http.server.SimpleHTTPRequestHandler, directory=str(written.parent.resolve()))
        with http.server.ThreadingHTTPServer(("127.0.0.1", port), handler) as server:
            state.out.print(f"serving http://127.0.0.1:{server.server_address[1]}/{written.name} (Ctrl-C stops)")
            server.serve_forever()


class SimMethod(StrEnum):
    plan = "plan"
    force = "force"


class SimMode(StrEnum):
    protocol = "protocol"
    trajectory = "trajectory"
    adg = "adg"


class LocalizationSystem(StrEnum):
    mocap = "mocap"
    lighthouse = "lighthouse"
    loco = "loco"


@app.command()
def simulate(
    source: Annotated[Path, typer.Argument(metavar="PLAN", help="Plan JSON, or a scenario YAML to plan first.")],
    noise: Annotated[
        float | None,
        typer.Option(
            callback=_finite(0), help="Position noise sigma, metres.", show_default="by --localization, else 0.10"
        ),
    ] = None,
    localization: Annotated[
        LocalizationSystem | None,
        typer.Option(help="Noise of mocap (0.005 m), lighthouse (0.02 m) or loco (0.10 m)."),
    ] = None,
    seed: Annotated[int, typer.Option(min=0, help="Random seed of the noise.")] = 1,
    mode: Annotated[
        SimMode, typer.Option(help="Seed's waypoint protocol, trajectory following, or the dependency graph.")
    ] = SimMode.protocol,
    tolerance: Annotated[
        float,
        typer.Option(callback=_finite(0, above=True), help="Protocol: metres from a waypoint that count as reached."),
    ] = 0.15,
    radius_xy: Annotated[
        float | None, typer.Option(callback=_finite(0, above=True), help=_RADIUS_XY, show_default="plan's, else 0.15")
    ] = None,
    radius_z: Annotated[
        float | None, typer.Option(callback=_finite(0, above=True), help=_RADIUS_Z, show_default="plan's, else 0.30")
    ] = None,
    method: Annotated[SimMethod, typer.Option(help="Fly a plan, or the decentralized force method.")] = SimMethod.plan,
    render_to: Annotated[Path | None, typer.Option("--render", help="Force method: animate it (.gif/.mp4).")] = None,
) -> None:
    """Fly a plan (or, with --method force, the decentralized force method) in simulation.

    Double integrators with limits, noisy positions; reports completion time, minimal
    separation and every intrusion. Exit code 1 on an intrusion or when the fleet does not
    finish. --method force takes a scenario only."""
    if render_to is not None:
        from .output import check_output_file

        check_output_file(render_to, (".gif", ".mp4"))
    if noise is None:
        from .execution.localization import SYSTEMS

        noise = SYSTEMS[localization.value].noise if localization else 0.10
    if method is SimMethod.force:
        if source.suffix.lower() not in (".yaml", ".yml"):
            raise typer.BadParameter("--method force flies a scenario YAML, not a plan")
        _simulate_force(source, noise, seed, radius_xy, radius_z, render_to)
        return
    from .execution.sim import simulate as run_simulation

    if source.suffix.lower() in (".yaml", ".yml"):
        from .api import plan as make_plan
        from .scenario import load_scenario

        p = make_plan(load_scenario(source))
    else:
        p, _ = _load_plan(source)
    result = run_simulation(
        p, mode=mode.value, noise=noise, seed=seed, tolerance=tolerance, envelope=_envelope(p, radius_xy, radius_z)
    )
    state_text = f"completed in {result.completion_time:.2f} s" if result.completed else "did not complete"
    say(
        f"{source}: {mode.value}, noise {noise} m: {state_text} ({result.advances} waypoint advances); "
        f"closest {result.min_separation:.3f} m ({' and '.join(result.min_separation_pair)}), "
        f"envelope clearance {result.min_clearance:.2f}"
    )
    for a, b, t, c in result.intrusions:
        state.err.print(f"paretoswarm: intrusion: {a} and {b} at t = {t:.2f} s (clearance {c:.2f})", markup=False)
    if result.intrusions or not result.completed:
        raise typer.Exit(1)


def _simulate_force(source: Path, noise: float, seed: int, radius_xy, radius_z, render_to: Path | None) -> None:
    from .baselines.force import ForceParams, simulate_force
    from .execution.safety import Envelope
    from .scenario import load_scenario
    from .viz.render import MAX_FRAMES, render_positions

    sc = load_scenario(source)
    envelope = Envelope(radius_xy or sc.collision.radius_xy, radius_z or sc.collision.radius_z)
    result = simulate_force(sc, noise=noise, seed=seed, envelope=envelope)
    if render_to is not None:
        every = max(1, result.trajectories.shape[1] // MAX_FRAMES + 1)
        frames = result.trajectories[:, ::every, :]
        dt = ForceParams().dt * every
        labels = [f"force method, t = {k * dt:.1f} s" for k in range(frames.shape[1])]
        report = render_positions(frames, labels, sc.world.blocked, sc.world.cell_size, sc.world.origin, render_to)
        say(f"wrote {report.path} ({report.frames} frames)")
    state_text = f"all at their goals in {result.completion_time:.2f} s" if result.success else "did not finish"
    say(
        f"{source}: force method, noise {noise} m: {state_text}; closest {result.min_separation:.3f} m, "
        f"envelope clearance {result.min_clearance:.2f}, {sum(result.distance.values()):.1f} m flown"
    )
    for a, b, t, c in result.intrusions:
        state.err.print(f"paretoswarm: intrusion: {a} and {b} at t = {t:.2f} s (clearance {c:.2f})", markup=False)
    for r, t in result.obstacle_contacts:
        state.err.print(f"paretoswarm: obstacle contact: {r} at t = {t:.2f} s", markup=False)
    if result.intrusions or result.obstacle_contacts or not result.success:
        raise typer.Exit(1)


@app.command(name="compare")
def compare_methods(
    scenarios: Annotated[list[Path] | None, typer.Argument(metavar="SCENARIO...", help="Scenario YAML files.")] = None,
    random_rooms: Annotated[int, typer.Option(min=0, help="Also this many random 3D rooms (5 drones each).")] = 0,
    seeds: Annotated[int, typer.Option(min=1, help="Noise seeds per scenario and method.")] = 20,
    noise: Annotated[float, typer.Option(callback=_finite(0), help="Position noise sigma, metres.")] = 0.10,
    output: Annotated[Path, typer.Option("-o", "--output", help="Plot to write.")] = Path("compare.png"),
    csv_file: Annotated[Path | None, typer.Option("--csv", help="Also write the table as CSV.")] = None,
) -> None:
    """The planner against the force method: success rate, collisions, completion time,
    distance and planning time over the scenarios and seeds; a table and a plot."""
    from rich.table import Table

    from .compare import compare, plot_summary, room_instance, scenario_instance, summary, write_csv
    from .output import check_output_file

    for target in (output, csv_file):
        if target is not None:
            check_output_file(target)
    cases = {path.stem: scenario_instance(path) for path in scenarios or []}
    cases.update({f"room {k}": room_instance(k) for k in range(random_rooms)})
    if not cases:
        raise typer.BadParameter("give scenarios or --random-rooms")
    rows = summary(compare(cases, seeds=seeds, noise=noise))
    table = Table(title=f"plan vs force, {seeds} seeds, noise {noise} m")
    for key in rows[0]:
        table.add_column(key, justify="right")
    for row in rows:
        table.add_row(*("—" if v is None else str(v) for v in row.values()))
    say(table)
    say(f"wrote {plot_summary(rows, output)}")
    if csv_file is not None:
        say(f"wrote {write_csv(rows, csv_file)}")


@app.command()
def sweep(
    spec: Annotated[Path, typer.Argument(metavar="SPEC", help="sweep spec YAML")],
    output: Annotated[Path, typer.Option("-o", "--output", help="results folder (resumed if it has runs)")] = Path(
        "results"
    ),
    scheduler: Annotated[
        str | None, typer.Option(help="address of a running Dask scheduler, e.g. tcp://HOST:8786")
    ] = None,
    workers: Annotated[int | None, typer.Option(help="local cluster: worker processes (default: one per core)")] = None,
    serial: Annotated[
        bool, typer.Option("--serial", help="one run after another in one worker process, no Dask")
    ] = False,
) -> None:
    """Run an experiment: every run of SPEC (instances x agents x solvers x seeds) in its
    own process with a hard time and memory limit, in parallel on Dask; each finished run
    is appended to OUTPUT/runs/ (Parquet), a rerun does only the missing ones.

    The spec's fields are in the README's "Sweeps" (an example: bench/specs/scale.yaml)."""
    from .sweep.progress import sweep_display
    from .sweep.runner import sweep as run_sweep

    with sweep_display(state.err) as (on_start, on_done):
        outcome = run_sweep(spec, output, scheduler, workers, serial, on_start, on_done)
    counts = ", ".join(f"{n} {status}" for status, n in sorted(outcome.statuses.items())) or "nothing to do"
    say(
        f"{spec}: {outcome.total} runs, {outcome.skipped} already done, {len(outcome.rows)} run in "
        f"{outcome.wall_s:.1f} s ({counts}); wrote {output / 'table.parquet'}"
    )


@app.command(name="sweep-report")
def sweep_report(
    results: Annotated[Path, typer.Argument(metavar="RESULTS", help="results folder of a sweep")],
    output: Annotated[Path, typer.Option("-o", "--output", help="folder for the plots and report.md")] = Path("report"),
) -> None:
    """Plots of a sweep's results (success rate, runtime on a log scale, and sum of costs
    over its lower bound, each against the agent count per map and solver) and a Markdown
    table."""
    from .sweep.report import write_report

    for path in write_report(results, output):
        say(f"wrote {path}")


@app.command()
def ros2(
    plan_file: Annotated[Path, typer.Argument(metavar="PLAN", help="Plan JSON.")],
    tolerance: Annotated[
        float, typer.Option(callback=_finite(0, above=True), help="Metres from a waypoint that count as reached.")
    ] = 0.15,
    frame: Annotated[str, typer.Option(help="frame_id of the published goals.")] = "world",
    adg: Annotated[bool, typer.Option("--adg", help="Run the action dependency graph instead.")] = False,
) -> None:
    """Run the seed's waypoint protocol (or, with --adg, the dependency graph) as a ROS 2
    node (needs a sourced ROS 2).

    PoseStamped goals on /<name>/goal, poses from /<name>/pose; the fleet advances when
    everyone has reached its waypoint (--adg: each robot as soon as those it depends on
    have passed)."""
    from .execution.ros2 import run_node as run_ros2_node

    p, _ = _load_plan(plan_file)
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
    plan_file: Annotated[Path, typer.Argument(metavar="PLAN", help="Plan JSON.")],
    out_dir: Annotated[Path, typer.Option("--out", help="Folder to write into (it must exist).")] = Path("."),
    height: Annotated[
        float | None,
        typer.Option(callback=_finite(0, above=True), help="cflib/crazyswarm2: metres a 2D plan is flown at."),
    ] = None,
) -> None:
    """Write a plan for other tools: adg (adg.json, the action dependency graph for
    delay-robust execution), cflib (trajectory CSVs and fly_cflib.py for cflib's
    high-level commander), crazyswarm2 (trajectory CSVs, crazyflies.yaml, fly.py),
    gazebo (world.sdf: obstacles as merged boxes, a spawn pose per robot), lacam
    (solution.txt, read by mapf-visualizer), libmrp (schedule.yaml,
    libMultiRobotPlanning's output) or rosbag (rosbag2 of poses and waypoints).

    Files are named after robots only through a sanitizer: a name that is not a plain file
    name gets a safe one, and nothing is ever written outside the folder."""
    import json

    from .output import check_output_dir

    check_output_dir(out_dir)
    p, _ = _load_plan(plan_file)
    from .export import EXPORTERS
    from .export.pieces import FIRMWARE_PIECES

    drones = format in (ExportFormat.crazyswarm2, ExportFormat.cflib)
    written = EXPORTERS[format.value](p, out_dir, height=height) if drones else EXPORTERS[format.value](p, out_dir)
    for path in written:
        say(f"wrote {path}")
    if drones:
        flight = json.loads((out_dir / "flight.json").read_text(encoding="utf-8"))
        if flight["lift"]:
            say(f"2D plan: flown at {p.origin[2] + flight['lift']:.2f} m (--height)")
        segments = len(flight["segments"])
        say(
            f"{segments} upload{'s' if segments > 1 else ''} of at most {FIRMWARE_PIECES} trajectory pieces per drone"
            + (" (flown one after the other, the fleet hovering between)" if segments > 1 else "")
        )


@app.command()
def info(
    map_file: Annotated[Path, typer.Argument(metavar="MAP", help="A .map (seed or MovingAI) or .3dmap.")],
) -> None:
    """Dimensions, free cells and connected components of a map."""
    from rich.table import Table

    from .formats import load_map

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
    say(table)


@app.command()
def convert(
    source: Annotated[Path, typer.Argument(metavar="IN", help="Map to read.")],
    target: Annotated[Path, typer.Argument(metavar="OUT", help="Map to write.")],
    to: Annotated[
        MapFormat | None,
        typer.Option(help="Output format.", show_default="by OUT's suffix; .map: the other one"),
    ] = None,
) -> None:
    """Convert maps: seed .map <-> MovingAI 2D .map (one plane), .3dmap -> seed .map.

    Writing a seed .map adds the boundary ring when the map lacks it (cells then shift by
    +1 in x and y); a seed map written as MovingAI keeps its ring, so cells stay the same.
    """
    from .formats import detect_map_format, load_map, save_map
    from .formats.thesis_map import has_ring
    from .output import check_output_file

    check_output_file(target)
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
    say(f"wrote {target} as {fmt} from {kind} {source}{note}")


@app.command()
def schema() -> None:
    """Print the JSON schema of the scenario YAML format."""
    import json

    from .scenario import scenario_json_schema

    state.out.print_json(json.dumps(scenario_json_schema()))


@app.command()
def demo() -> None:
    """Run the built-in example: the seed's doughnut, four drones through one hole.

    Prints the candidate paths and the plan, and writes ./paretoswarm-demo/plan.json, an
    animation (plan.gif) and an offline viewer (viewer.html)."""
    from .api import candidate_paths
    from .api import plan as make_plan
    from .examples import example_path
    from .scenario import load_scenario
    from .viz import render_plan, write_viewer

    scenario_file = example_path("doughnut.yaml")
    sc = load_scenario(scenario_file)
    say(f"scenario {scenario_file} on map {sc.world.source} ({' x '.join(map(str, sc.world.dims))} cells)")
    say(lambda: _paths_table(candidate_paths(sc)))
    p = make_plan(sc)
    say(lambda: _plan_table(p))
    folder = Path("paretoswarm-demo")
    folder.mkdir(exist_ok=True)
    p.save(folder / "plan.json")
    say(f"wrote {folder / 'plan.json'} (validated)")
    report = render_plan(p, sc.world.blocked, folder / "plan.gif")
    say(f"wrote {report.path} ({report.frames} frames)")
    say(f"wrote {write_viewer(p, sc.world.blocked, folder / 'viewer.html')} (open it in a browser)")


def _reflow(text: str | None) -> str | None:
    """A docstring with each paragraph on one line, so that --help wraps it at the
    terminal's width instead of at the source's line breaks (mid-sentence)."""
    if text is None:
        return None
    import inspect

    paragraphs = inspect.cleandoc(text).split("\n\n")
    return "\n\n".join(" ".join(line.strip() for line in p.splitlines()) for p in paragraphs)


for _command in app.registered_commands:
    _command.help = _reflow(_command.help or _command.callback.__doc__)


def main(argv: list[str] | None = None) -> None:
    """Entry point: run the app; every user error becomes one line on stderr and an exit
    code (2 bad input or usage, 3 no solution, 130 interrupted)."""
    args = sys.argv[1:] if argv is None else list(argv)
    try:
        code = app(args=args or ["--help"], prog_name="paretoswarm", standalone_mode=False)
    except typer.TyperException as e:  # usage errors: unknown option, bad value, ...
        _fail(f"paretoswarm: error: {e.format_message()} (see --help)", e.exit_code)
    except ParetoswarmError as e:
        _fail(f"paretoswarm: error: {e}", e.exit_code)
    except (KeyboardInterrupt, typer.Abort):
        _fail("paretoswarm: interrupted", 130)
    except BrokenPipeError:  # output piped into a program that stopped reading (head, less)
        sys.stderr.close()
        sys.exit(1)
    sys.exit(code if isinstance(code, int) else 0)


def _fail(message: str, code: int):
    from rich.console import Console

    Console(stderr=True, highlight=False, soft_wrap=True).print(message, markup=False)
    sys.exit(code)


if __name__ == "__main__":
    main()
