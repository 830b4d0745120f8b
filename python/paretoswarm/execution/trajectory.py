"""From a plan's time steps to timed motion (seed §4).

Every plan step becomes one interval of ``step`` seconds, the same for all robots, so the
fleet stays synchronized as the seed's protocol requires: waypoint k (the cell of every
robot at plan time k, in metres) is reached at time k·step. Between two waypoints a robot
that moves follows the rest-to-rest polynomial

    s(τ) = 35τ⁴ − 84τ⁵ + 70τ⁶ − 20τ⁷,   τ = (t − k·step) / step ∈ [0, 1],

which starts and stops with zero velocity, acceleration and jerk (so the trajectory is C³
and each piece is of degree 7, the format of Crazyswarm2's uav_trajectories); a robot
that waits stays put. ``step`` is the least that keeps every move within the speed and
acceleration limits: the peak speed of s is 35/16 · d/step and its peak acceleration
84/(5√5) · d/step², for a move of length d (the largest cell size along a moved axis).

Because all robots share this profile, the displacement between two robots is linear in
s within a step — which makes the continuous-time safety check exact (`safety`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInputError
from ..plan import Plan

# Peak of s'(τ) at τ = 1/2, and of |s''(τ)| at τ = (5 ± √5)/10.
PEAK_SPEED = 35 / 16
PEAK_ACCELERATION = 84 / (5 * math.sqrt(5))
# Coefficients of s(τ), lowest degree first.
PROFILE = np.array([0, 0, 0, 0, 35, -84, 70, -20], dtype=float)


@dataclass(frozen=True)
class Limits:
    """Speed and acceleration limits. Defaults for a Crazyflie 2.x flown indoors with the
    high-level commander: 1.0 m/s and 2.0 m/s² (well inside what it can do, as the
    Crazyswarm examples fly)."""

    v_max: float = 1.0
    a_max: float = 2.0
    #: m/s³, for the time-optimal legs (ruckig)
    j_max: float = 10.0

    def __post_init__(self) -> None:
        values = (self.v_max, self.a_max, self.j_max)
        if not all(v > 0 and math.isfinite(v) for v in values):
            raise InvalidInputError(f"speed, acceleration and jerk limits must be positive, got {values}")

    @classmethod
    def of(cls, fleet) -> Limits:
        """The limits of a fleet model (`paretoswarm.fleet.Fleet`)."""
        d = fleet.dynamics
        return cls(d.speed, d.acceleration, d.jerk)


def profile(tau: np.ndarray | float) -> np.ndarray:
    """s(τ) for τ in [0, 1] (clipped outside)."""
    t = np.clip(np.asarray(tau, dtype=float), 0.0, 1.0)
    return np.polynomial.polynomial.polyval(t, PROFILE)


def profile_state(tau: float) -> tuple[float, float, float]:
    """s(τ), s'(τ) and s''(τ) (derivatives in τ); rest before 0 and after 1."""
    if tau <= 0.0:
        return 0.0, 0.0, 0.0
    if tau >= 1.0:
        return 1.0, 0.0, 0.0
    c = PROFILE
    s = np.polynomial.polynomial.polyval(tau, c)
    ds = np.polynomial.polynomial.polyval(tau, np.polynomial.polynomial.polyder(c))
    dds = np.polynomial.polynomial.polyval(tau, np.polynomial.polynomial.polyder(c, 2))
    return float(s), float(ds), float(dds)


def step_duration(distance: float, limits: Limits) -> float:
    """The shortest step in which a rest-to-rest move of ``distance`` metres stays within
    ``limits``."""
    return max(PEAK_SPEED * distance / limits.v_max, math.sqrt(PEAK_ACCELERATION * distance / limits.a_max))


@dataclass(frozen=True)
class Trajectories:
    """Timed waypoints of every robot: ``waypoints[r][k]`` is robot r's position (metres)
    at time ``k * step``; ``names`` in plan order."""

    names: list[str]
    step: float
    waypoints: np.ndarray  # (robots, makespan + 1, 3)
    limits: Limits

    @property
    def duration(self) -> float:
        return self.step * (self.waypoints.shape[1] - 1)

    @property
    def times(self) -> np.ndarray:
        return self.step * np.arange(self.waypoints.shape[1])

    def index(self, name: str) -> int:
        try:
            return self.names.index(name)
        except ValueError:
            raise InvalidInputError(f"no robot named {name!r} in the plan") from None

    def positions(self, t: np.ndarray | float) -> np.ndarray:
        """Positions of every robot at times ``t`` (seconds): shape (robots, len(t), 3)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        last = self.waypoints.shape[1] - 1
        k = np.clip(np.floor(t / self.step).astype(int), 0, max(last - 1, 0))
        s = profile(t / self.step - k)[None, :, None]
        a = self.waypoints[:, k, :]
        b = self.waypoints[:, np.minimum(k + 1, last), :]
        return a + (b - a) * s

    def state(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every robot's position, velocity and acceleration at time ``t`` (seconds):
        each of shape (robots, 3)."""
        last = self.waypoints.shape[1] - 1
        k = int(min(max(np.floor(t / self.step), 0), max(last - 1, 0)))
        s, ds, dds = profile_state(t / self.step - k)
        a = self.waypoints[:, k, :]
        d = self.waypoints[:, min(k + 1, last), :] - a
        return a + d * s, d * (ds / self.step), d * (dds / self.step**2)

    def pieces(self, name: str) -> list[tuple[float, np.ndarray]]:
        """Robot ``name``'s trajectory as (duration, coefficients) pieces: coefficients of
        shape (3, 8), x/y/z, lowest degree first, in the piece's own time from 0. A wait
        of several steps is one constant piece."""
        w = self.waypoints[self.index(name)]
        pieces: list[tuple[float, np.ndarray]] = []
        k = 0
        while k < len(w) - 1:
            if np.array_equal(w[k], w[k + 1]):
                end = k + 1
                while end < len(w) - 1 and np.array_equal(w[end], w[end + 1]):
                    end += 1
                coeffs = np.zeros((3, 8))
                coeffs[:, 0] = w[k]
                pieces.append(((end - k) * self.step, coeffs))
                k = end
                continue
            scale = self.step ** -np.arange(8)
            coeffs = w[k][:, None] * np.eye(1, 8)[0] + (w[k + 1] - w[k])[:, None] * (PROFILE * scale)[None, :]
            pieces.append((self.step, coeffs))
            k += 1
        return pieces


def time_parametrize(plan: Plan, limits: Limits | None = None, step: float | None = None) -> Trajectories:
    """Timed waypoints of ``plan`` in metres; ``step`` defaults to the shortest that keeps
    every move within ``limits`` (a longer one may be given, a shorter one is an error)."""
    limits = limits or Limits.of(plan.fleet)
    cell = np.asarray(plan.cell_size, dtype=float)
    origin = np.asarray(plan.origin, dtype=float)
    schedules = np.array([r.schedule for r in plan.robots], dtype=float)  # (robots, T + 1, 3)
    moved_axes = np.any(np.abs(np.diff(schedules, axis=1)) > 0, axis=(0, 1)) if schedules.shape[1] > 1 else None
    distance = float(np.max(cell[moved_axes])) if moved_axes is not None and moved_axes.any() else float(np.max(cell))
    shortest = step_duration(distance, limits)
    if step is None:
        step = shortest
    elif not (step >= shortest * (1 - 1e-9)):
        raise InvalidInputError(
            f"a step of {step:.3g} s is too short for {distance:.3g} m moves within "
            f"{limits.v_max} m/s and {limits.a_max} m/s^2 (at least {shortest:.3g} s)"
        )
    return Trajectories([r.name for r in plan.robots], float(step), origin + schedules * cell, limits)
