"""Commands around the planner: ``info``, ``convert``, ``schema``, ``generate``, ``demo``,
``sweep``, ``sweep-report``."""

from __future__ import annotations

from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer

from .app import Quiet, app, plain, say, seed_option, state


class MapFormat(StrEnum):
    thesis = "thesis"
    movingai = "movingai"
    voxel = "3dmap"


@app.command()
def info(
    map_file: Annotated[Path, typer.Argument(metavar="MAP", help="A .map (seed or MovingAI) or .3dmap.")],
    quiet: Quiet = False,
) -> None:
    """Dimensions, free cells and connected components of a map."""
    from rich.table import Table

    from ..formats import load_map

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
    table = Table(title=plain(map_file), show_header=False)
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
    quiet: Quiet = False,
) -> None:
    """Convert maps: seed .map <-> MovingAI 2D .map (one plane), .3dmap -> seed .map.

    Writing a seed .map adds the boundary ring when the map lacks it (cells then shift by
    +1 in x and y); a seed map written as MovingAI keeps its ring, so cells stay the same.
    """
    from ..formats import detect_map_format, load_map, save_map
    from ..formats.thesis_map import has_ring
    from ..output import check_output_file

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

    from ..formats import scenario_json_schema

    state.out.print_json(json.dumps(scenario_json_schema()))


class GeneratedKind(StrEnum):
    room = "room"


@app.command()
def generate(
    kind: Annotated[GeneratedKind, typer.Argument(metavar="KIND", help="room: a cluttered flight room.")],
    robots: Annotated[int, typer.Option(min=2, max=1000, help="Drones swapping formations.")] = 50,
    seed: Annotated[int, seed_option("Seed of the room.")] = 0,
    pillars: Annotated[int, typer.Option(min=0, max=1000, help="Pillars in the room.")] = 24,
    out_dir: Annotated[Path, typer.Option("--out", help="Folder for room.3dmap and room.yaml.")] = Path("."),
    quiet: Quiet = False,
) -> None:
    """A generated scenario: a 12 x 12 x 3 m Crazyflie room of pillars at 0.2 m cells with
    two formations swapping places (paretoswarm.generate), as a map and a scenario."""
    from ..generate import cluttered_room, write_scenario
    from ..output import check_output_dir

    check_output_dir(out_dir)
    sc = cluttered_room(robots, seed=seed, pillars=pillars)
    for path in write_scenario(sc, out_dir):
        say(f"wrote {path}")


@app.command()
def demo(quiet: Quiet = False) -> None:
    """Run the built-in example: the seed's doughnut, four drones through one hole.

    Prints the candidate paths and the plan, and writes ./paretoswarm-demo/plan.json, an
    animation (plan.gif) and an offline viewer (viewer.html)."""
    from ..demo import run_demo
    from .planning_cmds import fleet_line, paths_table, plan_table

    report = run_demo(Path("paretoswarm-demo"))
    sc = report.scenario
    say(f"scenario {report.scenario_file} on map {sc.world.source} ({' x '.join(map(str, sc.world.dims))} cells)")
    say(fleet_line(sc.fleet))
    say(lambda: paths_table(report.paths))
    say(lambda: plan_table(report.plan))
    for path, what in report.written:
        say(f"wrote {path}{what}")


@app.command()
def sweep(
    spec: Annotated[Path, typer.Argument(metavar="SPEC", help="sweep spec YAML")],
    output: Annotated[Path, typer.Option("-o", "--output", help="results folder (resumed if it has runs)")] = Path(
        "results"
    ),
    scheduler: Annotated[
        str | None, typer.Option(help="address of a running Dask scheduler, e.g. tcp://HOST:8786")
    ] = None,
    workers: Annotated[
        int | None, typer.Option(min=1, max=1024, help="local cluster: worker processes (default: one per core)")
    ] = None,
    serial: Annotated[
        bool, typer.Option("--serial", help="one run after another in one worker process, no Dask")
    ] = False,
    quiet: Quiet = False,
) -> None:
    """Run an experiment: every run of SPEC (instances x agents x solvers x seeds) in its
    own process with a hard time and memory limit, in parallel on Dask; each finished run
    is appended to OUTPUT/runs/ (Parquet), a rerun does only the missing ones.

    The spec's fields are in docs/sweeps.md (an example: bench/specs/scale.yaml)."""
    from ..sweep.progress import sweep_display
    from ..sweep.runner import sweep as run_sweep

    check_workers(workers)
    with sweep_display(state.err) as (on_start, on_done):
        outcome = run_sweep(spec, output, scheduler, workers, serial, on_start, on_done)
    counts = ", ".join(f"{n} {status}" for status, n in sorted(outcome.statuses.items())) or "nothing to do"
    say(
        f"{spec}: {outcome.total} runs, {outcome.skipped} already done, {len(outcome.rows)} run in "
        f"{outcome.wall_s:.1f} s ({counts}); wrote {output / 'table.parquet'}"
    )


#: Local worker processes per core at most: each run is a process of its own with a
#: memory limit, so more than a few per core only thrashes (1,024 on two cores leaked
#: semaphores and ran out of memory).
WORKERS_PER_CORE = 4


def check_workers(workers: int | None) -> None:
    import os

    cores = os.cpu_count() or 1
    if workers is not None and workers > WORKERS_PER_CORE * cores:
        raise typer.BadParameter(
            f"--workers {workers} is more than {WORKERS_PER_CORE} per core (this machine has {cores})"
        )


@app.command(name="sweep-report")
def sweep_report(
    results: Annotated[Path, typer.Argument(metavar="RESULTS", help="results folder of a sweep")],
    output: Annotated[Path, typer.Option("-o", "--output", help="folder for the plots and report.md")] = Path("report"),
    quiet: Quiet = False,
) -> None:
    """Plots of a sweep's results (success rate, runtime on a log scale, and sum of costs
    over its lower bound, each against the agent count per map and solver) and a Markdown
    table."""
    from ..sweep.report import write_report

    for path in write_report(results, output):
        say(f"wrote {path}")
