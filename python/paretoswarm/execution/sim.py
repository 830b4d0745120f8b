"""Execution simulator: robots with simple dynamics fly a timed plan, with
position noise, and the run reports completion time, separation and intrusions.

Each robot is a double integrator whose acceleration and speed are clipped to what the
vehicle can do (`ACTUATOR_HEADROOM` times the plan's limits), driven by a critically damped
PD controller with the setpoint's velocity and acceleration fed forward (as the Crazyflie's
controllers use the full-state setpoints of its high-level commander), from its *measured*
position: the true position plus Gaussian noise (σ of the plan's localization system by
default, `paretoswarm.fleet.LOCALIZATION`), one fresh measurement per control tick. Two ways to fly:

- ``protocol`` (the seed's): the fleet advances when every robot's fresh measurement is
  within the tolerance of its waypoint (`WaypointProtocol`); each waypoint sent is flown as
  the commander's ``goTo`` of one synchronized step;
- ``trajectory``: the setpoint follows the synchronized trajectory in time (with its
  velocity fed forward), as the Crazyflie's high-level commander does;
- ``adg``: the action dependency graph (`adg_executor`): each robot's setpoint flies its
  next straight run of released moves with a time-optimal ruckig profile, replanned online
  when more of the run is released; a move is done when the setpoint has passed its end
  cell and the measured position is within the tolerance of it along the run.

A run completes when every robot has reported its goal reached: in ``trajectory`` and
``adg`` once its setpoint is at its goal (the trajectory's end, its last move done) and a
fresh measurement is within the tolerance of it, each robot on its own, as the protocol
takes each report.


Separation and intrusions are measured on the true positions at every tick.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInputError
from ..plan import Plan
from .protocol import WaypointProtocol
from .safety import Envelope, inside_obstacles
from .trajectory import Limits, profile_state, time_parametrize

#: The vehicle's acceleration and speed, as multiples of the plan's limits: the plan flies
#: well inside what a Crazyflie can do (its thrust is about twice its weight), which leaves
#: the controller room to correct errors while it follows a plan at its limits.
ACTUATOR_HEADROOM = 2.0


@dataclass(frozen=True)
class SimulationResult:
    completed: bool
    completion_time: float
    #: least distance (m) between any two robots, and the pair and time
    min_separation: float
    min_separation_pair: tuple[str, str]
    #: least scaled envelope clearance (below 1 intrudes)
    min_clearance: float
    #: (robot, robot, time, clearance) of every tick inside the envelope, first per pair
    intrusions: list[tuple[str, str, float, float]]
    advances: int
    mode: str
    #: (robot, first time) inside an obstacle cell (only when the map was given)
    obstacle_contacts: list[tuple[str, float]] = ()
    #: metres flown per robot
    distance: dict | None = None
    #: metres between a robot's true position and its setpoint (the controller's tracking
    #: error), over every tick and robot until completion: the 99.9th percentile and the most
    tracking_p999: float = 0.0
    tracking_max: float = 0.0


def noise_of(fleet, localization: str | None = None, noise: float | None = None) -> float:
    """σ (metres) to fly with: ``noise`` when given, else the named localization system's,
    else the one the fleet's margin assumes (0 without one)."""
    from ..fleet import LOCALIZATION

    if noise is not None:
        return float(noise)
    if localization is not None:
        if localization not in LOCALIZATION:
            raise InvalidInputError(
                f"unknown localization system {localization!r} (expected {', '.join(LOCALIZATION)})"
            )
        return LOCALIZATION[localization].noise
    return fleet.margin.noise


def default_tolerance(fleet) -> float:
    """Metres from a waypoint that count as reached: the fleet's margin (the error the plan
    leaves room for), at least 5 cm."""
    return max(0.05, fleet.margin.total)


def simulate(
    plan: Plan,
    mode: str = "protocol",
    noise: float | None = None,
    seed: int = 1,
    tolerance: float | None = None,
    limits: Limits | None = None,
    envelope: Envelope | None = None,
    dt: float = 0.01,
    gain: float = 8.0,
    blocked: np.ndarray | None = None,
) -> SimulationResult:
    """Fly ``plan`` in simulation; see the module text. ``gain`` is the PD controller's
    stiffness (1/s²); the damping is critical. With the map's ``blocked`` cells, robots
    whose true position enters an obstacle cell are reported too."""
    if mode not in ("protocol", "trajectory", "adg"):
        raise InvalidInputError(f"unknown simulation mode {mode!r} (expected protocol, trajectory or adg)")
    if noise is not None and noise < 0:
        raise InvalidInputError(f"the position noise must be at least 0 m, got {noise}")
    if dt <= 0:
        raise InvalidInputError(f"the time step must be positive, got {dt}")
    noise = noise_of(plan.fleet, None, noise)
    tolerance = default_tolerance(plan.fleet) if tolerance is None else tolerance
    limits = limits or Limits.of(plan.fleet)
    envelope = envelope or Envelope.body(plan.fleet)
    traj = time_parametrize(plan, limits)
    rng = np.random.default_rng(seed)
    names = traj.names
    n = len(names)
    p = traj.waypoints[:, 0, :].copy()
    v = np.zeros_like(p)
    protocol = WaypointProtocol(traj.waypoints, tolerance)
    protocol.send(0.0)
    goto = _GoTo(traj.waypoints[:, 0, :], traj.step)
    damping = 2 * np.sqrt(gain)
    horizon = 3 * traj.duration + 30.0
    tri = np.triu_indices(n, 1)
    best_sep, best_pair, best_clear = np.inf, ("", ""), np.inf
    intrusions: dict[tuple[int, int], tuple[float, float]] = {}
    t, completed = 0.0, False
    # Robots whose goal has been reported reached (trajectory, adg): latched per robot, as
    # the protocol latches each report. Asking for every robot's fresh measurement within
    # the tolerance at one and the same tick never happened for 30 robots under noise
    # (at σ 0.05 m and a 0.05 m tolerance a measurement is inside one tick in five, all 30
    # together one tick in 10^21), so runs that had flown their plans "did not complete".
    arrived = np.zeros(n, dtype=bool)
    deviations: list[np.ndarray] = []
    contacts: dict[int, float] = {}
    flown = np.zeros(n)
    cell, origin = np.asarray(plan.cell_size), np.asarray(plan.origin)
    online = _OnlineADG(plan, limits, tolerance) if mode == "adg" else None
    if online is not None:
        horizon = 3 * online.nominal + 30.0
    a_limit, v_limit = ACTUATOR_HEADROOM * limits.a_max, ACTUATOR_HEADROOM * limits.v_max
    while t <= horizon:
        measured = p + rng.normal(0.0, noise, p.shape) if noise > 0 else p.copy()
        if mode == "protocol":
            for r in range(n):
                if protocol.report(r, measured[r], t):
                    goto.send(protocol.setpoints(), t)
            completed = protocol.done
            target, feed, accel = goto.state(t)
        elif mode == "adg":
            target, feed, accel = online.tick(t, measured)
            ex = online.executor
            arrived |= (ex.at == ex.count) & _near(measured, online.goals, tolerance)
            completed = bool(arrived.all())
        else:
            target, feed, accel = traj.state(min(t, traj.duration))
            if t >= traj.duration:
                arrived |= _near(measured, traj.waypoints[:, -1, :], tolerance)
            completed = bool(arrived.all())
        if completed:
            break
        deviations.append(np.linalg.norm(p - target, axis=1))
        a = accel + gain * (target - measured) + damping * (feed - v)
        a *= np.minimum(1.0, a_limit / np.maximum(np.linalg.norm(a, axis=1), 1e-12))[:, None]
        v = v + a * dt
        v *= np.minimum(1.0, v_limit / np.maximum(np.linalg.norm(v, axis=1), 1e-12))[:, None]
        p = p + v * dt
        flown += np.linalg.norm(v, axis=1) * dt
        t += dt
        if blocked is not None:
            for r in np.flatnonzero(inside_obstacles(p, blocked, cell, origin)):
                contacts.setdefault(int(r), t)
        if n > 1:
            d = p[:, None, :] - p[None, :, :]
            dist = np.linalg.norm(d, axis=2)[tri]
            clear = np.linalg.norm(d / envelope.radii, axis=2)[tri]
            k = int(np.argmin(dist))
            if dist[k] < best_sep:
                best_sep, best_pair = float(dist[k]), (names[tri[0][k]], names[tri[1][k]])
            best_clear = min(best_clear, float(clear.min()))
            for k in np.flatnonzero(clear < 1.0):
                pair = (int(tri[0][k]), int(tri[1][k]))
                intrusions.setdefault(pair, (t, float(clear[k])))
    tracking = np.concatenate(deviations) if deviations else np.zeros(1)
    return SimulationResult(
        completed=completed,
        completion_time=t,
        min_separation=float(best_sep),
        min_separation_pair=best_pair,
        min_clearance=float(best_clear),
        intrusions=[(names[a], names[b], tt, c) for (a, b), (tt, c) in sorted(intrusions.items(), key=lambda x: x[1])],
        advances=len(protocol.advances),
        mode=mode,
        obstacle_contacts=[(names[r], tt) for r, tt in sorted(contacts.items(), key=lambda x: x[1])],
        distance={names[r]: float(flown[r]) for r in range(n)},
        tracking_p999=float(np.percentile(tracking, 99.9)),
        tracking_max=float(tracking.max()),
    )


def _near(measured: np.ndarray, goals: np.ndarray, tolerance: float) -> np.ndarray:
    """Per robot: is the measurement within ``tolerance`` metres of its goal?"""
    return np.linalg.norm(measured - goals, axis=1) <= tolerance


class _GoTo:
    """The setpoints of the seed's protocol as a Crazyflie's high-level commander flies
    them: each waypoint sent starts a ``goTo`` of one synchronized step (the shared degree-7
    profile of `trajectory`) from the previous waypoint, for every robot at once — so the
    fleet's moves stay synchronized however long the fleet waited for its reports."""

    def __init__(self, start: np.ndarray, step: float) -> None:
        self.a = start.copy()
        self.b = start.copy()
        self.t0 = -np.inf
        self.step = step

    def send(self, waypoints: np.ndarray, now: float) -> None:
        self.a, self.b, self.t0 = self.b, waypoints.copy(), now

    def state(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        s, ds, dds = profile_state((t - self.t0) / self.step)
        d = self.b - self.a
        return self.a + d * s, d * (ds / self.step), d * (dds / self.step**2)


class _OnlineADG:
    """Setpoints of every robot under the dependency graph; see the module text."""

    def __init__(self, plan: Plan, limits: Limits, tolerance: float) -> None:
        from .adg import build_adg
        from .adg_executor import ADGExecutor
        from .delays import _nominal_adg_time

        self.adg = build_adg(plan)
        self.executor = ADGExecutor(self.adg)
        self.limits, self.j_max, self.tolerance = limits, limits.j_max, tolerance
        n = len(self.adg.names)
        self.legs: list = [None] * n
        self.goals = np.array([self.executor.position(r, int(self.executor.count[r])) for r in range(n)])
        self.rest = np.array([self.executor.position(r) for r in range(n)])
        self.nominal = _nominal_adg_time(self.adg, limits, limits.j_max)

    def _run_end(self, r: int, first: int, direction) -> int:
        ex, cells = self.executor, self.adg.cells[r]
        end = first
        while end < ex.count[r] and np.array_equal(cells[end + 1] - cells[end], direction) and ex.released(r, end):
            end += 1
        return end

    def tick(self, t: float, measured: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        from .delays import _ruckig

        ex = self.executor
        target, feed, accel = self.rest.copy(), np.zeros_like(self.rest), np.zeros_like(self.rest)
        for r in range(len(self.legs)):
            leg = self.legs[r]
            if leg is not None:  # moves passed: setpoint beyond the cell, measurement near it
                first, a, u, t0, traj, step = leg
                s = traj.at_time(min(t - t0, traj.duration))[0][0]
                progress = float((measured[r] - a) @ u)
                while ex.at[r] < leg_last(leg, ex, r) and s >= step * (ex.at[r] + 1 - first) - 1e-9:
                    if progress < step * (ex.at[r] + 1 - first) - self.tolerance:
                        break
                    ex.complete(r)
                end = leg_last(leg, ex, r)
                if ex.at[r] >= end:
                    self.rest[r] = a + u * step * (end - first)
                    self.legs[r] = None
        for r in range(len(self.legs)):
            leg = self.legs[r]
            k = int(ex.at[r])
            if leg is None:
                if k < ex.count[r] and ex.released(r, k):
                    cells = self.adg.cells[r]
                    direction = cells[k + 1] - cells[k]
                    end = self._run_end(r, k, direction)
                    a = ex.position(r, k)
                    b = ex.position(r, end)
                    step = float(np.linalg.norm(ex.position(r, k + 1) - a))
                    traj = _ruckig((0.0, 0.0, 0.0), float(np.linalg.norm(b - a)), self.limits, self.j_max, 1.0)
                    self.legs[r] = (k, a, (b - a) / np.linalg.norm(b - a), t, traj, step)
            else:
                first, a, u, t0, traj, step = leg
                last = leg_last(leg, ex, r)
                end = self._run_end(r, last, self.adg.cells[r][first + 1] - self.adg.cells[r][first])
                if end > last:
                    p, v, acc = traj.at_time(min(t - t0, traj.duration))
                    new = _ruckig((p[0], v[0], acc[0]), step * (end - first), self.limits, self.j_max, 1.0)
                    self.legs[r] = (first, a, u, t, new, step)
            leg = self.legs[r]
            if leg is not None:
                first, a, u, t0, traj, step = leg
                p, v, acc = traj.at_time(min(max(t - t0, 0.0), traj.duration))
                moving = t - t0 < traj.duration
                target[r], feed[r] = a + u * p[0], u * (v[0] if moving else 0.0)
                accel[r] = u * (acc[0] if moving else 0.0)
        return target, feed, accel


def leg_last(leg, ex, r) -> int:
    """The last visit of a leg (first visit plus its length in moves)."""
    first, _, _, _, traj, step = leg
    return int(round(traj.at_time(traj.duration)[0][0] / step)) + first
