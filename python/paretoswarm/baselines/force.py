"""The decentralized force method (seed §5): every robot follows its own A* path
under the sum of four vectors, deciding from its neighbourhood only — no coordination.

1. **Flow** along the path: the direction from the closest path point to the next one.
2. **Attraction** back to the path: a V-shaped valley, a pull of constant strength towards
   the closest path point (softened within ``valley_width`` of it).
3. **Obstacle repulsion** inside the sensing radius, growing as 1/d − 1/R: ignored behind
   the robot, only its component normal to the heading at the sides, full in front. Cells
   outside the map count as obstacles (the invisible ring).
4. **Robot repulsion**, with front and side swapped: from robots at the sides, full; from a
   robot in front, a push to the robot's right (a traffic rule: a push normal to the
   heading would vanish head on), so that two robots meeting head on pass side by side.

The sum is the commanded velocity (clipped to the speed limit); a first-order response
with the acceleration limit moves the robot. All in metres and seconds, with real norms;
a robot is done within ``goal_tolerance`` of its goal, and the run stops when all are
done or at the time limit. The seed's code mixed grid units and metres, used squared
norms, did not wrap angles and never stopped; none of that is carried over.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInputError
from ..execution.safety import Envelope, inside_obstacles
from ..execution.trajectory import Limits
from ..planning.paths import candidate_paths
from ..scenario import Scenario


@dataclass(frozen=True)
class ForceParams:
    """Every parameter of the force method, in SI units."""

    flow: float = 1.0  # m/s, speed along the path when nothing else acts
    attraction: float = 1.0  # m/s, strength of the pull back to the path
    valley_width: float = 0.05  # m, the pull grows linearly within this distance of the path
    sensing_radius: float = 0.4  # m, for obstacles: about three Crazyflie diameters
    robot_sensing_radius: float = 0.8  # m, for robots: they close in twice as fast
    obstacle_gain: float = 0.15  # m/s per (1/m) of 1/d - 1/R
    robot_gain: float = 0.8  # m/s per (1/m)
    front_cos: float = 0.7  # cos of the half-angle of "in front"
    behind_cos: float = -0.3  # cos beyond which "behind" starts
    response_time: float = 0.3  # s, first-order velocity response
    goal_tolerance: float = 0.05  # m
    dt: float = 0.1  # s, the decision period (10 Hz)

    def __post_init__(self) -> None:
        for name in ("sensing_radius", "robot_sensing_radius", "response_time", "goal_tolerance", "dt", "valley_width"):
            if not getattr(self, name) > 0:
                raise InvalidInputError(f"force parameter {name} must be positive, got {getattr(self, name)}")


@dataclass(frozen=True)
class ForceResult:
    """The same metrics as the plan simulator's, for the force method."""

    success: bool
    completion_time: float
    min_separation: float
    min_clearance: float
    intrusions: list[tuple[str, str, float, float]]  # (robot, robot, first time, clearance)
    obstacle_contacts: list[tuple[str, float]]  # (robot, first time) inside an obstacle cell
    distance: dict[str, float]  # metres flown per robot
    trajectories: np.ndarray  # (robots, steps, 3) positions


def _polyline(world, path) -> np.ndarray:
    return np.asarray(world.origin) + np.asarray(path, dtype=float) * np.asarray(world.cell_size)


def _closest_on_paths(padded, lengths, progress, p):
    """Per robot the closest point on its path among the few segments from its progress
    on (a robot never jumps back along its path), and that segment. ``padded`` holds the
    paths as (robots, longest, 3), each repeating its last point."""
    window = progress[:, None] + np.arange(4)[None, :]
    lo = np.minimum(window, (lengths - 1)[:, None])
    hi = np.minimum(window + 1, (lengths - 1)[:, None])
    rows = np.arange(len(p))[:, None]
    a, b = padded[rows, lo], padded[rows, hi]
    ab = b - a
    t = np.einsum("nwk,nwk->nw", p[:, None, :] - a, ab) / np.maximum(np.einsum("nwk,nwk->nw", ab, ab), 1e-12)
    points = a + np.clip(t, 0.0, 1.0)[..., None] * ab
    k = np.argmin(np.linalg.norm(points - p[:, None, :], axis=2), axis=1)
    return points[np.arange(len(p)), k], lo[np.arange(len(p)), k]


def simulate_force(
    scenario: Scenario,
    params: ForceParams | None = None,
    limits: Limits | None = None,
    noise: float = 0.0,
    seed: int = 1,
    time_limit: float | None = None,
    envelope=None,
) -> ForceResult:
    """Fly ``scenario`` with the force method on its shortest A* paths."""
    params = params or ForceParams()
    limits = limits or Limits.of(scenario.fleet)
    envelope = envelope or Envelope.body(scenario.fleet)
    world = scenario.world
    names = scenario.names
    found = candidate_paths(scenario, paths=1)
    paths = [_polyline(world, found.paths[n][0]) for n in names]
    lengths = np.array([len(path) for path in paths])
    padded = np.array([np.vstack([path, np.repeat(path[-1:], lengths.max() - len(path), axis=0)]) for path in paths])
    cell, origin = np.asarray(world.cell_size), np.asarray(world.origin)
    blocked = world.blocked
    shape = np.array(blocked.shape)
    reach = np.ceil(params.sensing_radius / cell).astype(int)
    if blocked.shape[2] == 1:
        reach[2] = 0  # one plane: nothing above or below
    stencil = np.array(np.meshgrid(*(np.arange(-k, k + 1) for k in reach), indexing="ij")).reshape(3, -1).T
    rng = np.random.default_rng(seed)
    n = len(names)
    p = np.array([path[0] for path in paths])
    v = np.zeros_like(p)
    goals = np.array([path[-1] for path in paths])
    progress = np.zeros(n, dtype=int)
    done = np.zeros(n, dtype=bool)
    length = max(len(path) for path in paths) * float(cell.max())
    horizon = time_limit if time_limit is not None else 3 * length / min(params.flow, limits.v_max) + 30
    best_sep, best_clear = np.inf, np.inf
    intrusions: dict[tuple[int, int], tuple[float, float]] = {}
    contacts: dict[int, float] = {}
    flown = np.zeros(n)
    history = [p.copy()]
    t = 0.0
    while t < horizon and not done.all():
        seen = p + rng.normal(0.0, noise, p.shape) if noise > 0 else p
        closest, segment = _closest_on_paths(padded, lengths, progress, seen)
        progress = np.maximum(progress, segment)
        nxt = padded[np.arange(n), np.minimum(segment + 1, lengths - 1)]
        heading = nxt - closest
        heading_norm = np.linalg.norm(heading, axis=1, keepdims=True)
        at_end = heading_norm[:, 0] < 1e-9
        heading = np.where(at_end[:, None], goals - seen, heading)
        heading /= np.maximum(np.linalg.norm(heading, axis=1, keepdims=True), 1e-12)
        force = params.flow * heading
        # Near the goal, slow down onto it instead of overshooting.
        to_goal = np.linalg.norm(goals - seen, axis=1)
        last = segment >= lengths - 2
        force *= np.where(last, np.clip(to_goal / 0.3, 0.2, 1.0), 1.0)[:, None]
        # The V-shaped valley back to the path.
        off = closest - seen
        d_off = np.linalg.norm(off, axis=1, keepdims=True)
        force += params.attraction * off / np.maximum(d_off, params.valley_width)
        force += _obstacle_push(seen, heading, blocked, shape, cell, origin, stencil, params)
        sensed = near_pairs(seen, params.robot_sensing_radius)
        force += _robot_push(seen, heading, sensed[:2], params)
        force[done] = 0.0
        speed = np.linalg.norm(force, axis=1, keepdims=True)
        command = force * np.minimum(1.0, limits.v_max / np.maximum(speed, 1e-12))
        a = (command - v) / params.response_time
        a *= np.minimum(1.0, limits.a_max / np.maximum(np.linalg.norm(a, axis=1, keepdims=True), 1e-12))
        v = v + a * params.dt
        v[done] = 0.0
        step = v * params.dt
        flown += np.linalg.norm(step, axis=1)
        p = p + step
        t += params.dt
        done |= (np.linalg.norm(goals - p, axis=1) <= params.goal_tolerance) & last
        history.append(p.copy())
        if n > 1:
            i, j, closest_now = near_pairs(p, 2 * float(envelope.radii.max()))
            best_sep = min(best_sep, closest_now)
            clear = np.linalg.norm((p[i] - p[j]) / envelope.radii, axis=1)
            if len(clear):
                best_clear = min(best_clear, float(clear.min()))
            for k in np.flatnonzero(clear < 1.0):
                intrusions.setdefault((int(i[k]), int(j[k])), (t, float(clear[k])))
        for r in np.flatnonzero(inside_obstacles(p, blocked, cell, origin)):
            contacts.setdefault(int(r), t)
    return ForceResult(
        success=bool(done.all()),
        completion_time=t,
        min_separation=float(best_sep),
        min_clearance=float(best_clear),
        intrusions=[(names[a], names[b], tt, c) for (a, b), (tt, c) in sorted(intrusions.items(), key=lambda x: x[1])],
        obstacle_contacts=[(names[r], tt) for r, tt in sorted(contacts.items(), key=lambda x: x[1])],
        distance={names[r]: float(flown[r]) for r in range(n)},
        trajectories=np.stack(history, axis=1),
    )


def _roles(rel: np.ndarray, heading: np.ndarray):
    """cos of the angle between the heading and each relative direction (unit ``rel``)."""
    return np.einsum("nsk,nk->ns", rel, heading)


def _obstacle_push(p, heading, blocked, shape, cell, origin, stencil, params: ForceParams) -> np.ndarray:
    """Repulsion from obstacle cells (and the outside of the map) within the sensing
    radius: none behind, the normal component at the sides, full in front."""
    R = params.sensing_radius
    centre = np.rint((p - origin) / cell).astype(int)
    cells = centre[:, None, :] + stencil[None, :, :]  # (n, S, 3)
    inside = np.all((cells >= 0) & (cells < shape), axis=2)
    solid = ~inside
    clipped = np.clip(cells, 0, shape - 1)
    solid |= blocked[clipped[..., 0], clipped[..., 1], clipped[..., 2]]
    away = p[:, None, :] - (origin + cells * cell)
    d = np.linalg.norm(away, axis=2)
    near = solid & (d < R) & (d > 1e-9)
    unit = away / np.maximum(d, 1e-9)[..., None]
    strength = np.where(near, params.obstacle_gain * (1 / np.maximum(d, 1e-3) - 1 / R), 0.0)
    cos = _roles(-unit, heading)  # direction to the obstacle vs heading
    push = unit * strength[..., None]
    along = np.einsum("nsk,nk->ns", push, heading)[..., None] * heading[:, None, :]
    side = (cos > params.behind_cos) & (cos < params.front_cos)
    push = np.where(side[..., None], push - along, push)
    push = np.where((cos <= params.behind_cos)[..., None], 0.0, push)
    return push.sum(axis=1)


def near_pairs(p: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray, float]:
    """Pairs (i < j) of robots closer than ``radius``, and the least distance of all."""
    if len(p) < 2:
        return np.zeros(0, dtype=int), np.zeros(0, dtype=int), np.inf
    sq = np.einsum("ik,ik->i", p, p)
    d2 = sq[:, None] + sq[None, :] - 2.0 * (p @ p.T)
    d2[np.tril_indices(len(p))] = np.inf
    i, j = np.nonzero(d2 < radius * radius)
    return i, j, float(np.sqrt(max(d2.min(), 0.0)))


def _robot_push(p, heading, pairs, params: ForceParams) -> np.ndarray:
    """Repulsion from other robots within the robot sensing radius: full from the sides, a
    push to the right from one in front, none from behind."""
    push = np.zeros_like(p)
    i, j = pairs
    if len(i) == 0:
        return push
    R = params.robot_sensing_radius
    right = np.stack([heading[:, 1], -heading[:, 0], np.zeros(len(p))], axis=1)
    right /= np.maximum(np.linalg.norm(right, axis=1, keepdims=True), 1e-12)
    for me, other in ((i, j), (j, i)):
        away = p[me] - p[other]
        d = np.linalg.norm(away, axis=1)
        unit = away / np.maximum(d, 1e-9)[:, None]
        strength = params.robot_gain * (1 / np.maximum(d, 1e-3) - 1 / R)
        cos = -np.einsum("pk,pk->p", unit, heading[me])
        force = np.where((cos >= params.front_cos)[:, None], right[me], unit) * strength[:, None]
        force[cos <= params.behind_cos] = 0.0
        np.add.at(push, me, force)
    return push
