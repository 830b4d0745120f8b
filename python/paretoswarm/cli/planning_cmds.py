"""Commands that plan: ``paths``, ``plan``, ``pareto``. Each reads its input into one
`Scenario` (the fleet and the request resolved once, flags included), hands it and one
`Deadline` to `paretoswarm.planning`, and prints the result."""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager
from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from .._core import planners
from .app import (
    TABLE_ROWS,
    CollisionName,
    Interrupted,
    LocalizationSystem,
    Quiet,
    RobotKind,
    app,
    complain,
    count,
    finite,
    live_display,
    metres,
    plain,
    say,
    seed_option,
    state,
    time_limit_option,
)

if TYPE_CHECKING:
    from ..plan import Plan
    from ..planning import CandidatePaths


#: --max-points at most: the core counts points in 64 bits; a front that large is never
#: reached (the combination search is itself capped), so this only names the option.
MAX_FRONT_POINTS = (1 << 64) - 1


class HeuristicName(StrEnum):
    l1 = "l1"
    l2 = "l2"


#: The planner names the core lists, as a choice of the command line.
SolverName = StrEnum("SolverName", {name: name for name, _family, _summary in planners()})


class ObjectiveName(StrEnum):
    makespan = "makespan"
    sum = "sum"
    lexicographic = "lexicographic"


def robot_rows(table, rows: list, total: int) -> None:
    for row in rows[:TABLE_ROWS]:
        table.add_row(*(plain(cell) for cell in row))
    if total > TABLE_ROWS:
        table.caption = f"{TABLE_ROWS} of {total} robots shown; the file has them all"


def paths_table(found: CandidatePaths):
    from rich.table import Table

    table = Table(title=plain(f"candidate paths (k={found.k}, penalty={found.penalty:g}, heuristic={found.heuristic})"))
    for column in ("robot", "start", "goal", "paths", "lengths (steps)"):
        table.add_column(column)
    rows = []
    for r in found.scenario.robots:
        lengths = [len(p) - 1 for p in found.paths[r.name]]
        rows.append((r.name, str(r.start), str(r.goal), str(len(lengths)), " ".join(map(str, lengths))))
    robot_rows(table, rows, len(rows))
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
            callback=finite(0), help="Reuse penalty p of f = g + h + b(n)·p.", show_default="scenario's, else 2"
        ),
    ] = None,
    heuristic: Annotated[
        HeuristicName | None, typer.Option(help="A* heuristic.", show_default="scenario's, else l1")
    ] = None,
    output: Annotated[Path | None, typer.Option("-o", "--output", help="Write the paths as JSON.")] = None,
    plot: Annotated[Path | None, typer.Option(help="Draw them (the seed's Figure 4) into this image.")] = None,
    quiet: Quiet = False,
) -> None:
    """Candidate paths for every robot: A* plus alternatives under the reuse penalty."""
    from ..formats import load_scenario
    from ..output import check_output_file
    from ..planning import candidate_paths

    if output is not None:
        check_output_file(output)
    if plot is not None:
        check_output_file(plot, (".png", ".svg", ".pdf"))
    sc = load_scenario(scenario).with_request(
        paths=k, penalty=penalty, heuristic=heuristic.value if heuristic else None
    )
    found = candidate_paths(sc)
    say(lambda: paths_table(found))
    if output is not None:
        found.save(output)
        say(f"wrote {output}")
    if plot is not None:
        from ..viz import plot_candidate_paths

        written, notes = plot_candidate_paths(found, plot)
        for note in notes:
            say(f"note: {note}")
        say(f"wrote {written}")


def _proof(p: Plan) -> str:
    """How good the plan is, in the words of the planner that made it."""
    s = p.solver
    if s.get("name") == "mapf" or p.planner.get("ran", "").startswith("mapf"):
        gaps = []
        for what, value, bound in (
            ("makespan", p.makespan, p.lower_bound_makespan),
            ("sum", p.sum_of_costs, p.lower_bound_sum),
        ):
            if bound:
                gaps.append(f"{what} {value} ({100 * (value - bound) / bound:.1f} % over its bound {bound})")
        proven = "; makespan proven minimal" if s.get("proven_optimal") else ""
        return ", ".join(gaps) + proven
    bound = s.get("lower_bound_all_combinations", p.lower_bound)
    proof = "proven minimal" if s.get("proven_optimal") else f"not proven minimal (bound {bound})"
    bounds = ""
    if p.lower_bound_sum is not None:
        bounds = f" (on any paths at least: makespan {p.lower_bound_makespan}, sum {p.lower_bound_sum})"
    total = count(s.get("combinations_total", 1))
    return f"makespan {p.makespan}, {proof} over {total} combinations; sum of costs {p.sum_of_costs}{bounds}"


def plan_table(p: Plan):
    from rich.table import Table

    s = p.solver
    asked = p.planner.get("asked") or s.get("name")
    ran = p.planner.get("ran") or s.get("name")
    which = f"asked {asked}, ran {ran}" if asked and asked != ran else f"ran {ran}"
    state_text = "; INTERRUPTED: best plan so far" if p.interrupted else ""
    table = Table(title=plain(f"{_proof(p)}; {which} in {s.get('time_s', 0):.3f} s{state_text}"))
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
        for r in p.robots[:TABLE_ROWS]  # the rows shown only: each one walks its schedule
    ]
    robot_rows(table, rows, len(p.robots))
    return table


def fleet_line(fleet) -> str:
    """The fleet model in one line."""
    body = fleet.body
    what = "drones" if fleet.drones else "robots"
    grown = f", grown by {fleet.margin.describe()}" if fleet.margin.total else ""
    return (
        f"fleet: {body.name} {what} ({fleet.why}); {fleet.collision} model; body {body.radius_xy:g} x "
        f"{body.radius_z:g} m{grown}; limits {fleet.dynamics.speed:g} m/s, {fleet.dynamics.acceleration:g} m/s²"
    )


class _Interrupt:
    """The first Ctrl-C during planning cancels the command's deadline (every search then
    returns its best plan so far); a second one quits."""

    def __init__(self) -> None:
        self.requested = False
        self.deadline = None

    @contextmanager
    def catching(self):
        if threading.current_thread() is not threading.main_thread():
            yield self
            return

        def handler(signum, frame):
            if self.requested:
                raise KeyboardInterrupt
            self.requested = True
            if self.deadline is not None:
                self.deadline.cancel()

        previous = signal.signal(signal.SIGINT, handler)
        try:
            yield self
        finally:
            signal.signal(signal.SIGINT, previous)


@contextmanager
def planning_display(stop: _Interrupt):
    """A spinner with the elapsed time on stderr (none when quiet); yields the progress
    callback of `paretoswarm.planning.plan`, which shows the search's phase, combinations
    and best makespan, and returns True (stop) once the user pressed Ctrl-C."""
    if not live_display():
        yield lambda *args: stop.requested
        return
    from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

    columns = (SpinnerColumn(), TextColumn("{task.description}", markup=False), TimeElapsedColumn())
    with Progress(*columns, console=state.err, transient=True) as display:
        task = display.add_task("planning: candidate paths")

        def show(phase: str, evaluated: int, best: int | None, elapsed: float) -> bool:
            best_text = f"best makespan {best}" if best is not None else "no plan yet"
            stopping = "; stopping (Ctrl-C)" if stop.requested else ""
            display.update(task, description=f"planning: {phase}, {count(evaluated)} evaluated, {best_text}{stopping}")
            return stop.requested

        yield show


# Options shared by plan and pareto: the request's and the fleet's.
SolverOption = Annotated[
    SolverName | None,
    typer.Option(help="Planner: auto, a fixed-path solver, or mapf.", show_default="scenario's, else auto"),
]
PathsOption = Annotated[
    int | None,
    typer.Option("--paths", min=1, max=64, help="Candidate paths per robot m.", show_default="scenario's, else 4"),
]
StrictOption = Annotated[bool, typer.Option("--strict", help="The strict model: as --collision strict.")]
CollisionOption = Annotated[
    CollisionName | None,
    typer.Option(help="Collision model.", show_default="scenario's; drones envelope, else cell"),
]
RobotOption = Annotated[
    RobotKind | None,
    typer.Option(
        help="What the robots are: their body and defaults.", show_default="crazyflie in a 3D world in metres"
    ),
]
LocalizationOption = Annotated[
    LocalizationSystem | None,
    typer.Option(help="Localization system: its error grows the envelope.", show_default="drones lighthouse"),
]
MarginOption = Annotated[
    float | None,
    typer.Option(callback=metres(), help="Metres the envelope grows by (instead of localization + tracking)."),
]


def fleet_choices(collision, strict: bool, robot, localization, margin) -> dict:
    """The fleet flags as choices of `Scenario.with_fleet` (--strict is --collision strict)."""
    if strict and collision not in (None, CollisionName.strict):
        raise typer.BadParameter(f"--strict is the strict model; it contradicts --collision {collision.value}")
    return {
        "collision": "strict" if strict else (collision.value if collision else None),
        "robot": robot.value if robot else None,
        "localization": localization.value if localization else None,
        "margin": margin,
    }


@app.command()
def plan(
    scenario: Annotated[Path | None, typer.Argument(metavar="SCENARIO", help="Scenario YAML file.")] = None,
    output: Annotated[Path, typer.Option("-o", "--output", help="Plan JSON to write.")] = Path("plan.json"),
    solver: SolverOption = None,
    paths_per_robot: PathsOption = None,
    penalty: Annotated[
        float | None, typer.Option(callback=finite(0), help="Reuse penalty p.", show_default="scenario's, else 2")
    ] = None,
    heuristic: Annotated[
        HeuristicName | None, typer.Option(help="A* heuristic.", show_default="scenario's, else l1")
    ] = None,
    strict: StrictOption = False,
    collision: CollisionOption = None,
    robot: RobotOption = None,
    localization: LocalizationOption = None,
    margin: MarginOption = None,
    time_limit: Annotated[
        float | None,
        typer.Option(
            callback=time_limit_option,
            help="Seconds for the whole command, reading included (inf: none); then the best plan so far.",
            show_default="scenario's, else 60",
        ),
    ] = None,
    map_file: Annotated[Path | None, typer.Option("--map", help="MovingAI map (with --scen).")] = None,
    scen: Annotated[Path | None, typer.Option("--scen", help="MovingAI .scen or .3dscen (with --map).")] = None,
    agents: Annotated[
        int | None, typer.Option(min=1, help="With --scen: plan for its first N rows (required with --scen).")
    ] = None,
    cell_size: Annotated[
        float | None,
        typer.Option(callback=metres(above=True), help="Metres between cell centres, all axes.", show_default="map's"),
    ] = None,
    objective: Annotated[
        ObjectiveName | None,
        typer.Option(
            help="Makespan, sum of arrivals, or lexicographic in robot order: the Pareto point of a fixed-path "
            "plan, what the MAPF planner's improvement minimises.",
            show_default="scenario's, else makespan",
        ),
    ] = None,
    priority: Annotated[
        str | None,
        typer.Option(help="Robots by importance, e.g. r3,r1: the Pareto point best for r3, then for r1."),
    ] = None,
    weights: Annotated[
        str | None,
        typer.Option(help="Weights of arrival times, e.g. r1=2,r2=1: the Pareto point of least weighted sum."),
    ] = None,
    seed: Annotated[
        int | None,
        seed_option("Seed of the MAPF planner: same input and seed, same plan.", show_default="0"),
    ] = None,
    smooth: Annotated[
        bool,
        typer.Option(
            help="Drone fleets: refine the plan into smooth certified trajectories (its flight), within the time limit."
        ),
    ] = True,
    quiet: Quiet = False,
) -> None:
    """Plan paths and timing: a validated plan JSON that carries its fleet and request.

    --solver auto (the default) uses the seed's fixed-path coordination for up to 16 robots
    and the MAPF planner (LaCAM* with PIBT) beyond, or where the fixed paths admit no
    coordination in half the time limit; the plan says which ran and why. Drones (a
    crazyflie robot, or a 3D world in metres) plan under the envelope model with the
    Lighthouse margin unless told otherwise. The time limit holds for the whole command.

    Exit code 3 (with the reason) when no plan exists or the time limit is reached before a
    plan is found. Ctrl-C stops the search and saves the best plan so far, marked
    interrupted (exit code 130); during the refinement, the plan with the flight refined
    until then; after it, the whole plan. A second Ctrl-C quits at once.
    """
    from ..budget import process_started
    from ..output import check_output_file
    from ..refine import flight_reserve

    started = process_started()  # the time limit counts from the start: start-up and reading are part of it

    check_output_file(output)  # before planning: a bad location must not cost the search
    choices = fleet_choices(collision, strict, robot, localization, margin)
    sc = read_scenario(scenario, map_file, scen, agents, cell_size, choices)
    sc = sc.with_request(
        solver=solver.value if solver else None,
        paths=paths_per_robot,
        penalty=penalty,
        heuristic=heuristic.value if heuristic else None,
        objective=objective.value if objective else None,
        priority=names_option(priority),
        weights=weights_option(weights),
        seed=seed,
        time_limit=time_limit,
    )
    refining = smooth and sc.fleet.drones
    # One Ctrl-C handler from the search to the written file: once there is a plan, an
    # interrupt at any moment (refining, validating, writing) still writes it.
    interrupt = _Interrupt()
    with interrupt.catching():
        p = run_planner(sc, started, interrupt, flight=flight_reserve(sc, sc.request.time_limit) if refining else 0.0)
        say(fleet_line(p.fleet))
        say(lambda: plan_table(p))
        if refining and not p.interrupted:
            p = with_flight(p, sc, started, interrupt)  # interrupted: the plan with the flight so far
        p.save(output)
    say(f"wrote {output} (validated{', interrupted: the best plan found until then' if p.interrupted else ''})")
    if p.interrupted or interrupt.requested:  # the latter: after the plan was whole
        raise typer.Exit(130)


def with_flight(p, sc, started: float, interrupt: _Interrupt):
    """``p`` with its refined flight within what is left of the time limit, or — when the
    refinement fails — without one, said in one line. A Ctrl-C during the refinement stops
    it: ``p`` comes back marked interrupted, with the flight refined until then (robots not
    yet refined on their legs) or, before there was one, without a flight."""
    import dataclasses

    from ..budget import Deadline
    from ..errors import ParetoswarmError
    from ..refine import attach

    deadline = Deadline(sc.request.time_limit, started)
    interrupt.deadline = deadline  # from here a Ctrl-C cancels the refinement
    if interrupt.requested:  # between the search and here: no flight
        return dataclasses.replace(p, interrupted=True)
    try:
        refined = attach(p, sc.world.blocked, deadline)
    except ParetoswarmError as e:
        complain(f"no refined flight: {e}; later commands fly the plan's steps")
        refined = None
    # Cut short only where the core says so: an interrupt after it returned costs nothing.
    cut = deadline.cancelled and (refined is None or refined.flight["stats"].get("stopped") == "cancelled")
    if refined is not None:
        c = refined.flight["certificate"]
        duration = max(sum(x["duration"] for x in r["pieces"]) for r in refined.flight["robots"])
        note = ", interrupted: the flight refined until then" if cut else ""
        say(f"flight: {duration:.2f} s, certified clearance {c['lower']:.3f} (required {c['required']:.3f}){note}")
        for ring in refined.flight.get("rings", []):
            names = ", ".join(p.robots[r].name for r, _ in ring)
            say(f"  {names} rotate in one step: flown together, on one clock")
    kept = p if refined is None else refined
    return dataclasses.replace(kept, interrupted=True) if cut else kept


def run_planner(sc, started: float, interrupt: _Interrupt, flight: float = 0.0):
    """Plan ``sc`` with the display, a Ctrl-C (``interrupt``, whose handler the caller holds)
    cancelling the search; the deadline counts from ``started``, and the search leaves its
    last ``flight`` seconds to the flight once it has a plan."""
    import dataclasses

    from ..budget import Deadline
    from ..errors import LimitReachedError, NoSolutionError
    from ..planning import plan as make_plan

    deadline = Deadline(sc.request.time_limit, started)
    interrupt.deadline = deadline
    with planning_display(interrupt) as show:
        try:
            p = make_plan(sc, deadline=deadline, progress=show, after_first=flight)
        except (NoSolutionError, LimitReachedError) as e:
            if interrupt.requested:
                raise Interrupted(f"interrupted before any plan was found ({e})") from None
            raise
    return dataclasses.replace(p, interrupted=True) if interrupt.requested else p


def read_scenario(
    scenario: Path | None, map_file: Path | None, scen: Path | None, agents: int | None, cell_size, choices
):
    """The scenario of the input flags, with the fleet flags and the cell size applied."""
    from ..formats import load_scenario, scenario_from_movingai

    if scenario is not None:
        if map_file is not None or scen is not None or agents is not None:
            raise typer.BadParameter("--map, --scen and --agents go without a SCENARIO; give one or the other")
        sc = load_scenario(scenario)
    else:
        if map_file is None or scen is None:
            raise typer.BadParameter("give a SCENARIO, or --map, --scen and --agents")
        if agents is None:
            raise typer.BadParameter("with --scen, say how many of its rows to plan for: --agents N")
        sc = scenario_from_movingai(map_file, scen, agents)
    if cell_size is not None:
        sc = sc.with_world(sc.world.with_transform(cell_size=cell_size))
    return sc.with_fleet(**choices)


def names_option(text: str | None) -> list[str] | None:
    """``r3,r1`` as a list of robot names."""
    if text is None:
        return None
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise typer.BadParameter("--priority needs robot names, e.g. r3,r1")
    return names


def weights_option(text: str | None) -> dict[str, float] | None:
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


@app.command()
def pareto(
    source: Annotated[Path, typer.Argument(metavar="PLAN_OR_SCENARIO", help="A plan JSON, or a scenario YAML.")],
    output: Annotated[Path, typer.Option("-o", "--output", help="Front JSON to write.")] = Path("front.json"),
    plot: Annotated[Path | None, typer.Option(help="Draw the front (PNG) into this image.")] = None,
    time_limit: Annotated[
        float | None,
        typer.Option(
            callback=time_limit_option,
            help="Seconds for the whole command (then approximate; inf: none).",
            show_default="the plan's or the scenario's, else 60",
        ),
    ] = None,
    max_points: Annotated[
        int, typer.Option(min=1, max=MAX_FRONT_POINTS, help="Stop at this many points (then approximate).")
    ] = 1000,
    over_combinations: Annotated[
        bool, typer.Option("--over-combinations", help="The front over all combinations of candidate paths.")
    ] = False,
    paths_per_robot: PathsOption = None,
    no_backing_up: Annotated[bool, typer.Option("--no-backing-up", help="Robots never back up.")] = False,
    strict: StrictOption = False,
    collision: CollisionOption = None,
    quiet: Quiet = False,
) -> None:
    """The Pareto front of arrival vectors: every point a validated plan (paretoswarm.front/1).

    Of a plan: the front of its paths (or, with --over-combinations, of all combinations of
    candidate paths) under the plan's own fleet and request; the plan's model cannot be
    changed here. Of a scenario: the planner chooses the paths first, with the flags."""
    from ..budget import Deadline, process_started

    started = process_started()
    from ..formats import scenario_of_plan
    from ..output import check_output_file
    from ..planning import pareto_front
    from ..viz.front_plot import plot_front

    check_output_file(output)
    if plot is not None:
        check_output_file(plot, (".png", ".svg", ".pdf"))
    planned = None
    if source.suffix.lower() in (".yaml", ".yml"):
        sc = read_scenario(source, None, None, None, None, fleet_choices(collision, strict, None, None, None))
    else:
        from ..plan import Plan

        planned = Plan.load(source)
        if strict or collision is not None:
            asked = "strict" if strict else collision.value
            if asked != planned.collision:
                raise typer.BadParameter(
                    f"the plan keeps the {planned.collision} model; plan again with --collision {asked}"
                )
        sc = scenario_of_plan(planned, source)
    sc = sc.with_request(paths=paths_per_robot, time_limit=time_limit)
    deadline = Deadline(sc.request.time_limit, started)
    front = pareto_front(
        sc,
        deadline=deadline,
        max_points=max_points,
        over_combinations=over_combinations,
        backing_up=not no_backing_up,
        planned=planned,
    )
    say(lambda: front_table(front))
    if len(front.points) > 50:
        say(f"({len(front.points) - 50} more points in the file)")
    say(f"wrote {front.save(output)} ({len(front.points)} validated plans)")
    if plot is not None:
        say(f"wrote {plot_front(front, plot)}")
    if "cancelled" in front.approximations:
        state.err.print("paretoswarm: interrupted (the front so far was written)", markup=False)
        raise typer.Exit(130)


def front_table(front):
    from rich.table import Table

    status = "exact" if front.exact else f"approximate ({', '.join(front.approximations)})"
    table = Table(title=plain(f"Pareto front: {len(front.points)} points, {status}, {front.stats['time_s']:.3f} s"))
    for column in ("point", *front.robots, "makespan", "sum"):
        table.add_column(plain(column), justify="right")
    for p in front.points[:50]:
        table.add_row(str(p.index), *(str(p.arrivals[n]) for n in front.robots), str(p.makespan), str(p.sum_of_costs))
    return table
