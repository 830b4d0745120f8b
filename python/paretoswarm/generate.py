"""Generated worlds for benchmarks, comparisons and tests, each drawn from a seed:

- `cluttered_room`: a Crazyflie flight room (12 × 12 × 3 m at 0.2 m cells by default) with
  floor-to-ceiling pillars in its middle, and a formation swap: the drones start in two
  lattices at opposite walls and each lattice flies to the other's places;
- `random_room`: a small random 3D room (0.3 m cells, random blocked cells) with a few
  drones between random free cells (the comparison with the force method).

`write_scenario` saves one as a map (``.3dmap``) and a scenario YAML beside it, so that
every command can read it (``paretoswarm generate room``).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .errors import InvalidInputError
from .fleet import drone_fleet
from .output import atomic_write
from .scenario import Robot, Scenario, make_scenario
from .world import World


def cluttered_room(
    robots: int,
    seed: int = 0,
    size_m: tuple[float, float, float] = (12.0, 12.0, 3.0),
    cell: float = 0.2,
    pillars: int = 24,
    pillar_cells: tuple[int, int] = (1, 3),
    spacing: tuple[int, int, int] | None = None,
    time_limit: float = 30.0,
) -> Scenario:
    """``robots`` Crazyflies swapping two formations across a room of pillars.

    The formations are lattices ``spacing`` cells apart per axis (by default the fewest
    cells outside the envelope of the drone fleet a user gets, grown by its margin: 2 x 2
    x 3 cells for 0.31 m x 0.46 m at 0.2 m) in slabs along the walls x = 0 and x = max;
    half the drones start in each slab and each goes to a place of the other one, chosen
    at random. Pillars (``pillar_cells`` wide, floor to ceiling) stand between the slabs,
    never closing the room. Deterministic for a seed."""
    if robots < 2:
        raise InvalidInputError(f"a formation swap needs at least 2 drones, got {robots}")
    rng = np.random.default_rng(seed)
    dims = tuple(int(round(s / cell)) for s in size_m)
    spacing = spacing or _outside_envelope(cell)
    left, right = _slab_places(dims, spacing, side=0), _slab_places(dims, spacing, side=1)
    half = (robots + 1) // 2
    if min(len(left), len(right)) < half:
        raise InvalidInputError(f"{robots} drones do not fit the formations of a {size_m} m room at {cell} m cells")
    blocked = np.zeros(dims, dtype=bool)
    depth = _slab_depth(dims, spacing)
    _place_pillars(blocked, rng, pillars, pillar_cells, x_range=(depth + 1, dims[0] - depth - 1))
    world = World(blocked, cell_size=(cell,) * 3, origin=(0.0, 0.0, cell / 2), source=None, format="generated")
    starts = [left[k] for k in rng.choice(len(left), half, replace=False)]
    starts += [right[k] for k in rng.choice(len(right), robots - half, replace=False)]
    goals = [right[k] for k in rng.choice(len(right), half, replace=False)]
    goals += [left[k] for k in rng.choice(len(left), robots - half, replace=False)]
    crew = [Robot(f"cf{k}", s, g) for k, (s, g) in enumerate(zip(starts, goals, strict=True))]
    scenario = make_scenario(world, crew, metric=True, robot="crazyflie", source=f"cluttered room {seed}")
    return scenario.with_request(time_limit=time_limit)


def _outside_envelope(cell: float) -> tuple[int, int, int]:
    """Per axis the fewest cells between two drones of the default fleet that keep each
    outside the other's grown envelope (a lattice of such steps keeps every pair apart)."""
    rxy, rz = drone_fleet().grown
    return tuple(math.floor(r / cell + 1e-9) + 1 for r in (rxy, rxy, rz))


def _slab_depth(dims, spacing: tuple[int, int, int]) -> int:
    """Cells of x each formation's slab spans (three lattice layers: 250 drones and more)."""
    return 1 + 2 * spacing[0]


def _slab_places(dims, spacing: tuple[int, int, int], side: int) -> list[tuple[int, int, int]]:
    """Lattice cells of the slab at x = 0 (side 0) or x = max (side 1), off the walls."""
    nx, ny, nz = dims
    sx, sy, sz = spacing
    xs = range(0, _slab_depth(dims, spacing), sx)
    xs = [x if side == 0 else nx - 1 - x for x in xs]
    return [(x, y, z) for x in xs for y in range(1, ny - 1, sy) for z in range(1, nz - 1, sz)]


def _place_pillars(blocked: np.ndarray, rng, count: int, width: tuple[int, int], x_range: tuple[int, int]) -> None:
    """Pillars of random width at random places in ``x_range``, each kept only if the free
    cells stay one connected space."""
    nx, ny, _ = blocked.shape
    for _ in range(count):
        w, d = (int(rng.integers(width[0], width[1] + 1)) for _ in range(2))
        x = int(rng.integers(x_range[0], max(x_range[0] + 1, x_range[1] - w)))
        y = int(rng.integers(1, max(2, ny - 1 - d)))
        trial = blocked.copy()
        trial[x : x + w, y : y + d, :] = True
        if _connected(trial):
            blocked[:] = trial


def _connected(blocked: np.ndarray) -> bool:
    world = World(blocked)
    _, sizes = world.components
    return len(sizes) == 1


def random_room(seed: int, robots: int = 5, dims=(10, 10, 4), density: float = 0.12) -> Scenario:
    """A random 3D room (0.3 m cells, obstacles at ``density``) with ``robots`` drones
    between random distinct free cells of its largest component, the starts (and the goals)
    spaced so that no two drones of the default fleet are inside each other's grown
    envelope there (a random pair of cells often is: such a room has no plan)."""
    rng = np.random.default_rng(seed)
    spacing = np.array(_outside_envelope(0.3))
    for _ in range(100):
        world = World(rng.random(dims) < density, cell_size=(0.3, 0.3, 0.3), source=None, format="generated")
        labels, sizes = world.components
        if not sizes:
            continue
        cells = np.argwhere(labels == int(np.argmax(sizes)))
        pick = cells[rng.permutation(len(cells))]
        starts = _spaced(pick, robots, spacing)
        goals = _spaced([c for c in pick if not any((c == s).all() for s in starts)], robots, spacing)
        if len(starts) < robots or len(goals) < robots:
            continue
        crew = [
            Robot(f"d{k}", tuple(map(int, s)), tuple(map(int, g)))
            for k, (s, g) in enumerate(zip(starts, goals, strict=True))
        ]
        scenario = make_scenario(world, crew, metric=True, robot="crazyflie", source=f"random room {seed}")
        return scenario.with_request(paths=4, time_limit=20.0)
    raise InvalidInputError(f"could not draw a random room with seed {seed}")


def _spaced(cells, count: int, spacing: np.ndarray) -> list[np.ndarray]:
    """The first ``count`` of ``cells`` (in their order) each at least ``spacing`` cells
    from every one taken before on some axis (`_outside_envelope`), or fewer if the cells
    run out."""
    taken: list[np.ndarray] = []
    for c in cells:
        if len(taken) == count:
            break
        if all((np.abs(c - t) >= spacing).any() for t in taken):
            taken.append(c)
    return taken


def write_scenario(scenario: Scenario, folder: str | Path, stem: str = "room") -> tuple[Path, Path]:
    """Save a generated scenario as ``folder/stem.3dmap`` and ``folder/stem.yaml`` (cells,
    with the world's cell size and origin and the fleet's robot kind); returns both."""
    import yaml

    from .formats import write_3dmap

    folder = Path(folder)
    map_path, yaml_path = folder / f"{stem}.3dmap", folder / f"{stem}.yaml"
    write_3dmap(scenario.world, map_path)
    w = scenario.world
    data = {
        "map": map_path.name,
        "cell_size": list(w.cell_size),
        "origin": list(w.origin),
        "fleet": {"robot": "crazyflie" if scenario.fleet.drones else "point"},
        "planner": {"time_limit": scenario.request.time_limit or 60.0},
        "robots": [{"name": r.name, "start": list(r.start), "goal": list(r.goal)} for r in scenario.robots],
    }
    cells = "x".join(map(str, w.dims))
    head = f"# {scenario.source or 'generated'}: {len(scenario.robots)} robots on {cells} cells\n"
    atomic_write(yaml_path, head + yaml.safe_dump(data, sort_keys=False, default_flow_style=None))
    return map_path, yaml_path
