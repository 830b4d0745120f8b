"""The seed's execution protocol (§4), transport-free: every robot is sent waypoint k, and
the fleet moves on to k + 1 only when every robot has reported a position within
``tolerance`` of waypoint k — a report measured after waypoint k was sent.

Used by the simulator and by the ROS 2 node. The original ROS 1 executor advanced early:
its setpoints aliased the measured positions, and it compared squared distances with its
tolerance. Here reports are copied, distances are Euclidean, and a report older than the
current waypoint never counts.
"""

from __future__ import annotations

import numpy as np

from ..errors import InvalidInputError


class WaypointProtocol:
    """``waypoints[r][k]``: robot r's k-th waypoint (metres)."""

    def __init__(self, waypoints: np.ndarray, tolerance: float = 0.15) -> None:
        w = np.array(waypoints, dtype=float)  # a copy: setpoints never alias reports
        if w.ndim != 3 or w.shape[2] != 3 or w.shape[1] == 0:
            raise InvalidInputError(f"waypoints must have shape (robots, steps, 3), got {w.shape}")
        if not tolerance > 0:
            raise InvalidInputError(f"the tolerance must be positive, got {tolerance}")
        self.waypoints = w
        self.tolerance = float(tolerance)
        self.k = 0
        self.sent_at = -np.inf
        self.reached = np.zeros(w.shape[0], dtype=bool)
        self.advances: list[float] = []

    @property
    def done(self) -> bool:
        return self.k == self.waypoints.shape[1] - 1 and bool(self.reached.all())

    def setpoints(self) -> np.ndarray:
        """Every robot's current waypoint (a copy)."""
        return self.waypoints[:, self.k, :].copy()

    def send(self, now: float) -> np.ndarray:
        """Mark the current waypoint as sent at ``now``; returns the setpoints."""
        self.sent_at = now
        return self.setpoints()

    def report(self, robot: int, position, stamp: float) -> bool:
        """A position report of ``robot`` measured at ``stamp``. Returns True when it
        completes waypoint k and the fleet advances (call `send` then)."""
        if stamp <= self.sent_at:
            return False  # measured before the waypoint was sent: says nothing about it
        distance = float(np.linalg.norm(np.asarray(position, dtype=float) - self.waypoints[robot, self.k]))
        if distance <= self.tolerance:
            self.reached[robot] = True  # it got there; it hovers there until the fleet moves on
        if self.reached.all() and self.k < self.waypoints.shape[1] - 1:
            self.k += 1
            self.reached[:] = False
            self.advances.append(stamp)
            return True
        return False
