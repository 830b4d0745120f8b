"""Flying a refined flight under delays: each robot follows its own trajectory on its own
clock τ (time scaling: the path never changes, only how fast it is followed), and may move
τ past the start of a node only once every node ordered before it has ended — so a
delayed robot makes the others slow down or wait, never come closer (docs/flight.md).

Each tick a robot's clock rate approaches its target (the delay model's speed factor of the
straight run of cells it is in — drawn, with a stall, as it begins the run, as the
dependency graph's executor draws per leg — 0 while it stalls) at most ``RATE_CHANGE`` per second, and brakes so as to
stop at its limit (the earliest node start it must not pass yet). Under delays a robot's
clock passes its rests at once, as far as the order lets it: they were timed to wait for
others on time, the order does that waiting under delays, and a rest served on the clock
after a robot's own delay would add that delay to the wait (docs/flight.md). The moves of a
ring (robots that rotate in one step, each to near where the next one leaves) are flown
together: each robot waits at its ring move's start until all are there, then their clocks
run as one, the slowest setting the pace. The setpoint p(τ), with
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
from .flight import Flight

#: How fast (1/s) a robot's clock rate may change where its flight is at full speed:
#: braking from full speed takes 1/RATE_CHANGE s. Slower, it may change as much faster as
#: keeps the setpoint's extra acceleration, speed times rate change, as low (at rest at once).
RATE_CHANGE = 1.5
#: Metres per second below which a flight is at rest.
AT_REST = 1e-6
#: Ordered pairs evaluated at once when the executor starts (memory: this many rows of
#: the most pieces a robot has).
_CHUNK = 4096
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
    clock has reached the end of node na (arrays over every ordered pair, one pass a tick).
    A limit where b's flight is at rest (a leg's end, a hold's start after a stop) needs no
    braking: the flight stops there by itself."""

    def __init__(self, flight: Flight, stacked: _Stacked | None = None) -> None:
        edges = [(b, flight.nodes[b][nb][2], a, flight.nodes[a][na][3]) for (a, na), (b, nb) in flight.order]
        table = np.array(edges, dtype=float).reshape(-1, 4)
        self.after = table[:, 0].astype(int)
        self.start = table[:, 1]
        self.before = table[:, 2].astype(int)
        self.end = table[:, 3]
        self.robots = len(flight.names)
        stacked = stacked or _Stacked(flight)
        # in chunks: `at_rows` holds a row of every robot's piece ends per edge
        self.moving = np.zeros(len(edges), dtype=bool)
        for lo in range(0, len(edges), _CHUNK):
            rows, starts = self.after[lo : lo + _CHUNK], self.start[lo : lo + _CHUNK]
            self.moving[lo : lo + _CHUNK] = np.linalg.norm(stacked.at_rows(rows, starts)[1], axis=1) > AT_REST

    def both(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per robot the earliest node start it may not pass yet, and the earliest of those
        where its flight moves (the one to brake for); inf: none."""
        out, moving = np.full(self.robots, np.inf), np.full(self.robots, np.inf)
        unmet = tau[self.before] < self.end - 1e-9
        np.minimum.at(out, self.after[unmet], self.start[unmet])
        braked = unmet & self.moving
        np.minimum.at(moving, self.after[braked], self.start[braked])
        return out, moving


class _Rests:
    """Every robot's resting visits (holds of positive length: its position fixed while its
    clock runs through them; not the stay at the goal) as padded (start, end) arrays. They were timed to wait for
    others on time; under delays the order waits for them, so a robot's clock passes a rest
    at once, as far as the order lets it (a time scaling: its position does not change)."""

    def __init__(self, flight: Flight) -> None:
        rests = [
            [(s, e) for kind, _v, s, e, _box in nodes if kind == "hold" and 1e-9 < e - s < np.inf]
            for nodes in flight.nodes
        ]
        count = max(1, max(len(x) for x in rests))
        self.starts = np.full((len(rests), count), np.inf)
        self.ends = np.full((len(rests), count), -np.inf)
        for r, spans in enumerate(rests):
            for k, (start, end) in enumerate(spans):
                self.starts[r, k], self.ends[r, k] = start, end

    def skip(self, tau: np.ndarray, limit: np.ndarray) -> np.ndarray:
        """Clocks moved past the rest each is in, up to its limit."""
        inside = (self.starts <= tau[:, None]) & (tau[:, None] < self.ends)
        end = np.where(inside, self.ends, -np.inf).max(axis=1)
        return np.where(np.isfinite(end), np.maximum(tau, np.minimum(end, limit)), tau)


class _Rings:
    """The flight's rings as clock limits: a member may not begin its ring move before every
    member has reached the start of its own (they were timed to start at one instant), and
    inside it their clocks are one — the least of theirs — so each has flown the same share
    of its segment, as the plan's synchronized steps have them (docs/flight.md, "Robots that
    rotate")."""

    def __init__(self, flight: Flight) -> None:
        self.members: list[np.ndarray] = []
        self.starts: list[np.ndarray] = []
        self.ends: list[np.ndarray] = []
        for ring in flight.rings:
            robots, starts, ends = [], [], []
            for r, n in ring:
                nodes = flight.nodes[r]
                after = next(k for k in range(n + 1, len(nodes)) if nodes[k][0] == "hold")
                robots.append(r)
                starts.append(nodes[n][2])
                ends.append(nodes[after][2])
            self.members.append(np.array(robots, dtype=int))
            self.starts.append(np.array(starts))
            self.ends.append(np.array(ends))

    def _inside(self, tau: np.ndarray, g: int) -> tuple[bool, bool]:
        """Whether every member of ring g has reached its move, and whether some has not ended it."""
        at = tau[self.members[g]]
        return bool(np.all(at >= self.starts[g] - 1e-9)), bool(np.any(at < self.ends[g] - 1e-9))

    def hold(self, tau: np.ndarray, limit: np.ndarray) -> np.ndarray:
        """``limit`` with every member of a ring not all have reached held at its start."""
        out = limit.copy()
        for g, robots in enumerate(self.members):
            ready, _ = self._inside(tau, g)
            if not ready:
                waiting = tau[robots] < self.ends[g]
                out[robots[waiting]] = np.minimum(out[robots[waiting]], self.starts[g][waiting])
        return out

    def together(self, tau: np.ndarray, rate: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Clocks and rates with each ring under way at the least of its members'."""
        tau, rate = tau.copy(), rate.copy()
        for g, robots in enumerate(self.members):
            ready, flying = self._inside(tau, g)
            if ready and flying:
                share = np.clip(tau[robots] - self.starts[g], 0.0, None)
                tau[robots] = self.starts[g] + share.min()
                rate[robots] = rate[robots].min()
        return tau, rate


class _Stacked:
    """Every robot's pieces in padded arrays, evaluated for all robots at once (what
    `flight.evaluate` gives robot by robot: clamped to the flight's ends)."""

    def __init__(self, flight: Flight) -> None:
        count = max(len(p) for p in flight.pieces)
        n = len(flight.names)
        self.ends = np.full((n, count), np.inf)
        self.starts = np.zeros((n, count))
        self.durations = np.zeros((n, count))
        self.coeffs = np.zeros((n, count, 3, 8))
        self.last = np.array([len(p) - 1 for p in flight.pieces])
        for r, pieces in enumerate(flight.pieces):
            d = np.array([x for x, _ in pieces])
            self.durations[r, : len(d)] = d
            self.ends[r, : len(d)] = np.cumsum(d)
            self.starts[r, : len(d)] = np.cumsum(d) - d
            self.coeffs[r, : len(d)] = np.stack([c for _, c in pieces])
        self.rows = np.arange(n)

    def at(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions, velocities and accelerations (robots, 3) at clocks ``tau``."""
        return self.at_rows(self.rows, tau)

    def at_rows(self, rows: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """As `at`, of robot ``rows[i]`` at its clock ``tau[i]``."""
        idx = np.minimum((self.ends[rows] <= tau[:, None]).sum(axis=1), self.last[rows])
        local = np.clip(tau - self.starts[rows, idx], 0.0, self.durations[rows, idx])
        c = self.coeffs[rows, idx]
        powers = local[:, None] ** np.arange(8)[None, :]
        k = np.arange(8)
        pos = np.einsum("rak,rk->ra", c, powers)
        vel = np.einsum("rak,rk->ra", c[:, :, 1:] * k[1:], powers[:, :7])
        acc = np.einsum("rak,rk->ra", c[:, :, 2:] * (k[2:] * (k[2:] - 1)), powers[:, :6])
        return pos, vel, acc


def leg_starts(flight: Flight, r: int) -> np.ndarray:
    """Clock times where robot r begins a straight run of its cells (its first move, a move
    after a rest, a move that turns): where the delay model draws, as the dependency
    graph's executor draws once per leg it flies."""
    nodes = flight.nodes[r]
    holds = [n for n, node in enumerate(nodes) if node[0] == "hold"]
    out = [0.0]
    previous = None
    # a move runs from one hold to the next (in one node or several parts)
    for i, (h, nxt) in enumerate(zip(holds, holds[1:], strict=False)):
        before, after = nodes[h], nodes[nxt]
        direction = np.sign(np.round(np.subtract(after[4][0], before[4][0]), 9))
        rested = before[3] - before[2] > 1e-9
        if i > 0 and (rested or previous is None or not np.array_equal(direction, previous)):
            out.append(nodes[h + 1][2])
        previous = direction
    return np.array(out)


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
    stacked = _Stacked(flight)
    clocks = _Clocks(flight, stacked)
    rests = _Rests(flight)
    rings = _Rings(flight)
    arrival = np.array([flight.arrival(r) for r in range(n)])
    legs = [leg_starts(flight, r) for r in range(n)]
    leg_table = np.full((n, max(len(x) for x in legs)), np.inf)
    for r, x in enumerate(legs):
        leg_table[r, : len(x)] = x
    leg_of = np.zeros(n, dtype=int)
    factor = np.ones(n)
    stall_until = np.zeros(n)
    tau = np.zeros(n)
    rate = np.zeros(n)
    p, speed = stacked.at(tau)[0], np.zeros(n)
    v = np.zeros_like(p)
    goals = stacked.at(arrival)[0]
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
        # A robot beginning its next straight run draws new delays (in robot order).
        leg = (leg_table <= tau[:, None]).sum(axis=1) - 1
        if delays:
            for r in np.flatnonzero(leg > leg_of):
                factor[r], stall = delays.draw(rng)
                stall_until[r] = t + stall
        leg_of = np.maximum(leg_of, leg)
        limit, moving_limit = clocks.both(tau)
        # a ring move starts at rest: its start needs no braking
        limit = rings.hold(tau, limit)
        target = np.where(t < stall_until, 0.0, factor)
        # Brake to stop at a limit where the flight moves: rate² / (2 RATE_CHANGE) of clock
        # left at most; at one where it rests, the flight stops by itself.
        room = np.maximum(limit - tau, 0.0)
        cap = np.sqrt(2 * RATE_CHANGE * np.maximum(moving_limit - tau, 0.0))
        held = (cap < target) | (room <= 0.0)
        waits += int(np.any(held & (tau < arrival)))
        target = np.minimum(target, cap)
        change = RATE_CHANGE * dt * np.minimum(v_lim / np.maximum(speed, AT_REST), 1.0 / (RATE_CHANGE * dt))
        rate = np.clip(target, rate - change, rate + change)
        rate = np.maximum(rate, 0.0)
        step = np.minimum(rate * dt, room)
        tau = np.minimum(tau + step, arrival)
        if delays:
            skipped = rests.skip(tau, limit)
            # at rest the setpoint's velocity is 0 whatever the rate: it may drop at once
            # to what braking for the limit allows from the new clock
            braked = np.sqrt(2 * RATE_CHANGE * np.maximum(moving_limit - skipped, 0.0))
            rate = np.where(skipped > tau, np.minimum(rate, braked), rate)
            tau = skipped
        tau, rate = rings.together(tau, rate)
        pos, vel, acc = stacked.at(tau)
        speed = np.linalg.norm(vel, axis=1)
        vel = vel * rate[:, None]
        acc = acc * (rate**2)[:, None]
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
