"""The action dependency graph of a plan as JSON (format ``paretoswarm.adg/1``), for
executors outside this package (see `paretoswarm.execution.adg`).

Fields: ``cell_size`` and ``origin`` (metres; a cell's centre is origin + index · cell_size);
``conflict`` (``cell``: the same cell; ``envelope``: centres inside the ellipsoid of
``radii`` = [xy, z] metres); per robot its ``name``, visited ``cells`` (grid indices, waits
dropped; move k goes from cells[k] to cells[k + 1]), ``plan_start`` (the plan step each move
starts at) and ``first_move`` (the global number of its move 0); ``moves`` (how many);
``dependencies``: [before, after] pairs of global move numbers — move *after* may start only
when move *before* is finished (its robot reached the move's end cell). A robot's own moves
run in order; that order is not repeated in ``dependencies``.
"""

from __future__ import annotations

from pathlib import Path

from ..execution.adg import build_adg, check_acyclic
from ..output import atomic_write
from ..plan import Plan


def write_adg(plan: Plan, out: Path, margin: float = 0.0) -> list[Path]:
    """``adg.json`` under ``out``; refuses a plan whose graph has a cycle."""
    import json

    adg = build_adg(plan, margin)
    check_acyclic(adg)
    path = out / "adg.json"
    atomic_write(path, json.dumps(adg.to_json()) + "\n")
    return [path]
