"""The built-in example (``paretoswarm demo``): the seed's doughnut, four drones through one
hole, planned with every default, written with an animation and an offline viewer."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .examples import example_path
from .formats import load_scenario
from .output import check_output_dir
from .plan import Plan
from .planning import CandidatePaths, candidate_paths, plan
from .scenario import Scenario


@dataclass(frozen=True)
class DemoReport:
    scenario_file: Path
    scenario: Scenario
    paths: CandidatePaths
    plan: Plan
    #: (file, what it is) in the order written
    written: list[tuple[Path, str]]


def run_demo(folder: Path) -> DemoReport:
    """Plan the doughnut into ``folder``: plan.json, plan.gif and viewer.html."""
    from .viz import render_plan, write_viewer

    folder.mkdir(exist_ok=True)
    check_output_dir(folder)
    scenario_file = example_path("doughnut.yaml")
    sc = load_scenario(scenario_file)
    found = candidate_paths(sc)
    p = plan(sc)
    written = [(p.save(folder / "plan.json"), " (validated)")]
    report = render_plan(p, sc.world.blocked, folder / "plan.gif")
    written.append((report.path, f" ({report.frames} frames)"))
    written.append((write_viewer(p, sc.world.blocked, folder / "viewer.html"), " (open it in a browser)"))
    return DemoReport(scenario_file, sc, found, p, written)
