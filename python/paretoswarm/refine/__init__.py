"""Flight at hardware speed: a plan refined into smooth, certified degree-7 trajectories
(docs/flight.md).

    flight = refine(plan, world.blocked, deadline=Deadline(10))
    flight.certificate        # least clearance (envelope units), the pair and when, method
    flight.sample(2.5)        # every robot's position at 2.5 s
    flight.uploads()          # uploads of at most 15 pieces per drone (half the memory)
    fly(flight, seed=1)       # the PD simulator, delays and Lighthouse noise

The core (``paretoswarm._core.refine_flight``) orders the regions every robot flies
through as the plan orders them, flies each robot its time-optimal legs or, where quicker,
a smooth flight of a cone program (Clarabel), times them by longest paths over the order,
and certifies the result by Bernstein bounds. A plan carries its flight (`attach`,
`flight_of`, `certify`): docs/flight.md.
"""

from __future__ import annotations

from .carried import FlightCheck, attach, certify, flight_of, flight_reserve, flight_seconds
from .flight import FLIGHT_FORMAT, Certificate, Flight, Upload, check_flight, refine

__all__ = [
    "FLIGHT_FORMAT",
    "Certificate",
    "Flight",
    "FlightCheck",
    "Upload",
    "attach",
    "certify",
    "check_flight",
    "flight_of",
    "flight_reserve",
    "flight_seconds",
    "refine",
]
