"""Executing an action dependency graph (`adg`), transport-free: robots report the moves
they finished, and each may fly on as soon as the moves it depends on are done — nobody
waits for a robot it does not depend on.

A robot flies *legs*: the longest straight run of its next moves that are all released,
rest to rest (one `timeoptimal` profile, or one ``goTo`` of the Crazyflie's high-level
commander). It reports each move as it passes the move's end cell, so robots waiting for
it are released mid-leg. Used by the simulator (``--mode adg``), the ROS 2 node and the
generated flight scripts (they carry the same logic, copied, since they run without
paretoswarm installed).
"""

from __future__ import annotations

import numpy as np

from ..errors import InvalidInputError
from .adg import ADG, check_acyclic


class ADGExecutor:
    """The state of an execution: ``at[r]`` is robot r's current visit (moves done so far)."""

    def __init__(self, adg: ADG) -> None:
        check_acyclic(adg)
        self.adg = adg
        self.deps = adg.dependencies()
        self.finished = np.zeros(adg.moves, dtype=bool)
        self.at = np.zeros(len(adg.names), dtype=np.int64)
        self.count = np.diff(adg.move_offset)

    @property
    def done(self) -> bool:
        return bool(np.all(self.at == self.count))

    def position(self, r: int, visit: int | None = None) -> np.ndarray:
        """Metres of robot r's visit (its current one by default)."""
        cell = self.adg.cells[r][self.at[r] if visit is None else visit]
        return np.asarray(self.adg.origin) + cell * np.asarray(self.adg.cell_size)

    def released(self, r: int, k: int) -> bool:
        """Whether robot r's move k may start: every move it depends on is done."""
        return bool(self.finished[self.deps[self.adg.move_offset[r] + k]].all())

    def blockers(self, r: int) -> np.ndarray:
        """Global moves robot r's next move still waits for."""
        d = self.deps[self.adg.move_offset[r] + self.at[r]]
        return d[~self.finished[d]]

    def next_leg(self, r: int) -> int | None:
        """The visit robot r may fly to now without stopping — the end of the longest straight
        run of released moves — or None when its next move is not released (or it is home)."""
        k = int(self.at[r])
        cells = self.adg.cells[r]
        if k >= self.count[r] or not self.released(r, k):
            return None
        direction = cells[k + 1] - cells[k]
        end = k + 1
        while end < self.count[r] and np.array_equal(cells[end + 1] - cells[end], direction) and self.released(r, end):
            end += 1
        return end

    def complete(self, r: int) -> None:
        """Robot r reached the end cell of its current move."""
        k = int(self.at[r])
        if k >= self.count[r]:
            raise InvalidInputError(f"robot {self.adg.names[r]!r} has no move left to complete")
        if not self.released(r, k):
            raise InvalidInputError(f"robot {self.adg.names[r]!r} finished move {k} before it was released")
        self.finished[self.adg.move_offset[r] + k] = True
        self.at[r] = k + 1
