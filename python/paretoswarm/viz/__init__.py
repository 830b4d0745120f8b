"""Pictures of plans (issue #5): animations (`render`). matplotlib runs with its Agg
backend, so nothing here needs a display."""

from __future__ import annotations

from .render import RenderReport, render_plan

__all__ = ["RenderReport", "render_plan"]
