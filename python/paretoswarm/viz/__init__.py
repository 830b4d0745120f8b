"""Pictures of plans: animations (`render`), coordination-space figures
(`coordspace`) and the offline HTML viewers of a plan (`viewer`) and of a Pareto front
(`front_viewer`). matplotlib runs with its Agg backend, so nothing here needs a display.

The names below are imported when first used (PEP 562): ``view`` does not import the
animation and figure modules, nor they the viewer's."""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import lazy_attributes

if TYPE_CHECKING:
    from .coordspace import coordspace_figure, coordspace_figure_3d
    from .front_viewer import write_front_viewer
    from .paths_plot import plot_candidate_paths
    from .render import RenderReport, render_plan
    from .viewer import write_viewer

_WHERE = {
    "RenderReport": ".render",
    "coordspace_figure": ".coordspace",
    "coordspace_figure_3d": ".coordspace",
    "plot_candidate_paths": ".paths_plot",
    "render_plan": ".render",
    "write_front_viewer": ".front_viewer",
    "write_viewer": ".viewer",
}

__all__ = [
    "RenderReport",
    "coordspace_figure",
    "coordspace_figure_3d",
    "plot_candidate_paths",
    "render_plan",
    "write_front_viewer",
    "write_viewer",
]


__getattr__, __dir__ = lazy_attributes(__name__, _WHERE, globals())
