"""The one seam between the exports and the refined flight (docs/flight.md): what an
export uploads when the plan carries a refined flight. Every export (Crazyswarm2 and cflib
uploads of at most 31 pieces, rosbag poses, Gazebo) asks `refined_uploads` first and flies
the plan's own steps (`pieces.flight_segments`) only when it answers None."""

from __future__ import annotations

from ..plan import Plan
from ..refine.flight import FIRMWARE_PIECES, Upload


def refined_uploads(plan: Plan, limit: int = FIRMWARE_PIECES) -> list[Upload] | None:
    """The plan's refined flight cut into uploads of at most ``limit`` pieces per drone
    (each drone's pieces from the upload's start, ``poly4d`` coefficients), or None when
    the plan carries no flight."""
    from ..refine import flight_of

    flight = flight_of(plan)
    return None if flight is None else flight.uploads(limit)
