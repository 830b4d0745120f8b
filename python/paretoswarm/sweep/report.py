"""The report of a sweep: the plots the MAPF literature uses — success rate, runtime (log
scale) and sum of costs over its lower bound, each against the agent count, one panel per
map and one line per solver — and a Markdown table of the same numbers.

A run counts as a success when it produced a plan (for ``simulate`` and ``compare``: when
the flight also reached every goal). Runtime is the planning time of a success and the
time limit otherwise, so failures weigh as much as the limit, as in those papers.
"""

from __future__ import annotations

import json
import math
import statistics
from collections import defaultdict
from pathlib import Path

from .table import read_table

PLOTS = ("success.png", "runtime.png", "soc_ratio.png")


def _variant(row: dict) -> str:
    name = row.get("solver") or "?"
    options = json.loads(row.get("options") or "{}")
    if options:
        name += " " + " ".join(f"{k}={v}" for k, v in sorted(options.items()))
    if row.get("method"):
        name = row["method"] if row["method"] == "force" else f"{row['method']} ({name})"
    return name


def _success(row: dict) -> bool:
    if row.get("kind") in ("simulate", "compare"):
        return bool(row.get("sim_success"))
    return bool(row.get("success"))


def _x(row: dict) -> int:
    return int(row["agents"]) if row.get("agents") is not None else int(row.get("robots") or 0)


def summarize(rows: list[dict]) -> list[dict]:
    """One line per (instance, variant, agent count): runs, successes and their statistics."""
    groups = defaultdict(list)
    for r in rows:
        groups[(r["instance"], _variant(r), _x(r))].append(r)
    out = []
    for (instance, variant, agents), group in sorted(groups.items()):
        ok = [r for r in group if _success(r)]
        runtime = [
            r["planning_s"] if _success(r) and r.get("planning_s") is not None else r["time_limit"] for r in group
        ]
        ratios = [r["soc_ratio"] for r in ok if _finite(r.get("soc_ratio"))]
        makespans = [r["makespan"] for r in ok if _finite(r.get("makespan"))]
        statuses = defaultdict(int)
        for r in group:
            statuses[r["status"]] += 1
        out.append(
            {
                "instance": instance,
                "variant": variant,
                "agents": agents,
                "runs": len(group),
                "success": len(ok) / len(group),
                "runtime_s": statistics.median(runtime),
                "soc_ratio": statistics.mean(ratios) if ratios else math.nan,
                "makespan": statistics.median(makespans) if makespans else math.nan,
                "peak_rss_mb": max((r.get("peak_rss_mb") or 0) for r in group),
                "statuses": ", ".join(f"{n} {s}" for s, n in sorted(statuses.items())),
            }
        )
    return out


def _finite(value) -> bool:
    return isinstance(value, int | float) and math.isfinite(value)


def _plot(summary: list[dict], key: str, ylabel: str, path: Path, log: bool = False) -> Path:
    from ..viz.backend import pyplot

    plt = pyplot()
    instances = list(dict.fromkeys(s["instance"] for s in summary))
    cols = min(3, len(instances))
    rows = math.ceil(len(instances) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.4 * rows), dpi=100, squeeze=False)
    for ax, instance in zip(axes.flat, instances, strict=False):
        mine = [s for s in summary if s["instance"] == instance]
        for variant in dict.fromkeys(s["variant"] for s in mine):
            points = sorted((s["agents"], s[key]) for s in mine if s["variant"] == variant and _finite(s[key]))
            if points:
                ax.plot(*zip(*points, strict=True), marker="o", label=variant)
        ax.set_title(instance, fontsize=9)
        ax.set_xlabel("agents")
        ax.set_ylabel(ylabel)
        if log:
            ax.set_yscale("log")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    for ax in list(axes.flat)[len(instances) :]:
        ax.set_visible(False)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def markdown(summary: list[dict], info: dict | None = None) -> str:
    lines = []
    if info:
        lines += [f"Sweep `{info.get('spec', {}).get('name', '')}` on {info.get('machine', 'an unnamed machine')}.", ""]
    header = ["instance", "solver", "agents", "runs", "success", "runtime (s, median)", "SoC / LB", "makespan"]
    header += ["peak memory (MB)", "statuses"]
    lines += ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    for s in summary:
        cells = [s["instance"], s["variant"], s["agents"], s["runs"], f"{s['success']:.0%}", f"{s['runtime_s']:.3g}"]
        cells += ["—" if not _finite(s["soc_ratio"]) else f"{s['soc_ratio']:.3f}"]
        cells += ["—" if not _finite(s["makespan"]) else f"{s['makespan']:g}", f"{s['peak_rss_mb']:.0f}", s["statuses"]]
        lines.append("| " + " | ".join(map(str, cells)) + " |")
    return "\n".join(lines) + "\n"


def write_report(results: str | Path, output: str | Path) -> list[Path]:
    """Write the three plots and ``report.md`` into ``output``; returns their paths."""
    from ..errors import InvalidInputError

    results, output = Path(results), Path(output)
    rows = read_table(results).to_pylist()
    if not rows:
        raise InvalidInputError(f"{results}: no finished runs (expected Parquet files in {results / 'runs'})")
    info_file = results / "sweep.json"
    info = json.loads(info_file.read_text()) if info_file.exists() else None
    summary = summarize(rows)
    output.mkdir(parents=True, exist_ok=True)
    written = [
        _plot(summary, "success", "success rate", output / PLOTS[0]),
        _plot(summary, "runtime_s", "runtime (s)", output / PLOTS[1], log=True),
        _plot(summary, "soc_ratio", "sum of costs / lower bound", output / PLOTS[2]),
    ]
    md = output / "report.md"
    pictures = "".join(f"![{p.stem}]({p.name})\n" for p in written)
    md.write_text(markdown(summary, info) + "\n" + pictures, encoding="utf-8")
    return [*written, md]
