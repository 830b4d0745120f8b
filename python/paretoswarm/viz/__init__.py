"""Pictures of plans (issue #5): animations (`render`) and coordination-space figures
(`coordspace`). matplotlib runs with its Agg backend, so nothing here needs a display."""

from __future__ import annotations

from .coordspace import coordspace_figure
from .render import RenderReport, render_plan

__all__ = ["RenderReport", "coordspace_figure", "render_plan"]
