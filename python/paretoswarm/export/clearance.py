"""Continuous, conservative clearance of piecewise polynomial trajectories.

What the Crazyflies fly are polynomial pieces (degree 7, `pieces`); sampling them can miss a
contact between two samples. Here every pair is bounded on every window of a time grid that
holds all piece boundaries: on a window both robots follow one polynomial each, so their
scaled difference D(u) = (p_a − p_b)(t0 + u·h) / radii is one polynomial of degree 7 in
u ∈ [0, 1]. Written in the Bernstein basis, D lies in the convex hull of its control points
(Farin, *Curves and Surfaces for CAGD*, §5.4), so the distance from the origin to their
bounding box is a lower bound of |D| on the window, and |D| at the window's ends an upper
bound of its minimum. Windows the bounds do not decide are halved (de Casteljau) until they
do; what is still undecided after ``MAX_DEPTH`` halvings counts as too close.

Units: positions in metres, clearance in envelope units (|D| = 1 touches the envelope).
"""

from __future__ import annotations

from math import comb

import numpy as np

DEGREE = 7
#: envelope units: a pair is accepted when its lower bound is within this of what it must keep
TOLERANCE = 1e-6
#: halvings of a window before an undecided pair counts as too close (2^-40 of a window)
MAX_DEPTH = 40

_N = DEGREE + 1
# Bernstein coefficients from power coefficients on [0, 1]: b_k = Σ_{j≤k} C(k,j)/C(n,j) q_j
_TO_BERNSTEIN = np.array([[comb(k, j) / comb(DEGREE, j) if j <= k else 0.0 for j in range(_N)] for k in range(_N)])
_BINOMIAL = np.array([[comb(i, j) for i in range(_N)] for j in range(_N)], dtype=float)


def shifted(coeffs: np.ndarray, t0: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Power coefficients in u of p(t0 + h·u), for coefficients (..., 8) (lowest degree first)
    and per-polynomial ``t0``, ``h`` (broadcast over the leading axes but the last)."""
    t0 = np.asarray(t0, dtype=float)[..., None, None]
    powers = np.arange(_N)
    exponent = powers[None, :] - powers[:, None]  # [j, i] = i − j
    # M[j, i] = C(i, j) t0^(i−j) for i ≥ j: the Taylor shift to t0
    shift = np.where(exponent >= 0, _BINOMIAL * np.power(t0, np.maximum(exponent, 0)), 0.0)
    moved = np.einsum("...ji,...ci->...cj", shift, coeffs)
    return moved * np.power(np.asarray(h, dtype=float)[..., None, None], powers)


def bernstein(coeffs: np.ndarray) -> np.ndarray:
    """Bernstein control points on [0, 1] of power coefficients (..., 8)."""
    return coeffs @ _TO_BERNSTEIN.T


def halves(control: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """de Casteljau at u = 1/2: the control points of both halves, each on its own [0, 1]."""
    left, right = [control[..., 0]], [control[..., -1]]
    points = control
    for _ in range(DEGREE):
        points = (points[..., :-1] + points[..., 1:]) / 2
        left.append(points[..., 0])
        right.append(points[..., -1])
    return np.stack(left, axis=-1), np.stack(right[::-1], axis=-1)


def hull_distance(control: np.ndarray) -> np.ndarray:
    """Distance from the origin to the bounding box of control points (N, 3, 8): a lower
    bound of |D| over the window."""
    gap = np.maximum(0.0, np.maximum(control.min(axis=-1), -control.max(axis=-1)))
    return np.sqrt((gap * gap).sum(axis=-1))


def keeps(difference: np.ndarray, required: np.ndarray) -> np.ndarray:
    """For control points (N, 3, 8) of scaled differences on their windows: True where |D|
    provably stays at least ``required`` − `TOLERANCE` on the whole window."""
    ok = np.ones(len(difference), dtype=bool)
    index = np.arange(len(difference))
    control, need = difference, np.asarray(required, dtype=float) - TOLERANCE
    for _ in range(MAX_DEPTH + 1):
        ends = np.minimum(np.linalg.norm(control[..., 0], axis=-1), np.linalg.norm(control[..., -1], axis=-1))
        ok[index[ends < need]] = False  # attained: too close
        undecided = (hull_distance(control) < need) & ok[index]
        if not undecided.any():
            return ok
        control, index, need = control[undecided], index[undecided], need[undecided]
        left, right = halves(control)
        control = np.concatenate([left, right])
        index, need = np.concatenate([index, index]), np.concatenate([need, need])
    ok[index] = False  # still undecided: counted as too close
    return ok


def near_pairs(control: np.ndarray, radii: np.ndarray, rows: np.ndarray, columns: np.ndarray, within: float = 1.0):
    """(a, b, window), a < b, of robots a marked in ``rows`` (robots, windows) and b marked
    in ``columns`` on that window (or the other way round) whose control-point boxes come
    within ``within`` envelope units of each other there: only they can come closer."""
    lo = control.min(axis=-1) / radii  # (robots, windows, 3)
    hi = control.max(axis=-1) / radii
    found = [np.zeros((0, 3), dtype=int)]
    for window in np.flatnonzero(rows.any(axis=0) & columns.any(axis=0)):
        a, b = np.flatnonzero(rows[:, window]), np.flatnonzero(columns[:, window])
        gap = np.maximum(
            0.0, np.maximum(lo[a, window][:, None] - hi[b, window][None], lo[b, window][None] - hi[a, window][:, None])
        )
        i, j = np.nonzero(((gap * gap).sum(axis=-1) < within * within) & (a[:, None] != b[None, :]))
        pairs = np.sort(np.stack([a[i], b[j]], axis=1), axis=1)
        found.append(np.column_stack([pairs, np.full(len(pairs), window)]))
    return np.unique(np.concatenate(found), axis=0)
