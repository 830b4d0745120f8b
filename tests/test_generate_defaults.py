"""A generated room is plannable under the default drone fleet: its formation places are
farther apart than the envelope that fleet keeps clear."""

from __future__ import annotations

import numpy as np
from paretoswarm.generate import cluttered_room


def test_the_formations_of_a_generated_room_are_outside_the_default_envelope():
    sc = cluttered_room(50)
    rxy, rz = sc.fleet.grown
    for cells in ([r.start for r in sc.robots], [r.goal for r in sc.robots]):
        p = np.asarray(cells, dtype=float) * np.asarray(sc.world.cell_size)
        d = p[:, None, :] - p[None, :, :]
        scaled = np.sqrt((d[..., 0] ** 2 + d[..., 1] ** 2) / rxy**2 + d[..., 2] ** 2 / rz**2)
        np.fill_diagonal(scaled, np.inf)
        assert scaled.min() >= 1.0
