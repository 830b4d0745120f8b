"""Flying a refined flight under delays: each robot follows its own trajectory on its own
clock τ (time scaling: the path never changes, only how fast it is followed), and may move
τ past the start of a node only once every node ordered before it has ended — so a
delayed robot makes the others slow down or wait, never come closer (docs/flight.md).

Each tick a robot's clock rate approaches its target (the delay model's speed factor of the
node it is in, 0 while it stalls) at most ``RATE_CHANGE`` per second, and brakes so as to
stop at its limit (the earliest node start it must not pass yet). The setpoint p(τ), with
velocity p'(τ)·τ̇ and acceleration p''(τ)·τ̇² fed forward, drives the simulator's robots:
double integrators under a critically damped PD controller on a noisy position reading
(`execution/sim.py`'s dynamics), clipped to the vehicle's limits. Separation is measured on
the true positions every tick, against the envelope without the margin.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..execution.delays import Delays
from ..execution.safety import inside_obstacles
from .flight import Flight, evaluate

#: How fast (1/s) a robot's clock rate may change: braking from full speed takes 1/RATE_CHANGE s.
RATE_CHANGE = 1.5
_DEFAULT_DELAYS = Delays()


@dataclass(frozen=True)
class FlightRun:
    completed: bool
    completion_time: float
    #: least scaled clearance of the true positions (below 1 intrudes), the pair and when
    min_clearance: float
    min_pair: tuple[str, str]
    intrusions: int  #: pairs that came inside the envelope
    waits: int  #: ticks some robot was held back by the order
    obstacle_contacts: int


class _Clocks:
    """The order as clock limits: robot b may not pass the start of node nb until robot a's
    clock has reached the end of node na."""

    def __init__(self, flight: Flight) -> None:
        self.flight = flight
        n = len(flight.names)
        self.into: list[list[tuple[float, int, float]]] = [[] for _ in range(n)]
        for (a, na), (b, nb) in flight.order:
            end = flight.nodes[a][na][3]
            self.into[b].append((flight.nodes[b][nb][2], a, end))
        for lst in self.into:
            lst.sort()

    def limits(self, tau: np.ndarray) -> np.ndarray:
        out = np.full(len(tau), np.inf)
        for b, lst in enumerate(self.into):
            for start, a, end in lst:
                if tau[a] < end - 1e-9:
                    out[b] = start
                    break
        return out


def fly(
    flight: Flight,
    delays: Delays | None = _DEFAULT_DELAYS,
    noise: float = 0.02,
    seed: int = 1,
    dt: float = 0.01,
    gain: float = 25.0,
    vehicle: tuple[float, float] | None = None,
    blocked: np.ndarray | None = None,
    cell_size=None,
    origin=None,
    tolerance: float = 0.15,
) -> FlightRun:
    """One execution of ``flight`` (see the module text). ``delays`` None flies on time;
    ``noise`` m is the position reading's σ (Lighthouse 0.02); ``vehicle`` (m/s, m/s²) the
    robots' own limits, by default those of the fastest delay factor (1.5× the flight's
    speed, 1.5²× its acceleration)."""
    rng = np.random.default_rng(seed)
    n = len(flight.names)
    v_lim, a_lim, _ = flight.limits
    high = delays.high if delays else 1.0
    vehicle = vehicle or (v_lim * high, a_lim * high**2)
    clocks = _Clocks(flight)
    arrival = np.array([flight.arrival(r) for r in range(n)])
    bounds = [np.array([s for _k, _v, s, _e, _b in nodes]) for nodes in flight.nodes]
    node_of = np.zeros(n, dtype=int)
    factor = np.ones(n)
    stall_until = np.zeros(n)
    tau = np.zeros(n)
    rate = np.zeros(n)
    p = np.stack([evaluate(flight.pieces[r], np.array([0.0]))[0] for r in range(n)])
    v = np.zeros_like(p)
    goals = np.stack([evaluate(flight.pieces[r], np.array([arrival[r]]))[0] for r in range(n)])
    body = (flight.radii[0] - 2 * flight.margin, flight.radii[1] - 2 * flight.margin)
    unit = np.array([body[0], body[0], body[1]])
    tri = np.triu_indices(n, 1)
    best, best_pair, hit, waits, contacts = np.inf, ("", ""), set(), 0, set()
    damping = 2 * np.sqrt(gain)
    t, horizon = 0.0, 4 * flight.duration + 30.0
    if delays:
        for r in range(n):
            factor[r], stall = delays.draw(rng)
            stall_until[r] = stall
    while t <= horizon:
        # Node changes draw new delays.
        for r in range(n):
            k = int(np.searchsorted(bounds[r], tau[r], side="right")) - 1
            if k > node_of[r] and delays:
                node_of[r] = k
                factor[r], stall = delays.draw(rng)
                stall_until[r] = t + stall
        limit = clocks.limits(tau)
        target = np.where(t < stall_until, 0.0, factor)
        # Brake to stop at the limit: rate² / (2 RATE_CHANGE) of clock left at most.
        room = np.maximum(limit - tau, 0.0)
        cap = np.sqrt(2 * RATE_CHANGE * room)
        held = cap < target
        waits += int(np.any(held & (tau < arrival)))
        target = np.minimum(target, cap)
        rate = np.clip(target, rate - RATE_CHANGE * dt, rate + RATE_CHANGE * dt)
        rate = np.maximum(rate, 0.0)
        step = np.minimum(rate * dt, room)
        accel_rate = (step / dt - rate) / dt if dt > 0 else 0.0
        tau = np.minimum(tau + step, arrival)
        pos = np.stack([evaluate(flight.pieces[r], tau[r : r + 1])[0] for r in range(n)])
        vel = np.stack([evaluate(flight.pieces[r], tau[r : r + 1], 1)[0] for r in range(n)]) * rate[:, None]
        acc = np.stack([evaluate(flight.pieces[r], tau[r : r + 1], 2)[0] for r in range(n)]) * (rate**2)[:, None]
        del accel_rate
        measured = p + rng.normal(0.0, noise, p.shape) if noise > 0 else p
        if np.all(tau >= arrival) and np.all(np.linalg.norm(measured - goals, axis=1) <= tolerance):
            break
        a = acc + gain * (pos - measured) + damping * (vel - v)
        a *= np.minimum(1.0, vehicle[1] / np.maximum(np.linalg.norm(a, axis=1), 1e-12))[:, None]
        v = v + a * dt
        v *= np.minimum(1.0, vehicle[0] / np.maximum(np.linalg.norm(v, axis=1), 1e-12))[:, None]
        p = p + v * dt
        t += dt
        if n > 1:
            d = (p[:, None, :] - p[None, :, :]) / unit
            clear = np.sqrt((d * d).sum(axis=2))[tri]
            k = int(np.argmin(clear))
            if clear[k] < best:
                best, best_pair = float(clear[k]), (flight.names[tri[0][k]], flight.names[tri[1][k]])
            for k in np.flatnonzero(clear < 1.0):
                hit.add((int(tri[0][k]), int(tri[1][k])))
        if blocked is not None:
            for r in np.flatnonzero(inside_obstacles(p, blocked, cell_size, origin)):
                contacts.add(int(r))
    completed = bool(np.all(tau >= arrival))
    return FlightRun(completed, t, best, best_pair, len(hit), waits, len(contacts))
