"""Continuous-time safety of timed plans: the closest two robots come, against
a collision envelope.

The envelope is the axis-aligned ellipsoid of the displacement between two robots' centres,
radii (r_xy, r_xy, r_z): robots a and b intrude when

    ((x_a − x_b)² + (y_a − y_b)²) / r_xy² + (z_a − z_b)² / r_z² < 1,

the form Crazyswarm uses for inter-robot collision (defaults 0.15 m and 0.30 m, the latter
for downwash). The clearance of a pair is the least value over time of the square root of
that left-hand side: 1 touches the envelope, below 1 intrudes.

Exact, not sampled: within a step every robot follows the same profile s(τ) (see
`trajectory`), so the displacement is D₀ + s·ΔD for s ∈ [0, 1], and its scaled length is
minimal at a closed-form s (a quadratic). Only pairs whose cells are close at the start of
a step are examined (a robot moves at most one cell per step).
"""

from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass
from itertools import product

import numpy as np

from ..errors import InvalidInputError
from .trajectory import PROFILE, Trajectories


@dataclass(frozen=True)
class Envelope:
    """Collision envelope radii in metres (Crazyflie defaults)."""

    radius_xy: float = 0.15
    radius_z: float = 0.30

    def __post_init__(self) -> None:
        if not (self.radius_xy > 0 and self.radius_z > 0):
            raise InvalidInputError(f"envelope radii must be positive, got {self.radius_xy}, {self.radius_z}")

    @property
    def radii(self) -> np.ndarray:
        return np.array([self.radius_xy, self.radius_xy, self.radius_z])

    @classmethod
    def body(cls, fleet) -> Envelope:
        """The fleet's body: what a robot must never come inside (`paretoswarm.fleet`)."""
        return cls(fleet.body.radius_xy, fleet.body.radius_z)

    @classmethod
    def kept(cls, fleet) -> Envelope:
        """The body grown by the fleet's margin: what a plan keeps clear, so that tracking
        and localization errors within the margin never bring robots inside the body."""
        return cls(*fleet.grown)


@dataclass(frozen=True)
class Clearance:
    """The closest approach of robots ``a`` and ``b``: scaled clearance (below 1 is an
    intrusion), their distance in metres then, and when (seconds)."""

    a: str
    b: str
    clearance: float
    distance: float
    time: float

    @property
    def intrudes(self) -> bool:
        return self.clearance < 1.0 - 1e-9


def pair_clearances(traj: Trajectories, envelope: Envelope) -> list[Clearance]:
    """Closest approach of every pair that comes within twice the envelope (scaled
    clearance < 2), most critical first."""
    radii = envelope.radii
    w = traj.waypoints
    cells = _cell_size(w)
    # A pair closer than 2 envelopes at some point of a step is, at its start, within
    # 2·radius plus the two cells their moves may close.
    reach = np.ceil(2 * radii / cells).astype(int) + 2
    best: dict[tuple[int, int], tuple[float, float]] = {}
    for k in range(w.shape[1] - 1):
        for a, b in _near_pairs(w[:, k, :], cells, reach):
            d0 = (w[a, k] - w[b, k]) / radii
            dd = ((w[a, k + 1] - w[a, k]) - (w[b, k + 1] - w[b, k])) / radii
            s = _closest_s(d0, dd)
            value = float(np.linalg.norm(d0 + s * dd))
            if value < best.get((a, b), (math.inf, 0.0))[0]:
                best[(a, b)] = (value, traj.step * (k + _tau_of(s)))
    if w.shape[1] == 1:
        for a, b in _near_pairs(w[:, 0, :], cells, reach):
            best[(a, b)] = (float(np.linalg.norm((w[a, 0] - w[b, 0]) / radii)), 0.0)
    out = []
    for (a, b), (value, t) in best.items():
        if value < 2.0:
            pa, pb = traj.positions(t)[[a, b], 0, :]
            out.append(Clearance(traj.names[a], traj.names[b], value, float(np.linalg.norm(pa - pb)), t))
    return sorted(out, key=lambda c: (c.clearance, c.a, c.b))


def intrusions(traj: Trajectories, envelope: Envelope) -> list[Clearance]:
    """The pairs that come inside the envelope."""
    return [c for c in pair_clearances(traj, envelope) if c.intrudes]


def inside_obstacles(points: np.ndarray, blocked: np.ndarray, cell_size, origin) -> np.ndarray:
    """For points (metres, shape (n, 3)): True where the nearest cell is blocked or off the
    map — a robot touching a wall (the simulators' contact test)."""
    idx = np.rint((np.asarray(points) - np.asarray(origin)) / np.asarray(cell_size)).astype(int)
    shape = np.array(blocked.shape)
    off_map = ~np.all((idx >= 0) & (idx < shape), axis=1)
    return off_map | blocked[tuple(np.clip(idx, 0, shape - 1).T)]


def cell_model_is_safe(cell_size, envelope: Envelope, strict: bool = False) -> bool:
    """True when every plan of the cell model (or the strict model) on cells of this size
    keeps every pair outside the envelope, with the shared step profile.

    In the cell model the closest two robots come is one cell along an axis (neighbours,
    or one following the other) or, when one enters a cell the other leaves at a right
    angle, half a cell along each of two axes at mid-step. The strict model forbids the
    latter.
    """
    c = np.asarray(cell_size, dtype=float) / envelope.radii
    if np.any(c < 1.0 - 1e-12):
        return False
    if strict:
        return True
    return all((c[i] / 2) ** 2 + (c[j] / 2) ** 2 >= 1.0 - 1e-12 for i in range(3) for j in range(i + 1, 3))


def _cell_size(w: np.ndarray) -> np.ndarray:
    """The grid spacing of the waypoints per axis (1 where an axis never changes)."""
    steps = np.abs(np.diff(w, axis=1)).reshape(-1, 3)
    out = np.ones(3)
    for axis in range(3):
        moved = steps[:, axis][steps[:, axis] > 1e-12]
        if moved.size:
            out[axis] = float(moved.min())
    return out


def _near_pairs(points: np.ndarray, cells: np.ndarray, reach: np.ndarray):
    """Pairs (a < b) of robots within ``reach`` cells of each other per axis."""
    keys = np.round(points / cells).astype(int)
    buckets: dict[tuple[int, ...], list[int]] = defaultdict(list)
    for r, key in enumerate(map(tuple, keys)):
        buckets[key].append(r)
    for key, members in buckets.items():
        for offset in product(*(range(-int(x), int(x) + 1) for x in reach)):
            other = tuple(int(k + o) for k, o in zip(key, offset, strict=True))
            for a in members:
                for b in buckets.get(other, ()):
                    if a < b:
                        yield a, b


def _closest_s(d0: np.ndarray, dd: np.ndarray) -> float:
    """argmin over s in [0, 1] of |d0 + s·dd|."""
    denominator = float(dd @ dd)
    if denominator == 0.0:
        return 0.0
    return min(1.0, max(0.0, -float(d0 @ dd) / denominator))


def _tau_of(s: float) -> float:
    """The τ in [0, 1] with profile(τ) = s (the profile is increasing)."""
    lo, hi = 0.0, 1.0
    for _ in range(50):
        mid = (lo + hi) / 2
        if np.polynomial.polynomial.polyval(mid, PROFILE) < s:
            lo = mid
        else:
            hi = mid
    return (lo + hi) / 2
