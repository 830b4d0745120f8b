"""Exports of a plan for the tools around it. Each exporter reads only the plan (its fleet
included) and, where it needs one, the map, and writes files into a folder; `EXPORTERS`
maps the command line's format names to them, `export_plan` runs one and says what it did."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from ..errors import InvalidInputError
from ..plan import Plan
from .adg import write_adg
from .cflib_script import write_cflib
from .crazyswarm2 import write_crazyswarm2
from .gazebo import write_gazebo
from .mapf import write_lacam, write_libmrp
from .rosbag import write_rosbag

EXPORTERS = {
    "adg": write_adg,
    "cflib": write_cflib,
    "crazyswarm2": write_crazyswarm2,
    "gazebo": write_gazebo,
    "lacam": write_lacam,
    "libmrp": write_libmrp,
    "rosbag": write_rosbag,
}
#: The formats that fly a 2D plan at a height (and take ``height``).
FLYING = ("cflib", "crazyswarm2", "rosbag")


@dataclass(frozen=True)
class ExportReport:
    """What an export wrote, and notes for the user (e.g. the height a 2D plan flies at)."""

    paths: list[Path]
    notes: list[str] = field(default_factory=list)


#: The formats that write a folder of files as one unit (swapped in whole).
WHOLE_FOLDERS = ("cflib", "crazyswarm2", "libmrp")


def check_export_target(fmt: str, out: Path) -> None:
    """Refuse, before any work, a folder ``fmt`` cannot write into (made when missing)."""
    from ..output import check_output_dir, check_output_folder

    if fmt in WHOLE_FOLDERS:
        check_output_folder(out)
    elif fmt == "rosbag":
        check_output_folder(Path(out) / "rosbag")
    else:
        check_output_dir(out)


def export_plan(fmt: str, plan: Plan, out: Path, height: float | None = None) -> ExportReport:
    """Write ``plan`` in format ``fmt`` into ``out``; ``height`` (metres) is where a 2D plan
    flies, refused for the formats that do not fly it."""
    if fmt not in EXPORTERS:
        raise InvalidInputError(f"unknown export format {fmt!r} (expected one of {', '.join(EXPORTERS)})")
    if height is not None and fmt not in FLYING:
        raise InvalidInputError(f"--height is where {', '.join(FLYING)} fly a 2D plan; {fmt} does not use it")
    if fmt in ("crazyswarm2", "cflib"):
        return _drone_export(fmt, plan, out, height)
    paths = EXPORTERS[fmt](plan, out, height=height) if fmt in FLYING else EXPORTERS[fmt](plan, out)
    return ExportReport(paths)


def _drone_export(fmt: str, plan: Plan, out: Path, height: float | None) -> ExportReport:
    from .flight import make_flight
    from .pieces import UPLOAD_PIECES

    flight = make_flight(plan, height=height)
    paths = EXPORTERS[fmt](plan, out, flight=flight)
    notes = []
    if flight.lift:
        notes.append(f"2D plan: flown at {plan.origin[2] + flight.lift:.2f} m (--height)")
    uploads = len(flight.uploads)
    notes.append(
        f"{flight.source}: {uploads} upload{'s' if uploads > 1 else ''} of at most {UPLOAD_PIECES} trajectory "
        "pieces per drone" + (" (flown back to back, each written while the one before flies)" if uploads > 1 else "")
    )
    return ExportReport(paths, notes)


__all__ = [
    "EXPORTERS",
    "ExportReport",
    "export_plan",
    "write_adg",
    "write_cflib",
    "write_crazyswarm2",
    "write_gazebo",
    "write_lacam",
    "write_libmrp",
    "write_rosbag",
]
