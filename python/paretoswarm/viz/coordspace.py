"""The coordination space of a pair of robots, drawn as the seed's Figures 6–7:
``paretoswarm coordspace PLAN.json --pair A B -o fig.png``; of three robots in 3D (Figure
9) with ``--robots A B C``.

Axis i is robot A's position along its path, axis j robot B's. Blue: the states where
they collide; green: what lower convexification adds (deadlocks for forward-only
robots); red: the critical events of the monotone reference (thin black line); orange: the
plan's coordination of the pair, read from its schedules.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .._core import dense_space, pair_figure
from ..errors import InvalidInputError
from ..output import atomic_path
from ..plan import Plan
from .backend import pyplot

LAYERS = (("obstacles", "#2c6fbb", "collision"), ("convexified", "#3aa655", "convexification"))
LAYERS += (("critical", "#d1495b", "critical events"),)


def robot_index(plan: Plan, key: str) -> int:
    """A robot by name, or by index in the plan."""
    names = [r.name for r in plan.robots]
    if key in names:
        return names.index(key)
    if key.isdigit() and int(key) < len(names):
        return int(key)
    raise InvalidInputError(f"no robot {key!r} in the plan (robots: {', '.join(names)})")


def coordination(plan: Plan, robots: list[int]) -> np.ndarray:
    """The plan's path indices of ``robots`` at every time step: shape (steps, robots).
    Raises `InvalidInputError` when a schedule leaves its robot's route (an invalid plan:
    there is no coordination of it to draw)."""
    indices = []
    for r in robots:
        try:
            indices.append(plan.robots[r].indices)
        except ValueError as e:  # RobotPlan.indices: a cell off the route
            raise InvalidInputError(f"cannot draw the coordination space: {e} (validate tells what is wrong)") from None
    return np.array(indices).T


def coordspace_figure(plan: Plan, grid, a_key: str, b_key: str, out: str | Path, size=(6.0, 6.0)) -> Path:
    """Write the pair's figure (PNG) to ``out``; ``grid`` is the map's core grid."""
    a, b = robot_index(plan, a_key), robot_index(plan, b_key)
    if a == b:
        raise InvalidInputError("--pair needs two different robots")
    ra, rb = plan.robots[a], plan.robots[b]
    envelope = plan.fleet.core_envelope(plan.cell_size)
    fig_data = pair_figure(grid, ra.route, rb.route, collision=plan.collision, envelope=envelope)
    plt = pyplot()
    fig, ax = plt.subplots(figsize=size, dpi=100)
    for key, colour, label in LAYERS:
        points = np.array(fig_data[key]).reshape(-1, 2)
        if len(points):
            ax.scatter(points[:, 0], points[:, 1], marker="s", s=_square(fig_data), c=colour, label=label, lw=0)
    reference = np.array(fig_data["reference"]).reshape(-1, 2)
    if len(reference):
        ax.plot(reference[:, 0], reference[:, 1], color="black", lw=1, label="monotone reference")
    path = coordination(plan, [a, b])
    ax.plot(path[:, 0], path[:, 1], color="#f28e2b", lw=2.5, alpha=0.85, label="plan")
    ax.set(
        xlim=(-0.5, fig_data["len_a"] - 0.5),
        ylim=(-0.5, fig_data["len_b"] - 0.5),
        xlabel=f"{ra.name}: index along its path",
        ylabel=f"{rb.name}: index along its path",
        title=f"coordination space of {ra.name} and {rb.name}",
        aspect="equal",
    )
    ax.legend(loc="upper left", fontsize=8, framealpha=0.9)
    out = Path(out)
    with atomic_path(out) as tmp:  # the folder must exist: one rule for every output
        fig.savefig(tmp, bbox_inches="tight")
    plt.close(fig)
    return out


def _square(fig_data) -> float:
    """Marker area that fills one state at the figure's scale (about)."""
    return max(4.0, (360.0 / max(fig_data["len_a"], fig_data["len_b"])) ** 2)


MAX_POINTS_3D = 20_000


def coordspace_figure_3d(plan: Plan, grid, keys: list[str], out: str | Path, size=(7.0, 6.0)) -> tuple[Path, list[str]]:
    """The seed's Figure 9: the dense coordination space of three robots (their collisions
    as points; each is a cylinder of a pair's projection) and the plan's path through it."""
    idx = [robot_index(plan, k) for k in keys]
    if len(idx) != 3 or len(set(idx)) != 3:
        raise InvalidInputError("--robots needs three different robots")
    robots = [plan.robots[i] for i in idx]
    lens, blocked = dense_space(grid, [r.route for r in robots])
    points = np.array(blocked, dtype=float).reshape(-1, 3)
    notes = []
    if len(points) > MAX_POINTS_3D:
        keep = np.random.default_rng(0).choice(len(points), MAX_POINTS_3D, replace=False)
        notes.append(f"{len(points)} blocked states, {MAX_POINTS_3D} drawn at random")
        points = points[np.sort(keep)]
    plt = pyplot()
    fig = plt.figure(figsize=size, dpi=100)
    ax = fig.add_subplot(projection="3d")
    ax.scatter(*points.T, marker="s", s=14, c="#2c6fbb", alpha=0.5, lw=0, depthshade=False, label="collision")
    ax.plot(*coordination(plan, idx).T, color="#f28e2b", lw=2.5, label="plan")
    ax.set(
        xlim=(0, lens[0] - 1),
        ylim=(0, lens[1] - 1),
        zlim=(0, lens[2] - 1),
        xlabel=robots[0].name,
        ylabel=robots[1].name,
        zlabel=robots[2].name,
        title="coordination space of " + ", ".join(r.name for r in robots),
    )
    ax.legend(loc="upper left", fontsize=8)
    out = Path(out)
    with atomic_path(out) as tmp:  # the folder must exist: one rule for every output
        fig.savefig(tmp, bbox_inches="tight")
    plt.close(fig)
    return out, notes
