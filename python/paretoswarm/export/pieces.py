"""Trajectory pieces that fit a Crazyflie's trajectory memory, keep the plan's timing and
never bring two drones closer than the plan does.

The firmware keeps 4096 bytes of trajectory (crazyflie-firmware,
``crtp_commander_high_level.c``), and a ``poly4d`` piece takes 132 bytes (a duration and
4 × 8 float32 coefficients), so one upload holds at most 31 pieces. The reference is the
plan's synchronized trajectory (`paretoswarm.execution.trajectory`: one rest-to-rest piece
per move, at rest at every step). The pieces are:

- a wait of any length: one constant piece (exactly the reference);
- a single move: the reference's piece;
- a straight run of at most `MAX_RUN` moves: one rest-to-rest piece over the run's steps.
  It follows the same straight cells as the reference, at most `timing_offset_bound`
  (run) < 1 step earlier or later than the reference (`MAX_LEAD`). A wait is never folded
  into the move after it: that moved a drone many steps early.

Every window of a plan step on which a drone flies a merged piece is then checked against
every drone near it with the conservative continuous bound of `clearance`: the pair must
keep min(1, the reference's clearance on that window) envelope units. A run that does not
is flown step by step (the reference), and the check repeats until none is left.

When a drone still needs more than `UPLOAD_PIECES` (15: half the memory, so the next
upload is written while one flies) pieces, the flight is cut into *segments* at plan steps
(every drone rests at a cell centre then, a state of the plan), flown back to back. A segment of one piece is written as
two (the same polynomial cut in half): Crazyswarm2's CSV loader reads a one-row file as a
vector and fails.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInputError
from ..execution.safety import Envelope
from ..execution.trajectory import PROFILE, Trajectories, profile
from ..fleet import MEMORY_PIECES, PIECE_BYTES, TRAJECTORY_MEMORY_BYTES, UPLOAD_PIECES
from .clearance import bernstein, keeps, near_pairs, shifted

# The Crazyflie's trajectory memory and what an upload takes of it are the fleet's
# (`fleet.UPLOAD_PIECES`); the scripts' runner, `flight.UPLOAD_RUNNER`, writes the uploads
# into the two halves in turn.
#: (trajectory id, first piece) of the two halves the uploads take in turn.
SLOTS = ((0, 0), (1, UPLOAD_PIECES))
#: steps: the most a merged run may lead or lag the reference (`timing_offset_bound`)
MAX_LEAD = 1.0
#: the longest straight run flown as one piece: timing_offset_bound(5) = 0.974 steps,
#: timing_offset_bound(6) = 1.19 (tests/test_export_fit.py checks both)
MAX_RUN = 5

Piece = tuple[float, np.ndarray]  # (duration s, coefficients (3, 8), lowest degree first)


@dataclass(frozen=True)
class Segment:
    """Plan steps [first, last] flown as one upload; ``pieces[r]``: robot r's pieces."""

    first: int
    last: int
    pieces: list[list[Piece]]

    def duration(self, step: float) -> float:
        return (self.last - self.first) * step


def timing_offset_bound(run: int, resolution: int = 10_000) -> float:
    """An upper bound, in steps, of how much earlier or later than the reference a run of
    ``run`` equal moves flown as one rest-to-rest piece passes each point of it.

    Along the run (x in cells from its start) the reference passes x at t_r(x) = j + τ with
    x = j + s(τ), the merged piece at t_m(x) = run · s⁻¹(x / run); both increase with x.
    On a grid x_i (from a uniform grid of τ, where t_r is exact) monotonicity bounds the
    offset between grid points: |t_m(x) − t_r(x)| ≤ max(t_m(x_{i+1}) − t_r(x_i),
    t_r(x_{i+1}) − t_m(x_i)) on [x_i, x_{i+1}], with s⁻¹ bracketed by bisection."""
    tau = np.linspace(0.0, 1.0, resolution + 1)
    cell = np.repeat(np.arange(run), len(tau))
    t_ref = cell + np.tile(tau, run)
    x = np.clip(cell + profile(np.tile(tau, run)), 0.0, run)
    lo, hi = np.zeros_like(x), np.ones_like(x)
    for _ in range(60):
        mid = (lo + hi) / 2
        below = profile(mid) < x / run
        lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
    return float(max((run * hi[1:] - t_ref[:-1]).max(), (t_ref[1:] - run * lo[:-1]).max()))


def natural_boundaries(w: np.ndarray) -> np.ndarray:
    """(robots, steps + 1): True at the plan steps where a piece of the robot ends — where
    it starts or stops moving or turns, every `MAX_RUN` moves of a straight run, and at
    both ends."""
    robots, points, _ = w.shape
    bounds = np.zeros((robots, points), dtype=bool)
    bounds[:, [0, -1]] = True
    if points < 3:
        return bounds
    moves = np.diff(w, axis=1)
    bounds[:, 1:-1] = np.any(moves[:, 1:] != moves[:, :-1], axis=2)
    moving = np.any(moves != 0, axis=2)
    for r in range(robots):
        edges = np.flatnonzero(bounds[r])
        for k0, k1 in zip(edges[:-1], edges[1:], strict=True):
            if moving[r, k0] and k1 - k0 > MAX_RUN:
                parts = -(-(k1 - k0) // MAX_RUN)  # as even as they can be
                bounds[r, k0 + np.round(np.arange(1, parts) * (k1 - k0) / parts).astype(int)] = True
    return bounds


def _spans(bounds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per robot and step window k: the first and last step of the piece flying it."""
    points = bounds.shape[1]
    steps = np.arange(points)
    start = np.maximum.accumulate(np.where(bounds, steps, 0), axis=1)[:, :-1]
    end = np.flip(np.minimum.accumulate(np.flip(np.where(bounds, steps, points - 1), axis=1), axis=1), axis=1)
    return start, end[:, 1:]


def _coefficients(a: np.ndarray, b: np.ndarray, duration: np.ndarray) -> np.ndarray:
    """Rest-to-rest degree-7 pieces (n, 3, 8) from a to b (n, 3) in ``duration`` (n,) s; a
    constant piece where a = b."""
    scale = np.power(duration[:, None], -np.arange(8.0))  # (n, 8)
    out = (b - a)[:, :, None] * (PROFILE[None, :] * scale)[:, None, :]
    out[:, :, 0] += a
    return out


def robot_pieces(w: np.ndarray, step: float, bounds: np.ndarray, first: int = 0, last: int | None = None) -> list:
    """One robot's pieces between its ``bounds`` (steps + 1,), over steps [first, last]."""
    last = len(w) - 1 if last is None else last
    edges = np.flatnonzero(bounds[first : last + 1]) + first
    edges = np.unique(np.concatenate([[first, last], edges]))
    k0, k1 = edges[:-1], edges[1:]
    coeffs = _coefficients(w[k0], w[k1], (k1 - k0) * step)
    return [(float((b - a) * step), c) for a, b, c in zip(k0, k1, coeffs, strict=True)]


def _reference_clearance(w: np.ndarray, radii: np.ndarray, a, b, k) -> np.ndarray:
    """Exact least scaled distance of robots a and b over step k of the reference (both
    follow the same profile there, so the difference is D0 + s·ΔD, s ∈ [0, 1])."""
    d0 = (w[a, k] - w[b, k]) / radii
    dd = ((w[a, k + 1] - w[a, k]) - (w[b, k + 1] - w[b, k])) / radii
    denominator = (dd * dd).sum(axis=1)
    s = np.clip(-(d0 * dd).sum(axis=1) / np.where(denominator > 0, denominator, 1.0), 0.0, 1.0)
    return np.linalg.norm(d0 + s[:, None] * dd, axis=1)


def window_control(w: np.ndarray, step: float, start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """Bernstein control points (robots, steps, 3, 8) of every robot on every step window,
    the window flown by its piece from step ``start`` to ``end`` (`_spans`)."""
    robots = np.arange(len(w))[:, None]
    a, b = w[robots, start], w[robots, end]  # (robots, steps, 3)
    duration = (end - start) * step
    coeffs = _coefficients(a.reshape(-1, 3), b.reshape(-1, 3), duration.reshape(-1).astype(float))
    t0 = ((np.arange(start.shape[1])[None, :] - start) * step).reshape(-1)
    local = shifted(coeffs, t0, np.full(len(t0), step))
    return bernstein(local).reshape(*start.shape, 3, 8)


def too_close(traj: Trajectories, bounds: np.ndarray, envelope: Envelope, unchecked: np.ndarray) -> np.ndarray:
    """(a, b, window) of pairs whose exported pieces come closer, on a step window, than
    min(1, the reference there) — among windows where a robot's piece is ``unchecked``
    (robots, steps) and not both fly the reference."""
    w, radii = traj.waypoints, envelope.radii
    steps = w.shape[1] - 1
    if steps == 0 or len(w) < 2:
        return np.zeros((0, 3), dtype=int)
    start, end = _spans(bounds)
    robots = np.arange(len(w))[:, None]
    merged = np.any(w[robots, end] != w[robots, start], axis=2) & (end - start > 1)
    control = window_control(w, traj.step, start, end)
    # a pair is checked where one of them flies a merged piece and one of them changed
    candidates = np.concatenate(
        [
            near_pairs(control, radii, unchecked & merged, np.ones_like(merged)),
            near_pairs(control, radii, unchecked & ~merged, merged),
        ]
    )
    a, b, k = np.unique(candidates, axis=0).T if len(candidates) else candidates.T
    required = np.minimum(1.0, _reference_clearance(w, radii, a, b, k))
    difference = (control[a, k] - control[b, k]) / radii[None, :, None]
    bad = ~keeps(difference, required)
    return np.stack([a[bad], b[bad], k[bad]], axis=1)


def _split_merged(w: np.ndarray, bounds: np.ndarray, culprits: np.ndarray) -> bool:
    """Fly the merged pieces of the (a, b, window) ``culprits`` step by step; True when
    anything changed."""
    start, end = _spans(bounds)
    changed = False
    for a, b, k in culprits:
        for r in (a, b):
            k0, k1 = start[r, k], end[r, k]
            if k1 - k0 > 1 and np.any(w[r, k1] != w[r, k0]) and not bounds[r, k0:k1].all():
                bounds[r, k0:k1] = True
                changed = True
    return changed


def _segment_breaks(bounds: np.ndarray, waiting: np.ndarray, limit: int) -> list[int]:
    """Steps to cut the flight at so that no drone has more than ``limit`` pieces in a
    segment: greedily as long as it fits, preferring the latest step in its second half
    where no drone is inside a merged move (cutting a wait changes nothing)."""
    points = bounds.shape[1]
    interior = np.cumsum(bounds, axis=1)  # boundaries at steps 0..k
    calm = np.all(bounds | waiting, axis=0)
    cuts, first = [], 0
    while True:
        # pieces in [first, l] = boundaries strictly inside, plus one
        count = (interior[:, first : points - 1] - interior[:, first : first + 1]).max(axis=0) + 1
        fits = np.flatnonzero(count <= limit)  # index j: l = first + 1 + j
        last = first + 1 + int(fits[-1]) if fits.size else first + 1
        if last >= points - 1:
            return cuts
        quiet = np.flatnonzero(calm[first + 1 + (last - first) // 2 : last + 1])
        if quiet.size:
            last = first + 1 + (last - first) // 2 + int(quiet[-1])
        cuts.append(last)
        first = last


def fit_bounds(traj: Trajectories, envelope: Envelope, limit: int = UPLOAD_PIECES) -> tuple[np.ndarray, list]:
    """The piece boundaries (robots, steps + 1) of the checked flight, segment cuts included,
    and the cuts. A pair's windows are checked again only when a piece of it changed."""
    w = traj.waypoints
    own = natural_boundaries(w)
    if w.shape[1] < 2:
        return own, []
    steps = w.shape[1] - 1
    waiting = np.zeros_like(own)
    waiting[:, 1:-1] = np.all(w[:, 1:-1] == w[:, :-2], axis=2) & np.all(w[:, 1:-1] == w[:, 2:], axis=2)
    checked = np.full(own.shape[:1] + (steps, 2), -1)
    while True:
        bounds, cuts = own.copy(), _segment_breaks(own, waiting, limit)
        bounds[:, cuts] = True
        start, end = _spans(bounds)
        spans = np.stack([start, end], axis=2)
        unchecked = np.any(spans != checked, axis=2)
        culprits = too_close(traj, bounds, envelope, unchecked)
        checked = spans
        if not len(culprits):
            return bounds, cuts
        if not _split_merged(w, own, culprits):  # cannot happen: the reference keeps its own clearance
            a, b, k = culprits[0]
            raise InvalidInputError(
                f"{traj.names[a]} and {traj.names[b]}: trajectory pieces at step {k} come closer than the plan"
            )


def split_piece(piece: Piece) -> list[Piece]:
    """The same polynomial as two pieces of half the duration each (coefficients in each
    piece's own seconds: the second is the first Taylor-shifted by half the duration)."""
    duration, coeffs = piece
    half = duration / 2
    return [(half, np.array(coeffs, dtype=float)), (duration - half, shifted(coeffs, half, 1.0))]


def flight_segments(traj: Trajectories, envelope: Envelope, limit: int = UPLOAD_PIECES) -> list[Segment]:
    """The flight in uploads of at most ``limit`` (≥ 2) pieces per drone; see the module."""
    if limit < 2:
        raise InvalidInputError(f"an upload must hold at least 2 pieces (Crazyswarm2 reads no fewer), got {limit}")
    w = traj.waypoints
    bounds, cuts = fit_bounds(traj, envelope, limit)
    edges = [0, *cuts, w.shape[1] - 1]
    segments = []
    if w.shape[1] < 2:
        raise InvalidInputError("the plan has no step (every robot starts at its goal): there is nothing to fly")
    for first, last in zip(edges[:-1], edges[1:], strict=True):
        pieces = []
        for r in range(len(w)):
            own = robot_pieces(w[r], traj.step, bounds[r], first, last)
            pieces.append(split_piece(own[0]) if len(own) == 1 else own)
        segments.append(Segment(int(first), int(last), pieces))
    for seg in segments:
        for r, p in enumerate(seg.pieces):
            if len(p) * PIECE_BYTES > TRAJECTORY_MEMORY_BYTES:
                raise InvalidInputError(
                    f"{traj.names[r]}: {len(p)} trajectory pieces in one upload, more than the Crazyflie's "
                    f"{TRAJECTORY_MEMORY_BYTES} bytes hold ({MEMORY_PIECES} pieces)"
                )
    return segments


def evaluate(pieces: list[Piece], t: np.ndarray) -> np.ndarray:
    """Positions (len(t), 3) of consecutive pieces from time 0 (held after the end), by
    Horner's rule on every sample at once (the order of operations of numpy's polyval)."""
    t = np.asarray(t, dtype=float)
    durations = np.array([d for d, _ in pieces])
    ends = np.cumsum(durations)
    idx = np.minimum(np.searchsorted(ends, t, side="right"), len(pieces) - 1)
    coeffs = np.asarray([c for _, c in pieces], dtype=float)[idx]  # (len(t), 3, 8)
    tau = np.clip(t - (ends - durations)[idx], 0.0, durations[idx])[:, None]
    out = coeffs[..., -1]
    for k in range(coeffs.shape[-1] - 2, -1, -1):
        out = out * tau + coeffs[..., k]
    return out
