"""Trajectory pieces that fit a Crazyflie's trajectory memory.

The firmware keeps 4096 bytes of trajectory (crazyflie-firmware,
``crtp_commander_high_level.c``), and a ``poly4d`` piece takes 132 bytes (a duration and
4 × 8 float32 coefficients), so one upload holds at most 31 pieces. A piece per plan step
does not fit a real flight, so:

- a straight run of moves is one rest-to-rest piece over the run's steps, and a wait just
  before a run is folded into it (the run starts at the wait and goes slower) — when the
  timing change brings no pair closer than the envelope (checked on samples, 40 per step;
  a robot whose merging does is kept step by step);
- when a drone still needs more than 31 pieces, the flight is cut into *segments* at plan
  steps where every piece ends (all drones rest at cell centres, a state of the plan): each
  segment is uploaded and started in turn while the fleet hovers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInputError
from ..execution.safety import Envelope, pair_clearances
from ..execution.trajectory import PROFILE, Trajectories

FIRMWARE_BYTES = 4096
PIECE_BYTES = 132
FIRMWARE_PIECES = FIRMWARE_BYTES // PIECE_BYTES  # 31


@dataclass(frozen=True)
class Segment:
    """Plan steps [first, last] flown as one upload; ``pieces[r]``: robot r's (duration s,
    coefficients (3, 8), lowest degree first) pieces."""

    first: int
    last: int
    pieces: list[list[tuple[float, np.ndarray]]]

    def duration(self, step: float) -> float:
        return (self.last - self.first) * step


def _intervals(w: np.ndarray, breaks: set[int], merge: bool = True) -> list[tuple[int, int]]:
    """Step intervals [k0, k1] of one robot's pieces: waits, single moves, or (``merge``) a
    wait and the straight run after it; never across a step in ``breaks``."""
    moves = [w[k + 1] - w[k] for k in range(len(w) - 1)]
    still = [not np.any(m) for m in moves]
    out, k = [], 0
    while k < len(moves):
        end = k + 1
        if still[k]:
            while end < len(moves) and still[end] and end not in breaks:
                end += 1
            if merge and end < len(moves) and end not in breaks:  # fold the wait into the run after it
                direction = moves[end]
                end += 1
                while end < len(moves) and end not in breaks and np.array_equal(moves[end], direction):
                    end += 1
        elif merge:
            while end < len(moves) and end not in breaks and np.array_equal(moves[end], moves[k]):
                end += 1
        out.append((k, end))
        k = end
    return out


def _coeffs(a: np.ndarray, b: np.ndarray, duration: float) -> np.ndarray:
    """Rest-to-rest degree-7 piece from a to b (metres) in ``duration`` seconds."""
    scale = duration ** -np.arange(8)
    return a[:, None] * np.eye(1, 8)[0] + (b - a)[:, None] * (PROFILE * scale)[None, :]


def _pieces(traj: Trajectories, r: int, intervals) -> list[tuple[float, np.ndarray]]:
    w = traj.waypoints[r]
    return [((k1 - k0) * traj.step, _coeffs(w[k0], w[k1], (k1 - k0) * traj.step)) for k0, k1 in intervals]


def evaluate(pieces: list[tuple[float, np.ndarray]], t: np.ndarray) -> np.ndarray:
    """Positions (len(t), 3) of consecutive pieces from time 0 (held after the end)."""
    t = np.asarray(t, dtype=float)
    ends = np.cumsum([d for d, _ in pieces])
    out = np.empty((len(t), 3))
    idx = np.minimum(np.searchsorted(ends, t, side="right"), len(pieces) - 1)
    starts = ends - np.array([d for d, _ in pieces])
    for i in np.unique(idx):
        sel = idx == i
        tau = np.clip(t[sel] - starts[i], 0, pieces[i][0])
        out[sel] = np.stack([np.polynomial.polynomial.polyval(tau, c) for c in pieces[i][1]], axis=1)
    return out


def _new_intrusions(traj: Trajectories, merged: list, envelope: Envelope) -> list[tuple[int, float]]:
    """(robot, time) of pairs that come inside the envelope with the merged pieces but not
    with the synchronized trajectories (40 samples per step), first time per pair."""
    before = {(c.a, c.b) for c in pair_clearances(traj, envelope) if c.intrudes}
    t = np.linspace(0, traj.duration, max(2, 40 * (traj.waypoints.shape[1] - 1) + 1))
    p = np.stack([evaluate(m, t) if m else np.repeat(traj.waypoints[r, :1], len(t), 0) for r, m in enumerate(merged)])
    out = []
    for a in range(len(p) - 1):
        d = (p[a + 1 :] - p[a][None]) / envelope.radii
        inside = (d * d).sum(axis=2) < 1.0 - 1e-9
        for j in np.flatnonzero(inside.any(axis=1)):
            b = a + 1 + int(j)
            if (traj.names[a], traj.names[b]) not in before:
                when = float(t[np.argmax(inside[j])])
                out += [(a, when), (b, when)]
    return out


def _split(w: np.ndarray, k0: int, k1: int) -> set[int]:
    """Breaks that undo a merged piece [k0, k1]: first only the fold of a wait into the run
    after it (the wait stays one piece), and every step when that was done already."""
    first_move = next((k for k in range(k0, k1) if np.any(w[k + 1] != w[k])), k0)
    if k0 < first_move < k1:
        return {first_move}
    return set(range(k0 + 1, k1))


def _segment_breaks(traj: Trajectories, own: list[set[int]], limit: int) -> set[int]:
    """Steps to cut the flight at so that no drone needs more than ``limit`` pieces in any
    segment (greedy: each segment as long as it can be); ``own[r]``: robot r's own breaks."""
    steps = traj.waypoints.shape[1] - 1
    breaks: set[int] = set()
    first = 0
    while True:
        lo, hi = first + 1, steps
        if _fits(traj, own, breaks, first, hi, limit):
            return breaks
        while lo < hi:  # the last step that still fits
            mid = (lo + hi + 1) // 2
            if _fits(traj, own, breaks, first, mid, limit):
                lo = mid
            else:
                hi = mid - 1
        breaks.add(lo)
        first = lo


def _fits(traj, own, breaks, first: int, last: int, limit: int) -> bool:
    cut = breaks | {first, last}
    for r in range(len(traj.names)):
        count = sum(1 for k0, k1 in _intervals(traj.waypoints[r], cut | own[r]) if k0 >= first and k1 <= last)
        if count > limit:
            return False
    return True


def flight_segments(traj: Trajectories, envelope: Envelope, limit: int = FIRMWARE_PIECES) -> list[Segment]:
    """The flight in uploads of at most ``limit`` pieces per drone; see the module text. A
    merged piece during which a pair comes inside the envelope is split back into steps."""
    n = len(traj.names)
    own: list[set[int]] = [set() for _ in range(n)]
    while True:
        breaks = _segment_breaks(traj, own, limit)
        intervals = [_intervals(traj.waypoints[r], breaks | own[r]) for r in range(n)]
        changed = False
        for r, when in _new_intrusions(traj, [_pieces(traj, r, iv) for r, iv in enumerate(intervals)], envelope):
            k = when / traj.step
            for k0, k1 in intervals[r]:
                if k0 <= k <= k1 and k1 - k0 > 1 and not set(range(k0 + 1, k1)) <= own[r]:
                    own[r] |= _split(traj.waypoints[r], k0, k1)
                    changed = True
        if not changed:
            break
    left = _new_intrusions(traj, [_pieces(traj, r, iv) for r, iv in enumerate(intervals)], envelope)
    if left:  # cannot happen: unmerged pieces are the synchronized trajectories
        raise InvalidInputError(f"{traj.names[left[0][0]]}: merged trajectory pieces come inside the envelope")
    bounds = [0, *sorted(breaks), traj.waypoints.shape[1] - 1]
    segments = []
    for first, last in zip(bounds, bounds[1:], strict=False):
        pieces = [_pieces(traj, r, [iv for iv in intervals[r] if iv[0] >= first and iv[1] <= last]) for r in range(n)]
        segments.append(Segment(first, last, pieces))
    for seg in segments:
        for r, p in enumerate(seg.pieces):
            if len(p) * PIECE_BYTES > FIRMWARE_BYTES:
                raise InvalidInputError(
                    f"{traj.names[r]}: {len(p)} trajectory pieces in one upload, more than the Crazyflie's "
                    f"{FIRMWARE_BYTES} bytes hold ({FIRMWARE_PIECES} pieces)"
                )
    return segments
