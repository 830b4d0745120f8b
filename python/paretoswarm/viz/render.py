"""Animations of a plan: ``paretoswarm render PLAN.json -o plan.gif``.

The obstacles are drawn once — a top view for one-plane maps, semi-transparent cubes for
3D maps (the room's ring of walls left out, downsampled when there are too many) — and every frame moves the robots
(distinct colours, with trails) along the plan's refined flight when it carries one
(positions from the flight's polynomials), else along its synchronized step trajectory, a
few frames per plan step's worth of time, with the time and which of the two in the title.
Frames are rendered with matplotlib's Agg backend and
written by pillow (GIF) or by the ffmpeg that imageio-ffmpeg ships (MP4, H.264); long
plans are capped in frames, and what was capped is said.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InvalidInputError
from ..execution.trajectory import time_parametrize
from ..formats.thesis_map import without_ring
from ..output import atomic_path
from ..plan import Plan
from ..refine import flight_of
from .backend import pyplot

MAX_VOXELS = 4000  # obstacle cubes drawn at most; more are downsampled
MAX_FRAMES = 400


@dataclass(frozen=True)
class RenderReport:
    path: Path
    frames: int
    size: tuple[int, int]
    notes: list[str]


def _obstacles_3d(ax, blocked: np.ndarray, cell, origin, notes: list[str]) -> None:
    cells = np.argwhere(without_ring(blocked))
    factor = 1
    while len(cells) > MAX_VOXELS:
        factor += 1
        coarse = blocked[::factor, ::factor, ::factor]
        cells = np.argwhere(coarse) * factor
    if factor > 1:
        notes.append(f"obstacles downsampled {factor}x per axis ({len(cells)} cubes drawn)")
    centres = origin + cells * cell
    ax.scatter(*centres.T, marker="s", s=70 * factor, c="#34495e", alpha=0.55, depthshade=True, linewidths=0)


def render_plan(
    plan: Plan,
    blocked: np.ndarray,
    out: str | Path,
    frames_per_step: int = 4,
    fps: int = 8,
    size: tuple[int, int] = (640, 480),
    progress: Callable[[int, int], None] | None = None,
) -> RenderReport:
    """Write an animation (GIF or MP4) of ``plan`` over its map ``blocked`` to ``out``."""
    out = check_animation(out, frames_per_step, fps)
    notes: list[str] = []
    traj = time_parametrize(plan)
    steps = traj.waypoints.shape[1] - 1
    flight = flight_of(plan)
    # a refined flight gets as many frames per plan step's worth of seconds
    duration = traj.duration if flight is None else flight.duration
    count = int(np.ceil(duration / traj.step * frames_per_step)) + 1 if flight else steps * frames_per_step + 1
    if count > MAX_FRAMES:
        notes.append(f"{count - 1} frames ({frames_per_step} a step) capped to {MAX_FRAMES}")
        count = MAX_FRAMES
    times = np.linspace(0.0, duration, count)
    if flight is None:
        notes.append("drawn: the plan's steps (it carries no refined flight)")
        labels = [f"t = {t:.1f} s  (step {t / traj.step:.1f} of {steps})" for t in times]
        positions = traj.positions(times)
    else:
        notes.append(f"drawn: the plan's refined flight ({flight.duration:.1f} s)")
        labels = [f"t = {t:.1f} s of {flight.duration:.1f} s  (refined flight)" for t in times]
        positions = flight.sample(times)
    return render_positions(positions, labels, blocked, plan.cell_size, plan.origin, out, fps, size, progress, notes)


def check_animation(out, frames_per_step: int = 1, fps: int = 1) -> Path:
    """``out`` as a path, or a one-line error for a wrong extension or rate."""
    out = Path(out)
    if out.suffix.lower() not in (".gif", ".mp4"):
        raise InvalidInputError(f"{out}: animations are .gif or .mp4 (got {out.suffix or 'no extension'})")
    if frames_per_step < 1 or fps < 1:
        raise InvalidInputError("frames per step and fps must be at least 1")
    return out


def render_positions(
    positions: np.ndarray,
    labels: list[str],
    blocked: np.ndarray,
    cell_size,
    origin,
    out: str | Path,
    fps: int = 8,
    size: tuple[int, int] = (640, 480),
    progress: Callable[[int, int], None] | None = None,
    notes: list[str] | None = None,
) -> RenderReport:
    """Animate robots at ``positions`` (robots, frames, 3; metres), one title per frame
    from ``labels`` — a plan's trajectory or any simulation's."""
    out = Path(out)
    kind = out.suffix.lower()
    notes = list(notes or [])
    count = positions.shape[1]
    robots_n = positions.shape[0]
    plt = pyplot()
    from PIL import Image

    cell, origin = np.asarray(cell_size, dtype=float), np.asarray(origin, dtype=float)
    flat = blocked.shape[2] == 1 and np.ptp(positions[..., 2]) < 1e-9
    dpi = 100
    fig = plt.figure(figsize=(size[0] / dpi, size[1] / dpi), dpi=dpi)
    colours = plt.get_cmap("tab10" if robots_n <= 10 else "turbo")(np.linspace(0, 1, max(robots_n, 2)))
    if flat:
        ax = fig.add_subplot()
        lo = origin - cell / 2
        hi = origin + (np.array(blocked.shape) - 0.5) * cell
        ax.imshow(blocked[:, :, 0].T, origin="lower", cmap="Greys", extent=(lo[0], hi[0], lo[1], hi[1]), alpha=0.8)
        ax.set_aspect("equal")
        dots = ax.scatter(positions[:, 0, 0], positions[:, 0, 1], c=colours[:robots_n], s=60, zorder=3)
        trails = [ax.plot([], [], color=colours[r], lw=1.5, alpha=0.7)[0] for r in range(robots_n)]
    else:
        ax = fig.add_subplot(projection="3d")
        _obstacles_3d(ax, blocked, cell, origin, notes)
        dots = ax.scatter(*positions[:, 0, :].T, c=colours[:robots_n], s=50, depthshade=False)
        trails = [ax.plot([], [], [], color=colours[r], lw=1.5, alpha=0.8)[0] for r in range(robots_n)]
        extent = origin + (np.array(blocked.shape) - 1) * cell
        ax.set(xlim=(origin[0], extent[0]), ylim=(origin[1], extent[1]), zlim=(origin[2], extent[2]))
        ax.set_box_aspect(np.maximum(extent - origin, 1e-6))
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    images = []
    for f in range(count):
        p = positions[:, f, :]
        if flat:
            dots.set_offsets(p[:, :2])
            for r, line in enumerate(trails):
                line.set_data(positions[r, : f + 1, 0], positions[r, : f + 1, 1])
        else:
            dots._offsets3d = (p[:, 0], p[:, 1], p[:, 2])
            for r, line in enumerate(trails):
                line.set_data(positions[r, : f + 1, 0], positions[r, : f + 1, 1])
                line.set_3d_properties(positions[r, : f + 1, 2])
        ax.set_title(labels[f])
        fig.canvas.draw()
        frame = Image.fromarray(np.asarray(fig.canvas.buffer_rgba())[..., :3].copy())
        images.append(frame.quantize(colors=64, method=Image.Quantize.MEDIANCUT) if kind == ".gif" else frame)
        if progress:
            progress(f + 1, count)
    plt.close(fig)
    with atomic_path(out) as tmp:  # the folder must exist: one rule for every output
        if kind == ".gif":
            images[0].save(tmp, save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0)
        else:
            _write_mp4(tmp, images, fps)
    return RenderReport(out, count, images[0].size, notes)


def _write_mp4(out: Path, images, fps: int) -> None:
    """H.264 through the ffmpeg binary that imageio-ffmpeg ships (no system ffmpeg)."""
    import imageio_ffmpeg

    width, height = images[0].size
    writer = imageio_ffmpeg.write_frames(
        str(out), (width, height), fps=fps, codec="libx264", pix_fmt_out="yuv420p", macro_block_size=16
    )
    writer.send(None)
    for image in images:
        writer.send(np.ascontiguousarray(np.asarray(image.convert("RGB"))))
    writer.close()
