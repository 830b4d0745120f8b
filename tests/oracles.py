"""Independent reference computations for tests. Nothing here imports the planner."""

from __future__ import annotations

import numpy as np

UNREACHED = -1


def bfs_distances(blocked: np.ndarray, sources: list[tuple[int, int, int]], chunk: int = 128) -> np.ndarray:
    """6-connected breadth-first distances from each source to every cell, as an array of
    shape (len(sources), nx, ny, nz) with -1 where unreachable. Frontiers of many sources
    expand together as numpy boolean arrays."""
    free = ~np.asarray(blocked, dtype=bool)
    out = np.full((len(sources),) + free.shape, UNREACHED, dtype=np.int32)
    for lo in range(0, len(sources), chunk):
        batch = sources[lo : lo + chunk]
        frontier = np.zeros((len(batch),) + free.shape, dtype=bool)
        for i, s in enumerate(batch):
            frontier[(i, *s)] = free[s]
        dist = out[lo : lo + len(batch)]
        level = 0
        while frontier.any():
            dist[frontier] = level
            grown = np.zeros_like(frontier)
            for axis in (1, 2, 3):
                n = frontier.shape[axis]
                if n == 1:
                    continue
                lo_sl = [slice(None)] * 4
                hi_sl = [slice(None)] * 4
                lo_sl[axis], hi_sl[axis] = slice(0, n - 1), slice(1, n)
                grown[tuple(hi_sl)] |= frontier[tuple(lo_sl)]
                grown[tuple(lo_sl)] |= frontier[tuple(hi_sl)]
            frontier = grown & free[None] & (dist == UNREACHED)
            level += 1
    return out
