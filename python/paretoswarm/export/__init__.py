"""Exports of a plan for the tools around it (issue #4). Each exporter reads only the plan
(and, where it needs one, the map) and writes files into a directory; `EXPORTERS` maps the
CLI's format names to them."""

from __future__ import annotations

from .mapf import write_lacam, write_libmrp

EXPORTERS = {"lacam": write_lacam, "libmrp": write_libmrp}

__all__ = ["EXPORTERS", "write_lacam", "write_libmrp"]
