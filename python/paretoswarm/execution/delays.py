"""Executions under random delays, kinematic (robots follow their commanded motion exactly),
for three ways to fly a plan:

- ``protocol``: the seed's waypoint protocol — every robot flies one cell (a time-optimal
  rest-to-rest `timeoptimal` profile), the fleet moves on when all have arrived;
- ``trajectory``: the synchronized trajectories (`trajectory`), each drone on its own clock
  (started late by its stall, run at its speed factor, as a late broadcast and a
  mis-tracking drone do);
- ``adg``: the action dependency graph (`adg_executor`), each robot flying time-optimal
  legs as soon as its dependencies are done.

Delays: every move (every trajectory, for ``trajectory``) runs at a speed factor drawn from
[0.5, 1.5] and stalls first, with probability ``stall_probability``, for up to ``max_stall``
seconds. The result counts collisions (pairs inside the envelope: for ``adg`` checked
exactly on the cells every robot holds, see `adg`; for all three also on positions sampled
every ``sample_dt`` seconds) and whether the execution deadlocked.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

import numpy as np
from ruckig import InputParameter, Result, Ruckig, Trajectory

from ..plan import Plan
from .adg import ADG, build_adg, conflict_offsets
from .adg_executor import ADGExecutor
from .safety import Envelope
from .timeoptimal import leg_profile
from .trajectory import Limits, time_parametrize


@dataclass(frozen=True)
class Delays:
    """The random delay model (speed factors are uniform in [low, high])."""

    low: float = 0.5
    high: float = 1.5
    stall_probability: float = 0.1
    max_stall: float = 2.0

    def draw(self, rng: np.random.Generator) -> tuple[float, float]:
        """(speed factor, stall seconds) of one move."""
        factor = rng.uniform(self.low, self.high)
        stall = rng.uniform(0, self.max_stall) if rng.random() < self.stall_probability else 0.0
        return float(factor), float(stall)


@dataclass(frozen=True)
class DelayedRun:
    mode: str
    planned: float  #: seconds without delays
    executed: float  #: seconds until the last robot is home (inf on deadlock)
    collisions: int  #: pairs that came inside the envelope (sampled positions)
    held_conflicts: int  #: adg only: moments two robots held conflicting cells (exact)
    deadlock: bool


class Motion:
    """Piecewise motion of one robot: (t0, t1, positions-of-times) segments in time order."""

    def __init__(self, start: np.ndarray) -> None:
        self.start = np.asarray(start, dtype=float)
        self.segments: list[tuple[float, float, object]] = []
        self.end = self.start

    def add(self, t0: float, t1: float, fn, end: np.ndarray) -> None:
        self.segments.append((t0, t1, fn))
        self.end = np.asarray(end, dtype=float)

    def cut(self, t: float, end: np.ndarray) -> None:
        """End the last segment at ``t`` (it is replaced by a replanned one)."""
        t0, _, fn = self.segments[-1]
        self.segments[-1] = (t0, t, fn)
        self.end = np.asarray(end, dtype=float)

    @property
    def end_time(self) -> float:
        return self.segments[-1][1] if self.segments else 0.0

    def sample(self, times: np.ndarray) -> np.ndarray:
        out = np.repeat(self.start[None, :], len(times), axis=0)
        for t0, t1, fn in self.segments:
            inside = (times >= t0) & (times < t1)
            if inside.any():
                out[inside] = fn(times[inside])
            out[times >= t1] = fn(np.array([t1]))[0]
        out[times >= self.end_time] = self.end
        return out


def _straight(a, b, t0: float, duration: float, fraction):
    """Positions from a to b in ``duration`` seconds from ``t0``, ``fraction`` of τ ∈ [0, 1]."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return lambda t: a + (b - a) * np.asarray(fraction(np.clip((t - t0) / duration, 0, 1)))[:, None]


def _along(a, u, t0: float, traj):
    """Positions a + u·s(t − t0) of a ruckig trajectory s."""
    a, u = np.asarray(a, dtype=float), np.asarray(u, dtype=float)

    def fn(t):
        s = np.array([traj.at_time(min(max(x - t0, 0.0), traj.duration))[0][0] for x in np.atleast_1d(t)])
        return a + s[:, None] * u

    return fn


def _ruckig(state: tuple[float, float, float], target: float, limits: Limits, j_max: float, factor: float):
    """Time-optimal 1-DoF motion from (position, velocity, acceleration) to rest at
    ``target``, with the limits scaled by a speed factor (v·f, a·f², j·f³)."""
    otg, inp, traj = Ruckig(1), InputParameter(1), Trajectory(1)
    inp.current_position, inp.current_velocity, inp.current_acceleration = [state[0]], [state[1]], [state[2]]
    inp.target_position, inp.target_velocity, inp.target_acceleration = [target], [0.0], [0.0]
    inp.max_velocity = [limits.v_max * factor]
    inp.max_acceleration = [limits.a_max * factor**2]
    inp.max_jerk = [j_max * factor**3]
    result = otg.calculate(inp, traj)
    if result not in (Result.Working, Result.Finished):
        raise RuntimeError(f"ruckig: no profile ({result})")
    return traj


def _run_protocol(plan, rng, delays, limits, j_max):
    traj = time_parametrize(plan, limits)
    w = traj.waypoints
    motions = [Motion(w[r, 0]) for r in range(len(w))]
    t = planned = 0.0
    for k in range(w.shape[1] - 1):
        longest = nominal = 0.0
        for r in range(len(w)):
            d = float(np.linalg.norm(w[r, k + 1] - w[r, k]))
            if d == 0:
                continue
            factor, stall = delays.draw(rng)
            leg = _ruckig((0.0, 0.0, 0.0), d, limits, j_max, factor)
            u = (w[r, k + 1] - w[r, k]) / d
            motions[r].add(t + stall, t + stall + leg.duration, _along(w[r, k], u, t + stall, leg), w[r, k + 1])
            longest = max(longest, stall + leg.duration)
            nominal = max(nominal, leg_profile(d, limits.v_max, limits.a_max, j_max).duration)
        t += longest
        planned += nominal
    return motions, planned


def _run_trajectory(plan, rng, delays, limits):
    from .trajectory import profile

    traj = time_parametrize(plan, limits)
    w = traj.waypoints
    motions = [Motion(w[r, 0]) for r in range(len(w))]
    for r in range(len(w)):
        factor, stall = delays.draw(rng)
        step = traj.step / factor
        for k in range(w.shape[1] - 1):
            if not np.array_equal(w[r, k], w[r, k + 1]):
                t0 = stall + k * step
                motions[r].add(t0, t0 + step, _straight(w[r, k], w[r, k + 1], t0, step, profile), w[r, k + 1])
    return motions, traj.duration


class _Leg:
    """A robot's current straight leg: from visit ``first`` (position ``a``) along ``u``,
    to visit ``last``; ``traj`` started at ``t0``; ``factor`` its speed factor."""

    def __init__(self, first, last, a, u, t0, traj, factor):
        self.first, self.last, self.a, self.u, self.t0, self.traj, self.factor = first, last, a, u, t0, traj, factor

    def state(self, now: float) -> tuple[float, float, float]:
        p, v, acc = self.traj.at_time(min(max(now - self.t0, 0.0), self.traj.duration))
        return (p[0], v[0], acc[0])

    def passing_time(self, distance: float) -> float:
        """When the leg reaches ``distance`` metres from its first visit."""
        if distance >= self.traj.at_time(self.traj.duration)[0][0] - 1e-12:
            return self.t0 + self.traj.duration
        if distance <= self.traj.at_time(0.0)[0][0] + 1e-12:  # replanned just past it
            return self.t0
        at = self.traj.get_first_time_at_position(0, distance)
        return self.t0 + (at if at is not None else self.traj.duration)


def _run_adg(adg: ADG, rng, delays, limits, j_max, envelope):
    """Discrete-event run. An idle robot whose next move is released starts a leg to the
    furthest released cell of its straight run; when more of the run is released while it
    flies, ruckig replans from its current state to the new end (online, as on a robot).
    Every passed cell is an event that completes a move and may release others."""
    ex = ADGExecutor(adg)
    n = len(adg.names)
    cell = np.asarray(adg.cell_size, dtype=float)
    motions = [Motion(ex.position(r)) for r in range(n)]
    events: list[tuple[float, int, int, int]] = []  # (time, robot, visit reached, version)
    version = [0] * n
    legs: list[_Leg | None] = [None] * n
    waiting_on: dict[int, set[int]] = {}
    holder = _Holdings(adg, envelope)
    for r in range(n):
        holder.hold(r, adg.cells[r][0])

    def wait_for_blockers(r: int) -> None:
        for m in ex.blockers(r) if legs[r] is None else ex.deps[adg.move_offset[r] + legs[r].last]:
            if not ex.finished[m]:
                waiting_on.setdefault(int(m), set()).add(r)

    def run_end(r: int, first: int, direction: np.ndarray) -> int:
        """The furthest released visit straight on from ``first`` along ``direction``."""
        cells = adg.cells[r]
        end = first
        while end < ex.count[r] and np.array_equal(cells[end + 1] - cells[end], direction) and ex.released(r, end):
            end += 1
        return end

    def schedule(r: int, now: float) -> None:
        leg = legs[r]
        version[r] += 1
        step = float(np.abs((adg.cells[r][leg.first + 1] - adg.cells[r][leg.first]) * cell).sum())
        when = now
        for j in range(int(ex.at[r]) + 1, leg.last + 1):  # in order, whatever the rounding
            when = max(when, leg.passing_time(step * (j - leg.first)))
            heapq.heappush(events, (when, r, j, version[r]))

    def start(r: int, now: float) -> None:
        k = int(ex.at[r])
        if k >= ex.count[r]:
            return
        if not ex.released(r, k):
            wait_for_blockers(r)
            return
        end = run_end(r, k, adg.cells[r][k + 1] - adg.cells[r][k])
        a = ex.position(r, k)
        u = (ex.position(r, k + 1) - a) / np.linalg.norm(ex.position(r, k + 1) - a)
        factor, stall = delays.draw(rng)
        traj = _ruckig((0.0, 0.0, 0.0), float(np.linalg.norm(ex.position(r, end) - a)), limits, j_max, factor)
        legs[r] = _Leg(k, end, a, u, now + stall, traj, factor)
        motions[r].add(now + stall, now + stall + traj.duration, _along(a, u, now + stall, traj), ex.position(r, end))
        holder.hold(r, adg.cells[r][k + 1])
        schedule(r, now)
        if end < ex.count[r]:
            wait_for_blockers(r)

    def extend(r: int, now: float) -> None:
        leg = legs[r]
        end = run_end(r, leg.last, adg.cells[r][leg.first + 1] - adg.cells[r][leg.first])
        if end == leg.last:
            wait_for_blockers(r)
            return
        if now < leg.t0:  # still stalling: just plan the longer leg
            state = (0.0, 0.0, 0.0)
        else:
            state = leg.state(now)
            motions[r].cut(now, leg.a + leg.u * state[0])
        t0 = max(now, leg.t0)
        traj = _ruckig(state, float(np.linalg.norm(ex.position(r, end) - leg.a)), limits, j_max, leg.factor)
        legs[r] = _Leg(leg.first, end, leg.a, leg.u, t0, traj, leg.factor)
        if now < leg.t0:
            motions[r].segments.pop()
        motions[r].add(t0, t0 + traj.duration, _along(leg.a, leg.u, t0, traj), ex.position(r, end))
        schedule(r, now)
        if end < ex.count[r]:
            wait_for_blockers(r)

    for r in range(n):
        start(r, 0.0)
    while events:
        now, r, visit, v = heapq.heappop(events)
        if v != version[r]:
            continue
        holder.release(r, adg.cells[r][visit - 1])
        ex.complete(r)
        leg = legs[r]
        if visit < leg.last:
            holder.hold(r, adg.cells[r][visit + 1])
        else:
            legs[r] = None
        for other in sorted(waiting_on.pop(int(adg.move_offset[r] + visit - 1), ())):
            if legs[other] is None:
                start(other, now)
            elif ex.at[other] <= legs[other].last:
                extend(other, now)
        if legs[r] is None:
            start(r, now)
    return motions, holder.conflicts, not ex.done


def run_delayed(
    plan: Plan,
    mode: str,
    rng: np.random.Generator,
    delays: Delays | None = None,
    limits: Limits | None = None,
    envelope: Envelope | None = None,
    adg: ADG | None = None,
    sample_dt: float = 0.02,
    j_max: float | None = None,
) -> DelayedRun:
    """One execution of ``plan`` in ``mode`` under random delays; see the module text."""
    delays = delays or Delays()
    limits = limits or Limits.of(plan.fleet)
    j_max = limits.j_max if j_max is None else j_max
    envelope = envelope or Envelope.body(plan.fleet)
    if mode == "adg":
        adg = adg or build_adg(plan)
        motions, held, deadlock = _run_adg(adg, rng, delays, limits, j_max, envelope)
        planned = _nominal_adg_time(adg, limits, j_max)
    elif mode == "protocol":
        motions, planned = _run_protocol(plan, rng, delays, limits, j_max)
        held, deadlock = 0, False
    elif mode == "trajectory":
        motions, planned = _run_trajectory(plan, rng, delays, limits)
        held, deadlock = 0, False
    else:
        raise ValueError(f"unknown mode {mode!r}")
    horizon = max(m.end_time for m in motions)
    executed = float("inf") if deadlock else horizon
    collisions = _sampled_collisions(motions, horizon, envelope, sample_dt)
    return DelayedRun(mode, planned, executed, collisions, held, deadlock)


def _nominal_adg_time(adg: ADG, limits: Limits, j_max: float) -> float:
    """The ADG's execution time without delays (speed factor 1, no stalls)."""
    motions, *_ = _run_adg(adg, np.random.default_rng(0), Delays(1.0, 1.0, 0.0, 0.0), limits, j_max, None)
    return max(m.end_time for m in motions)


class _Holdings:
    """Which robot holds each cell, and a count of moments two robots held conflicting
    cells (the exact safety condition of `adg`)."""

    def __init__(self, adg: ADG, envelope: Envelope) -> None:
        self.offsets = [tuple(o) for o in conflict_offsets(adg.cell_size, adg.radii)]
        self.held: dict[tuple, list[int]] = {}
        self.conflicts = 0

    def hold(self, r: int, cell) -> None:
        cell = tuple(int(v) for v in cell)
        for o in self.offsets:
            other = (cell[0] + o[0], cell[1] + o[1], cell[2] + o[2])
            if any(x != r for x in self.held.get(other, ())):
                self.conflicts += 1
        self.held.setdefault(cell, []).append(r)

    def release(self, r: int, cell) -> None:
        cell = tuple(int(v) for v in cell)
        self.held[cell].remove(r)


def _sampled_collisions(motions: list[Motion], horizon: float, envelope: Envelope, dt: float) -> int:
    """Pairs whose sampled positions ever come inside the envelope."""
    n = len(motions)
    if n < 2:
        return 0
    times = np.arange(0.0, horizon + dt, dt)
    p = np.stack([m.sample(times) for m in motions])  # (n, T, 3)
    radii = envelope.radii
    hit = np.zeros((n, n), dtype=bool)
    for a in range(n - 1):
        d = (p[a + 1 :] - p[a][None]) / radii
        inside = np.any((d * d).sum(axis=2) < 1.0 - 1e-9, axis=1)
        hit[a, a + 1 :] = inside
    return int(hit.sum())
