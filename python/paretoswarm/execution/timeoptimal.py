"""Time-optimal rest-to-rest motion along one straight leg, computed by ruckig (Berscheid &
Kröger, "Jerk-limited Real-time Trajectory Generation with Arbitrary Target States", RSS
2021) under speed, acceleration and jerk limits.

A leg is a straight run of cells along one axis (see `adg`), so it is one degree of
freedom: the distance flown along the leg. Each robot times its own legs between its
dependencies, instead of the fleet-wide step of `trajectory`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from ruckig import InputParameter, Result, Ruckig, Trajectory

from ..errors import InvalidInputError

#: jerk limit (m/s³) of the default limits: the Crazyflie's high-level commander plans
#: degree-7 pieces whose jerk stays well below this at 1 m/s and 2 m/s².
DEFAULT_JERK = 10.0


@dataclass(frozen=True)
class Profile:
    """Distance (m), velocity and acceleration along a leg as functions of time."""

    distance: float
    duration: float
    trajectory: Trajectory | None

    def at(self, t: float) -> tuple[float, float, float]:
        if self.trajectory is None or t >= self.duration:
            return (self.distance, 0.0, 0.0)
        if t <= 0:
            return (0.0, 0.0, 0.0)
        p, v, a = self.trajectory.at_time(t)
        return (p[0], v[0], a[0])

    def sample(self, t: np.ndarray) -> np.ndarray:
        """Distance at the times ``t`` (seconds)."""
        return np.array([self.at(float(x))[0] for x in np.atleast_1d(t)])


@lru_cache(maxsize=4096)
def leg_profile(distance: float, v_max: float, a_max: float, j_max: float) -> Profile:
    """The time-optimal rest-to-rest profile over ``distance`` metres (cached: legs of a grid
    come in few lengths)."""
    if not all(math.isfinite(x) and x > 0 for x in (v_max, a_max, j_max)):
        raise InvalidInputError(f"limits must be positive, got {v_max}, {a_max}, {j_max}")
    if distance <= 0:
        return Profile(0.0, 0.0, None)
    otg = Ruckig(1)
    inp = InputParameter(1)
    inp.current_position, inp.current_velocity, inp.current_acceleration = [0.0], [0.0], [0.0]
    inp.target_position, inp.target_velocity, inp.target_acceleration = [distance], [0.0], [0.0]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [v_max], [a_max], [j_max]
    traj = Trajectory(1)
    result = otg.calculate(inp, traj)
    if result not in (Result.Working, Result.Finished):
        raise InvalidInputError(f"ruckig found no profile for a {distance} m leg ({result})")
    return Profile(distance, float(traj.duration), traj)
