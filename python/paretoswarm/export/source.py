"""The one seam between the exports and what a plan flies (docs/flight.md): the uploads of
the plan's refined flight when it carries one (`refined_uploads`), else of its own steps
(`step_uploads`, the pieces of `pieces.flight_segments`). Both are uploads in seconds
(`refine.flight.Upload`: each drone's pieces from the upload's start), so every writer
(Crazyswarm2 and cflib uploads, rosbag poses, Gazebo's spots through the same `Flight`)
reads one form and never asks which.

What a refined upload is when written:
- at most `pieces.UPLOAD_PIECES` (15, half the memory) pieces per drone
  (`refine.flight.Flight.uploads` cuts them), at least two (Crazyswarm2's CSV loader reads a
  one-row file as a vector and fails: a lone piece is written as its two halves, the same
  polynomial);
- no piece of zero duration (the timing's rounding leaves some; they fly nothing);
- a 2D plan's flight raised by the lift (the flight height less the plan's plane);
- checked, as written, with the conservative bound of `clearance`: every pair keeps what
  the refined flight's certificate had to keep (1 envelope unit of its grown body, or the
  plan's own clearance where that is less) on every window both fly one polynomial, a drone
  that has arrived held where it is until the upload ends (the firmware holds the last
  setpoint).
"""

from __future__ import annotations

import numpy as np

from ..errors import InvalidInputError
from ..plan import Plan
from ..refine.flight import Flight as RefinedFlight
from ..refine.flight import Upload
from .clearance import bernstein, keeps, shifted
from .pieces import UPLOAD_PIECES, Piece, Segment, split_piece

#: seconds: pieces at most this long fly nothing and are not written
EMPTY_PIECE = 1e-9


def step_uploads(segments: list[Segment], step: float) -> list[Upload]:
    """The plan's step pieces (`pieces.flight_segments`) as uploads in seconds; every drone
    rests at a cell centre where one ends (a plan state)."""
    return [Upload(s.first * step, s.last * step, s.pieces, True) for s in segments]


def refined_flight(plan: Plan) -> RefinedFlight | None:
    """The refined flight the plan carries, or None."""
    from ..refine import flight_of

    return flight_of(plan)


def refined_uploads(
    flight: RefinedFlight, lift: float = 0.0, limit: int = UPLOAD_PIECES, check: bool = True
) -> list[Upload]:
    """``flight`` in uploads of at most ``limit`` pieces per drone, as written (see the
    module), checked unless ``check`` is False."""
    if limit < 2:
        raise InvalidInputError(f"an upload must hold at least 2 pieces (Crazyswarm2 reads no fewer), got {limit}")
    uploads = [
        Upload(u.start, u.end, [_written(p, u.end - u.start, lift) for p in u.pieces], u.at_rest)
        for u in flight.uploads(limit)
    ]
    for k, upload in enumerate(uploads):
        for r, pieces in enumerate(upload.pieces):
            if len(pieces) > limit:  # a split of a lone piece makes two: only with limit < 2
                raise InvalidInputError(f"{flight.names[r]}: {len(pieces)} pieces in upload {k}, over {limit}")
        if check:
            _check_upload(upload, k, flight)
    return uploads


def _written(pieces: list[Piece], duration: float, lift: float) -> list[Piece]:
    """One drone's pieces of an upload as written: raised by ``lift``, without empty
    pieces, at least two."""
    kept = [(d, c) for d, c in pieces if d > EMPTY_PIECE] or [(max(duration, 2 * EMPTY_PIECE), _hold(pieces[-1]))]
    out = []
    for d, c in kept:
        raised = np.array(c, dtype=float)
        raised[2, 0] += lift
        out.append((float(d), raised))
    return split_piece(out[0]) if len(out) == 1 else out


def _hold(piece: Piece) -> np.ndarray:
    """A constant piece where ``piece`` ends."""
    d, c = piece
    hold = np.zeros((3, 8))
    hold[:, 0] = np.polynomial.polynomial.polyval(d, np.asarray(c, dtype=float).T)
    return hold


def _check_upload(upload: Upload, k: int, flight: RefinedFlight) -> None:
    """Raise when two drones of ``upload`` may come closer than the certificate's
    requirement (`clearance.keeps`, on every window both fly one polynomial)."""
    radii = np.array([flight.radii[0], flight.radii[0], flight.radii[1]])
    required = flight.certificate.required
    window = closest_windows(upload, radii, required)
    if window is not None:
        a, b, t = window
        raise InvalidInputError(
            f"{flight.names[a]} and {flight.names[b]}: the refined flight's upload {k} as written may come closer "
            f"than {required:.3f} envelope units near t = {t:.2f} s (the plan's flight fails its own certificate; "
            "plan it again)"
        )


def _piece_table(upload: Upload) -> tuple[np.ndarray, ...]:
    """Every piece of the upload: robot, start and end (s, from the upload's start),
    coefficients (n, 3, 8); a drone that ends early holds until the upload ends."""
    duration = upload.end - upload.start
    robot, start, end, coeffs = [], [], [], []
    for r, pieces in enumerate(upload.pieces):
        t = 0.0
        for d, c in pieces:
            robot.append(r)
            start.append(t)
            end.append(t + d)
            coeffs.append(c)
            t += d
        if t < duration - EMPTY_PIECE:
            robot.append(r)
            start.append(t)
            end.append(duration)
            coeffs.append(_hold(pieces[-1]))
    return np.array(robot), np.array(start), np.array(end), np.array(coeffs, dtype=float)


def closest_windows(upload: Upload, radii: np.ndarray, required: float) -> tuple[int, int, float] | None:
    """(robot a, robot b, time s of the window's start) of a window on which the pair may
    come closer than ``required`` (envelope units of ``radii``), or None when every pair
    provably keeps it. Pairs of pieces are compared by their Bernstein boxes first (a piece
    lies in the box of its control points); only the pairs whose boxes come within
    ``required`` and whose times overlap are bounded on their common window."""
    robot, start, end, coeffs = _piece_table(upload)
    own = shifted(coeffs, np.zeros(len(coeffs)), end - start)
    control = bernstein(own) / radii[None, :, None]
    lo, hi = control.min(axis=-1), control.max(axis=-1)
    robots = int(robot.max()) + 1
    firsts = np.searchsorted(robot, np.arange(robots + 1))  # the table is in robot order
    # each robot's box over the whole upload: only pairs whose boxes are near are compared
    box_lo = np.minimum.reduceat(lo, firsts[:-1], axis=0)
    box_hi = np.maximum.reduceat(hi, firsts[:-1], axis=0)
    found = [np.zeros((0, 2), dtype=int)]
    for r in range(robots - 1):
        gap = np.maximum(0.0, np.maximum(box_lo[r + 1 :] - box_hi[r], box_lo[r] - box_hi[r + 1 :]))
        others = np.flatnonzero((gap * gap).sum(axis=1) < required * required) + r + 1
        if not len(others):
            continue
        mine = np.arange(firsts[r], firsts[r + 1])
        theirs = np.concatenate([np.arange(firsts[o], firsts[o + 1]) for o in others])
        overlap = (start[mine, None] < end[None, theirs]) & (end[mine, None] > start[None, theirs])
        gap = np.maximum(0.0, np.maximum(lo[None, theirs] - hi[mine, None], lo[mine, None] - hi[None, theirs]))
        a, b = np.nonzero(overlap & ((gap * gap).sum(axis=2) < required * required))
        found.append(np.stack([mine[a], theirs[b]], axis=1))
    found = np.concatenate(found)
    if not len(found):
        return None
    i, j = found.T
    t0, t1 = np.maximum(start[i], start[j]), np.minimum(end[i], end[j])
    h = np.maximum(t1 - t0, 0.0)
    a = bernstein(shifted(coeffs[i], t0 - start[i], h))
    b = bernstein(shifted(coeffs[j], t0 - start[j], h))
    ok = keeps((a - b) / radii[None, :, None], np.full(len(i), required))
    if ok.all():
        return None
    bad = int(np.flatnonzero(~ok)[0])
    return int(robot[i[bad]]), int(robot[j[bad]]), float(upload.start + t0[bad])
