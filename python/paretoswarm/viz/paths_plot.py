"""Candidate paths drawn as the seed's Figure 4: ``paretoswarm paths SCENARIO
--plot fig.png``. One panel per robot (the first four), its distinct alternatives under
the reuse penalty in distinct colours, the first (a shortest path) thickest, over the
obstacles (the room's ring left out) — from above for one-plane maps, in 3D otherwise.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..formats.thesis_map import without_ring
from ..output import atomic_path
from .backend import pyplot

MAX_PANELS = 4


def plot_candidate_paths(found, out: str | Path) -> tuple[Path, list[str]]:
    """Write the figure of ``found`` (the candidate paths of a scenario); returns it and notes."""
    plt = pyplot()
    world = found.scenario.world
    cell, origin = np.asarray(world.cell_size), np.asarray(world.origin)
    robots = found.scenario.robots[:MAX_PANELS]
    notes = []
    if len(found.scenario.robots) > MAX_PANELS:
        notes.append(f"{len(found.scenario.robots)} robots: the first {MAX_PANELS} are drawn")
    flat = world.dims[2] == 1
    fig = plt.figure(figsize=(4.5 * len(robots), 4.5), dpi=100)
    obstacles = origin + np.argwhere(without_ring(world.blocked)) * cell
    colours = plt.get_cmap("tab10")(np.arange(10))
    for panel, robot in enumerate(robots, start=1):
        ax = fig.add_subplot(1, len(robots), panel, **({} if flat else {"projection": "3d"}))
        coords = obstacles[:, :2].T if flat else obstacles.T
        ax.scatter(*coords, marker="s", s=12, c="#34495e", alpha=0.25 if flat else 0.12, lw=0)
        for k, path in enumerate(found.paths[robot.name]):
            xyz = origin + np.array(path, dtype=float) * cell
            width = 3.0 if k == 0 else 1.5
            ax.plot(
                *(xyz[:, :2].T if flat else xyz.T), color=colours[k % 10], lw=width, label=f"path {k} ({len(path) - 1})"
            )
        ax.set_title(f"{robot.name}: {len(found.paths[robot.name])} paths, p = {found.penalty:g}")
        ax.legend(fontsize=7, loc="upper left")
        if flat:
            ax.set_aspect("equal")
    out = Path(out)
    with atomic_path(out) as tmp:  # the folder must exist: one rule for every output
        fig.savefig(tmp, bbox_inches="tight")
    plt.close(fig)
    return out, notes
