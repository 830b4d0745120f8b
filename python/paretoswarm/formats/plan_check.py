"""Validating a plan file: read compactly (`plan_compact`), checked against the map it
names by the independent validator (`paretoswarm.validate`), the map's digest included."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from ..errors import FormatError
from ..plan import DIGEST_FORMATS, map_digest
from ..validate import validate_rows
from .plan_compact import read_compact_plan


@dataclass(frozen=True)
class FileReport:
    """What `validate_file` found: the plan's size and state, and its problems (none: valid)."""

    path: str
    format: str
    robots: int
    makespan: int
    interrupted: bool
    problems: list[str]
    #: things the user should know about a valid plan (e.g. an old plan without a digest)
    notes: list[str] = field(default_factory=list)


def validate_file(path: str | Path) -> FileReport:
    """Validate the plan file at ``path`` against the map it names, reading it compactly
    (module text). Raises `FormatError` for a file that is not valid JSON, names no map or
    whose map cannot be read, and `paretoswarm.plan.InvalidPlanError` (a `FormatError`)
    for one that is not a plan (its first bad field)."""

    compact = read_compact_plan(path)
    plan = compact.header
    if plan.map is None:
        raise FormatError(path, None, "the plan names no map to check it against")
    notes, problems = [], []
    if plan.map_sha256 is None:
        if compact.format in DIGEST_FORMATS:
            problems.append(
                f"map_sha256 is missing: a {compact.format} plan that names a map records its SHA-256 "
                "(this one was edited, or not written by paretoswarm)"
            )
        else:
            notes.append(f"a {compact.format} plan records no map digest: the map was not checked to be its own")
    from . import load_map

    world = load_map(plan.map)
    digest = map_digest(plan.map)
    if not problems:
        problems = validate_rows(plan, compact.robots, [r.schedule for r in compact.robots], world.blocked, digest)
    return FileReport(str(path), compact.format, len(compact.robots), plan.makespan, plan.interrupted, problems, notes)
