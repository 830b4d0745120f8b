"""The refined flight: per robot its degree-7 pieces (the Crazyflie's ``poly4d``: a duration
and 8 coefficients per axis, lowest degree first, in the piece's own seconds; yaw is 0),
the certificate, the order of the regions it keeps, and the file format
``paretoswarm.flight/1``.

Units: metres and seconds. Clearance is in envelope units: the envelope radii grown by the
margin; below 1 two envelopes intersect.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._core import CLEARANCE_RESOLUTION, Grid, flight_clearance, refine_flight
from ..budget import Deadline, interruptible
from ..errors import FormatError, InvalidInputError, ParetoswarmError
from ..fleet import UPLOAD_PIECES
from ..jsonfast import collector_paused
from ..plan import Plan, parse_json

FLIGHT_FORMAT = "paretoswarm.flight/1"


@dataclass(frozen=True)
class Certificate:
    """No two robots come closer than ``lower`` envelope units (certified); robots ``pair``
    are ``upper`` apart at ``time`` s (attained). ``required`` is what the refinement had
    to keep: 1, or the plan's own clearance ``plan`` less the certificate's resolution
    (1e-4) where that is less (a ring flies as close as the plan)."""

    lower: float
    upper: float
    pair: tuple[str, str]
    time: float
    required: float
    plan: float
    method: str = "bernstein branch and bound"

    @property
    def holds(self) -> bool:
        return self.lower >= self.required - 1e-6


@dataclass(frozen=True)
class Upload:
    """Times [start, end] (s) flown as one upload; ``pieces[r]`` robot r's pieces;
    ``at_rest``: every drone rests at both ends."""

    start: float
    end: float
    pieces: list[list[tuple[float, np.ndarray]]]
    at_rest: bool


@dataclass(frozen=True)
class Flight:
    """Robots ``names`` fly ``pieces[r]`` (duration s, coefficients (3, 8)) back to back from
    time 0. ``nodes[r]``: (kind, visit, start, end, (lo, hi)) of robot r's holds and moves;
    ``order``: ((robot, node), (robot, node)) — the second may start only once the first
    has ended (what a delayed robot's followers wait for); ``rings``: per ring the first
    node (robot, node) of each of its moves — moves of the plan that rotate in one step,
    flown together on one clock and not ordered among themselves (docs/flight.md,
    "Robots that rotate")."""

    names: list[str]
    pieces: list[list[tuple[float, np.ndarray]]]
    nodes: list[list[tuple]]
    order: list[tuple[tuple[int, int], tuple[int, int]]]
    certificate: Certificate
    #: the envelope kept (the body grown by twice the margin), metres x/y and z
    radii: tuple[float, float]
    #: metres each robot may be off its trajectory (the fleet's margin)
    margin: float
    limits: tuple[float, float, float]
    smoothed: list[bool]
    stats: dict = field(default_factory=dict)
    rings: list[list[tuple[int, int]]] = field(default_factory=list)

    @property
    def duration(self) -> float:
        """Seconds until the last robot is home."""
        return max((sum(d for d, _ in p) for p in self.pieces), default=0.0)

    def arrival(self, r: int) -> float:
        return sum(d for d, _ in self.pieces[r])

    def sample(self, t) -> np.ndarray:
        """Positions (robots, len(t), 3) at times ``t`` (s); a scalar gives (robots, 3)."""
        scalar = np.ndim(t) == 0
        times = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.stack([evaluate(p, times) for p in self.pieces])
        return out[:, 0, :] if scalar else out

    def passing_orders(self) -> list[tuple[str, int, str, int]]:
        """(first robot, its node, then robot, its node) for every ordered pair."""
        return [(self.names[a], na, self.names[b], nb) for (a, na), (b, nb) in self.order]

    def uploads(self, limit: int = UPLOAD_PIECES) -> list[Upload]:
        """The flight in uploads of at most ``limit`` pieces per drone, cut at instants where
        every drone rests where there is one, else at an instant where the drones fly on
        (the pieces there are split exactly; the next upload must start on time, which is
        safe: a late start is a stop along the same path, see docs/flight.md)."""
        if limit < 1:
            raise InvalidInputError(f"an upload holds at least one piece, got {limit}")
        bounds = [[0.0, *np.cumsum([d for d, _ in p])] for p in self.pieces]
        rests = _rest_instants(self)
        cuts, start = [0.0], 0.0
        while True:
            latest = min(_latest_end(b, start, limit) for b in bounds)
            if latest >= self.duration - 1e-12:
                break
            calm = [t for t in rests if start < t <= latest]
            cut = max(calm) if calm else latest
            if cut <= start + 1e-12:
                raise InvalidInputError("a piece cannot be split into uploads")
            cuts.append(cut)
            start = cut
        cuts.append(self.duration)
        out = []
        for t0, t1 in zip(cuts, cuts[1:], strict=False):
            out.append(
                Upload(t0, t1, [_window(p, t0, t1) for p in self.pieces], _all_rest(rests, t0) and _all_rest(rests, t1))
            )
        return out

    def to_json(self) -> dict:
        with collector_paused():  # hundreds of thousands of small containers, no cycle
            return self._json()

    def _json(self) -> dict:
        c = self.certificate
        return {
            "format": FLIGHT_FORMAT,
            "radii": list(self.radii),
            "margin": self.margin,
            "limits": {"v_max": self.limits[0], "a_max": self.limits[1], "j_max": self.limits[2]},
            "certificate": {
                "lower": c.lower,
                "upper": c.upper,
                "pair": list(c.pair),
                "time": c.time,
                "required": c.required,
                "plan": c.plan,
                "method": c.method,
            },
            "stats": self.stats,
            "order": [[a, na, b, nb] for (a, na), (b, nb) in self.order],
            "rings": [[[r, n] for r, n in ring] for ring in self.rings],
            "robots": [
                {
                    "name": name,
                    "smoothed": self.smoothed[r],
                    "pieces": [
                        {"duration": d, "x": list(c[0]), "y": list(c[1]), "z": list(c[2])} for d, c in self.pieces[r]
                    ],
                    "nodes": [
                        {
                            "kind": k,
                            "visit": v,
                            "start": s,
                            "end": None if math.isinf(e) else e,
                            "lo": list(lo),
                            "hi": list(hi),
                        }
                        for k, v, s, e, (lo, hi) in self.nodes[r]
                    ],
                }
                for r, name in enumerate(self.names)
            ],
        }

    def save(self, path: str | Path) -> Path:
        from ..output import atomic_write

        return atomic_write(Path(path), json.dumps(self.to_json(), allow_nan=False) + "\n")

    @staticmethod
    def from_json(data, source: str = "<flight>") -> Flight:
        return _Reader(source).flight(data)

    @staticmethod
    def load(path: str | Path) -> Flight:
        from ..plan import read_plan_bytes

        path = Path(path)
        return Flight.from_json(parse_json(read_plan_bytes(path, "flight"), str(path)), str(path))


def evaluate(pieces: list[tuple[float, np.ndarray]], t: np.ndarray, derivative: int = 0) -> np.ndarray:
    """Positions (or their ``derivative``-th time derivative), shape (len(t), 3), of pieces
    flown back to back from 0, at rest before and after."""
    t = np.asarray(t, dtype=float)
    ends = np.cumsum([d for d, _ in pieces])
    starts = ends - np.array([d for d, _ in pieces])
    idx = np.minimum(np.searchsorted(ends, t, side="right"), len(pieces) - 1)
    out = np.zeros((len(t), 3))
    for i in np.unique(idx):
        sel = idx == i
        d, c = pieces[i]
        tau = np.clip(t[sel] - starts[i], 0, d)
        coeffs = c
        for _ in range(derivative):
            coeffs = coeffs[:, 1:] * np.arange(1, coeffs.shape[1])[None, :]
        out[sel] = np.stack([np.polynomial.polynomial.polyval(tau, coeffs[a]) for a in range(3)], axis=1)
        if derivative:
            out[sel & False] = 0.0
    if derivative:
        out[(t < 0) | (t > ends[-1])] = 0.0
    return out


def refine(
    plan: Plan,
    blocked: np.ndarray,
    *,
    deadline: Deadline | None = None,
    max_level: int = 4,
    tight_trains: bool = True,
) -> Flight:
    """The certified smooth flight of ``plan`` on the map ``blocked`` (bool array [x, y, z]),
    for the plan's own fleet: every pair keeps at least 1 unit of the body grown by twice
    the margin (`paretoswarm.fleet.Fleet.grown`) at every instant, or the plan's own
    clearance (less the certificate's resolution, 1e-4) where the plan comes closer;
    centres keep the margin from walls; the fleet's speed, acceleration and jerk limits
    hold everywhere.

    ``deadline``: the command's (`paretoswarm.budget.Deadline`; None: no limit); at the limit,
    or on a Ctrl-C (which cancels it; ``stats["stopped"]`` then says ``cancelled``), robots
    not yet refined fly their cells rest to rest. ``max_level`` bounds how far
    corridors reach into free space (0 segments .. 4 a free cell more): the first tries
    reach half a cell (2; the doughnut flies 14.5 s under delays with it, 17.1 s with a
    quarter), small problems then try ``max_level`` too (oval20's six drones plan 18.85 s
    at 4, 22.85 s at 2) and keep the quicker flight; ``tight_trains``
    keeps robots that follow each other as close as the plan has them."""
    blocked = np.asarray(blocked, dtype=bool)
    if blocked.ndim == 2:
        blocked = blocked[:, :, None]
    fleet = plan.fleet
    grown = fleet.grown
    margin = fleet.margin.total
    limits = (fleet.dynamics.speed, fleet.dynamics.acceleration, fleet.dynamics.jerk)
    grid = Grid(tuple(int(d) for d in blocked.shape), np.asfortranarray(blocked).tobytes(order="F"))
    wall = max(margin, 0.02 * min(plan.cell_size))
    names = [r.name for r in plan.robots]
    # the collector paused: the result is hundreds of thousands of small containers (a
    # room of 500 drones spent a seventh of its refinement collecting them) and no cycle
    stop = (deadline or Deadline.never()).stop
    with collector_paused():
        try:
            # on an interrupt the core returns the flight refined so far (stats: cancelled)
            out = interruptible(
                lambda: refine_flight(
                    grid,
                    list(map(float, plan.cell_size)),
                    list(map(float, plan.origin)),
                    [[list(c) for c in r.schedule] for r in plan.robots],
                    list(grown),
                    wall,
                    *limits,
                    max_level=max_level,
                    tight_trains=tight_trains,
                    stop=stop,
                ),
                stop,
                "paretoswarm-refine",
            )
        except ParetoswarmError as e:  # the core's one-line messages, robots by name
            e.args = (with_names(str(e), names),)
            raise
        c = out["clearance"]
        certificate = Certificate(
            c["lower"],
            c["upper"],
            (names[c["pair"][0]], names[c["pair"][1]]),
            c["time"],
            out["required"],
            out["plan_clearance"],
        )
        robots = out["robots"]
        stats = dict(out["stats"])
        stats["bounds"] = {k: b[0] for k, b in zip(("v", "a", "j"), out["bounds"], strict=True)}
        return Flight(
            names,
            [[(d, np.array(cf)) for d, cf in r["pieces"]] for r in robots],
            [[(n["kind"], n["visit"], n["start"], n["end"], n["region"]) for n in r["nodes"]] for r in robots],
            [tuple(map(tuple, e)) for e in out["order"]],
            certificate,
            grown,
            margin,
            limits,
            [r["smoothed"] for r in robots],
            stats,
            [[tuple(m) for m in ring] for ring in out["rings"]],
        )


_NUMBERED = re.compile(r"\b(robots?) (\d+(?:(?:, | and )\d+)*)")


def with_names(message: str, names: list[str]) -> str:
    """A message of the core, which numbers robots from 0 in the plan's order, with the
    robots' names."""

    def named(m: re.Match) -> str:
        numbers = re.split(r", | and ", m.group(2))
        return f"{m.group(1)} " + ", ".join(names[int(k)] if int(k) < len(names) else k for k in numbers)

    return _NUMBERED.sub(named, message)


def check_flight(
    pieces: list[list[tuple[float, np.ndarray]]], radii: tuple[float, float], tolerance: float = CLEARANCE_RESOLUTION
):
    """Certified least clearance of any trajectories (robots' pieces from time 0), envelope
    units of ``radii``: a dict with lower (certified), upper (attained), pair, time."""
    args = [(0.0, [(float(d), np.asarray(c, dtype=float).tolist()) for d, c in p]) for p in pieces]
    return flight_clearance(args, list(radii), tolerance)


def _latest_end(bounds: list[float], start: float, limit: int) -> float:
    """The latest time up to which the pieces from ``start`` number at most ``limit``."""
    first = int(np.searchsorted(bounds, start, side="right")) - 1
    return bounds[min(first + limit, len(bounds) - 1)] if first + limit < len(bounds) else math.inf


def _window(pieces, t0: float, t1: float) -> list[tuple[float, np.ndarray]]:
    """The pieces over [t0, t1], the two at the ends cut exactly (a Taylor shift)."""
    out, start = [], 0.0
    for d, c in pieces:
        a, b = max(start, t0), min(start + d, t1)
        if b > a + 1e-12 or (d == 0 and t0 <= start <= t1 and not out):
            out.append((b - a, _shifted(c, a - start)))
        start += d
    if not out:
        last = evaluate(pieces, np.array([t0]))[0]
        hold = np.zeros((3, 8))
        hold[:, 0] = last
        out.append((t1 - t0, hold))
    return out


def _shifted(c: np.ndarray, shift: float) -> np.ndarray:
    """Coefficients (3, 8) of p(t + shift) for p with coefficients ``c``: the binomial
    Taylor shift, coefficient j of the result Σ_{k≥j} C(k, j) shift^(k−j) c_k (one matrix
    product; composing numpy Polynomials took milliseconds a piece)."""
    c = np.asarray(c, dtype=float)
    if shift == 0:
        return c.copy()
    return c @ taylor_shift_matrix(shift, c.shape[-1]).T


_BINOMIALS = {n: np.array([[math.comb(k, j) for k in range(n)] for j in range(n)], dtype=float) for n in (8,)}


def taylor_shift_matrix(shift: float, n: int = 8) -> np.ndarray:
    """M (n, n) with M[j, k] = C(k, j) shift^(k−j) for k ≥ j: ``c @ M.T`` shifts power
    coefficients ``c`` (lowest degree first) by ``shift``."""
    if n not in _BINOMIALS:
        _BINOMIALS[n] = np.array([[math.comb(k, j) for k in range(n)] for j in range(n)], dtype=float)
    k = np.arange(n)
    power = k[None, :] - k[:, None]
    return np.where(power >= 0, _BINOMIALS[n] * float(shift) ** np.maximum(power, 0), 0.0)


def _rest_instants(flight: Flight) -> list[float]:
    """Instants where every robot holds still (in a hold node or home), sorted: the
    candidates are every hold's start and end; a robot holds at t when some span of its
    with s − 1e-9 ≤ t has e + 1e-9 ≥ t (the spans sorted by start, their ends' running
    maximum: one search per candidate instead of a scan of every span)."""
    spans = []
    for r, nodes in enumerate(flight.nodes):
        spans.append([(s, e) for kind, _v, s, e, _b in nodes if kind == "hold"] + [(flight.arrival(r), math.inf)])
    candidates = sorted({s for sp in spans for s, _ in sp} | {e for sp in spans for _, e in sp if math.isfinite(e)})
    times = np.array(candidates, dtype=float)
    resting = np.ones(len(times), dtype=bool)
    for sp in spans:
        ordered = sorted(sp)
        starts = np.array([s for s, _ in ordered]) - 1e-9
        reach = np.maximum.accumulate(np.array([e for _, e in ordered])) + 1e-9
        k = np.searchsorted(starts, times, side="right") - 1
        resting &= (k >= 0) & (reach[np.maximum(k, 0)] >= times)
    return [float(t) for t, ok in zip(times, resting, strict=True) if ok]


def _all_rest(rests: list[float], t: float) -> bool:
    return any(abs(t - x) <= 1e-9 for x in rests)


class _Reader:
    """Field-by-field reading of a flight document, one clear message per bad field."""

    def __init__(self, source: str):
        self.source = source

    def fail(self, problem: str):
        raise FormatError(self.source, None, problem)

    def get(self, data, key: str, where: str = ""):
        if not isinstance(data, dict):
            self.fail(f"{where or 'the document'} must be an object")
        if key not in data:
            self.fail(f"{where}missing field {key!r}")
        return data[key]

    def number(self, value, what: str, positive: bool = False, low: float | None = None) -> float:
        if type(value) not in (int, float) or not math.isfinite(value):
            self.fail(f"{what} must be a finite number, got {str(value)[:40]!r}")
        if positive and value <= 0:
            self.fail(f"{what} must be positive, got {value}")
        if low is not None and value < low:
            self.fail(f"{what} must be at least {low}, got {value}")
        return float(value)

    def numbers(self, value, n: int, what: str) -> list[float]:
        if not isinstance(value, list) or len(value) != n:
            self.fail(f"{what} must be a list of {n} numbers")
        return [self.number(v, f"{what}[{k}]") for k, v in enumerate(value)]

    def flight(self, data) -> Flight:
        if not isinstance(data, dict) or data.get("format") != FLIGHT_FORMAT:
            found = data.get("format") if isinstance(data, dict) else None
            self.fail(f"not a paretoswarm flight: format field is {str(found)[:40]!r}, expected {FLIGHT_FORMAT}")
        radii = self.numbers(self.get(data, "radii"), 2, "radii")
        if min(radii) <= 0:
            self.fail("radii must be positive")
        margin = self.number(self.get(data, "margin"), "margin", low=0.0)
        lim = self.get(data, "limits")
        limits = tuple(
            self.number(self.get(lim, k, "limits: "), f"limits.{k}", positive=True) for k in ("v_max", "a_max", "j_max")
        )
        robots = self.get(data, "robots")
        if not isinstance(robots, list) or not robots:
            self.fail("robots must be a non-empty list")
        names, pieces, nodes, smoothed = [], [], [], []
        for k, r in enumerate(robots):
            name = self.get(r, "name", f"robots[{k}]: ")
            if not isinstance(name, str) or not name:
                self.fail(f"robots[{k}].name must be a non-empty string")
            if name in names:
                self.fail(f"the robot name {name[:60]!r} is used twice")
            names.append(name)
            who = f"robot {name[:60]!r}"
            flag = self.get(r, "smoothed", f"{who}: ")
            if not isinstance(flag, bool):
                self.fail(f"{who}: smoothed must be true or false")
            smoothed.append(flag)
            ps = self.get(r, "pieces", f"{who}: ")
            if not isinstance(ps, list) or not ps:
                self.fail(f"{who}: pieces must be a non-empty list")
            pieces.append([self.piece(p, f"{who}: pieces[{i}]") for i, p in enumerate(ps)])
            ns = self.get(r, "nodes", f"{who}: ")
            if not isinstance(ns, list):
                self.fail(f"{who}: nodes must be a list")
            nodes.append([self.node(n, f"{who}: nodes[{i}]") for i, n in enumerate(ns)])
        order = []
        for i, e in enumerate(self.get(data, "order")):
            if not (isinstance(e, list) and len(e) == 4 and all(type(v) is int and v >= 0 for v in e)):
                self.fail(f"order[{i}] must be [robot, node, robot, node] of 4 integers")
            if e[0] >= len(names) or e[2] >= len(names) or e[1] >= len(nodes[e[0]]) or e[3] >= len(nodes[e[2]]):
                self.fail(f"order[{i}] names a robot or node the flight does not have")
            order.append(((e[0], e[1]), (e[2], e[3])))
        c = self.get(data, "certificate")
        pair = self.get(c, "pair", "certificate: ")
        if not (isinstance(pair, list) and len(pair) == 2 and all(p in names for p in pair)):
            self.fail("certificate.pair must name two robots of the flight")
        cert = Certificate(
            *(self.number(self.get(c, k, "certificate: "), f"certificate.{k}") for k in ("lower", "upper")),
            tuple(pair),
            self.number(self.get(c, "time", "certificate: "), "certificate.time"),
            *(self.number(self.get(c, k, "certificate: "), f"certificate.{k}") for k in ("required", "plan")),
            str(c.get("method", "bernstein branch and bound")),
        )
        stats = data.get("stats", {})
        if not isinstance(stats, dict):
            self.fail("stats must be an object")
        rings = self.rings(data.get("rings", []), nodes)
        return Flight(names, pieces, nodes, order, cert, tuple(radii), margin, limits, smoothed, stats, rings)

    def rings(self, data, nodes: list[list[tuple]]) -> list[list[tuple[int, int]]]:
        """Rings of moves flown together: each of two robots at least, every member a move
        node of its robot, all starting at one instant."""
        if not isinstance(data, list):
            self.fail("rings must be a list")
        out = []
        for i, ring in enumerate(data):
            if not isinstance(ring, list) or len(ring) < 2:
                self.fail(f"rings[{i}] must list two moves at least")
            members = []
            for m in ring:
                if not (isinstance(m, list) and len(m) == 2 and all(type(v) is int and v >= 0 for v in m)):
                    self.fail(f"rings[{i}] must be a list of [robot, node] pairs of integers")
                if m[0] >= len(nodes) or m[1] >= len(nodes[m[0]]) or nodes[m[0]][m[1]][0] != "move":
                    self.fail(f"rings[{i}] names a move node the flight does not have")
                if not any(n[0] == "hold" for n in nodes[m[0]][m[1] + 1 :]):
                    self.fail(f"rings[{i}] names a move no hold follows")
                members.append((m[0], m[1]))
            if len({r for r, _ in members}) != len(members):
                self.fail(f"rings[{i}] names a robot twice")
            starts = [nodes[r][n][2] for r, n in members]
            if max(starts) - min(starts) > 1e-6:
                self.fail(f"rings[{i}]: its moves do not start together")
            out.append(members)
        return out

    def piece(self, p, what: str) -> tuple[float, np.ndarray]:
        d = self.number(self.get(p, "duration", f"{what}: "), f"{what}.duration", low=0.0)
        return d, np.array([self.numbers(self.get(p, a, f"{what}: "), 8, f"{what}.{a}") for a in "xyz"])

    def node(self, n, what: str) -> tuple:
        kind = self.get(n, "kind", f"{what}: ")
        if kind not in ("hold", "move"):
            self.fail(f"{what}.kind must be hold or move, got {str(kind)[:40]!r}")
        visit = self.get(n, "visit", f"{what}: ")
        if type(visit) is not int or visit < 0:
            self.fail(f"{what}.visit must be an integer ≥ 0")
        start = self.number(self.get(n, "start", f"{what}: "), f"{what}.start")
        end = self.get(n, "end", f"{what}: ")
        end = math.inf if end is None else self.number(end, f"{what}.end")
        if end < start:
            self.fail(f"{what} ends before it starts")
        lo, hi = (
            self.numbers(self.get(n, "lo", f"{what}: "), 3, f"{what}.lo"),
            self.numbers(self.get(n, "hi", f"{what}: "), 3, f"{what}.hi"),
        )
        return (kind, visit, start, end, (tuple(lo), tuple(hi)))
