"""Pictures of plans: animations (`render`), coordination-space figures
(`coordspace`) and the offline HTML viewers of a plan (`viewer`) and of a Pareto front
(`front_viewer`). matplotlib runs with its Agg backend, so nothing here needs a display."""

from __future__ import annotations

from .coordspace import coordspace_figure, coordspace_figure_3d
from .front_viewer import write_front_viewer
from .paths_plot import plot_candidate_paths
from .render import RenderReport, render_plan
from .viewer import write_viewer

__all__ = [
    "RenderReport",
    "coordspace_figure",
    "coordspace_figure_3d",
    "plot_candidate_paths",
    "render_plan",
    "write_front_viewer",
    "write_viewer",
]
