"""The Pareto front of a plan drawn as a figure (PNG, SVG, PDF)."""

from __future__ import annotations

from pathlib import Path

from ..front import Front


def plot_front(front: Front, path: str | Path, highlight: int | None = None) -> Path:
    """Draw ``front`` into an image: for two robots the points in the plane of their
    arrivals (with the staircase of the region they dominate), for more a parallel-
    coordinates plot (one line per point across the robots' arrival axes). ``highlight``
    marks one point (by index)."""
    from .backend import pyplot

    plt = pyplot()
    path = Path(path)
    fig, ax = plt.subplots(figsize=(6.4, 4.8), dpi=100)
    title = f"Pareto front: {len(front.points)} points" + ("" if front.exact else " (approximate)")
    names = front.robots
    if len(names) == 2:
        pts = sorted((p.arrivals[names[0]], p.arrivals[names[1]], p.index) for p in front.points)
        xs, ys = [p[0] for p in pts], [p[1] for p in pts]
        ax.step(xs, ys, where="post", color="0.6", linewidth=1)
        ax.scatter(xs, ys, color="tab:blue", zorder=3)
        for x, y, i in pts:
            ax.annotate(str(i), (x, y), textcoords="offset points", xytext=(4, 4), fontsize=8)
        if highlight is not None:
            h = front.points[highlight]
            ax.scatter([h.arrivals[names[0]]], [h.arrivals[names[1]]], s=120, facecolors="none", edgecolors="red")
        ax.set_xlabel(f"arrival of {names[0]} (steps)")
        ax.set_ylabel(f"arrival of {names[1]} (steps)")
    else:
        axis = list(range(len(names)))
        cmap = plt.get_cmap("viridis")
        sums = [p.sum_of_costs for p in front.points] or [0]
        lo, hi = min(sums), max(sums)
        for p in front.points:
            shade = 0.0 if hi == lo else (p.sum_of_costs - lo) / (hi - lo)
            red = highlight is not None and p.index == highlight
            ax.plot(
                axis,
                [p.arrivals[n] for n in names],
                color="red" if red else cmap(shade),
                alpha=1.0 if red else 0.6,
                linewidth=2.5 if red else 1,
            )
        ax.set_xticks(axis, names)
        ax.set_ylabel("arrival (steps)")
        ax.yaxis.get_major_locator().set_params(integer=True)
        ax.set_xlabel("robot (line colour: sum of arrivals, dark = small)")
        for x in axis:
            ax.axvline(x, color="0.85", linewidth=0.8, zorder=0)
    ax.set_title(title)
    fig.tight_layout()
    from ..output import atomic_path

    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp)
    finally:
        plt.close(fig)
    return path
