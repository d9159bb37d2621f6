"""Figures: crowd trajectories (PNG) and animations (GIF), written atomically."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless: no display needed

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.animation import FuncAnimation, PillowWriter
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.collections import PatchCollection
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from emonav import io
from emonav._validate import FloatArray
from emonav.obstacles import ObstacleMap

GROUP_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd")


def draw_obstacles(ax: Axes, obstacles: ObstacleMap | None) -> None:
    """Segments as thick black lines, polygons filled grey."""
    if obstacles is None:
        return
    for a, b in obstacles.segments:
        ax.plot([a[0], b[0]], [a[1], b[1]], color="black", lw=3, solid_capstyle="round")
    for poly in obstacles.polygons:
        ax.fill(poly[:, 0], poly[:, 1], color="0.6", ec="black")


def plot_trajectories(
    ax: Axes,
    trajectory: FloatArray,
    radius: FloatArray,
    group: np.ndarray,
    obstacles: ObstacleMap | None = None,
    title: str = "",
) -> None:
    """trajectory : (T, N, 2) positions [m]; radius : (N,); group : (N,) int for colours."""
    draw_obstacles(ax, obstacles)
    for i in range(trajectory.shape[1]):
        c = GROUP_COLOURS[int(group[i]) % len(GROUP_COLOURS)]
        ax.plot(trajectory[:, i, 0], trajectory[:, i, 1], color=c, lw=0.8, alpha=0.8)
        ax.add_patch(Circle(tuple(trajectory[0, i]), radius[i], fc="none", ec=c, lw=0.6))
        ax.add_patch(Circle(tuple(trajectory[-1, i]), radius[i], fc=c, ec=c, alpha=0.5))
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title)
    ax.grid(alpha=0.3)


def save_figure(fig: Figure, path: str | os.PathLike[str], dpi: int = 120) -> Path:
    """Saves and closes `fig`, atomically."""
    fmt = Path(path).suffix.lstrip(".") or "png"
    try:
        return io.write_with(path, lambda tmp: fig.savefig(tmp, dpi=dpi, format=fmt))
    finally:
        plt.close(fig)


def animate_crowds(
    path: str | os.PathLike[str],
    panels: Sequence[tuple[str, FloatArray, FloatArray, np.ndarray, ObstacleMap | None]],
    time_step: float,
    *,
    every: int = 2,
    fps: int = 15,
    dpi: int = 70,
) -> Path:
    """A GIF with one panel per crowd: (title, trajectory (T, N, 2), radius (N,), group (N,),
    obstacles). Every `every`-th step becomes a frame; shorter runs hold their last frame."""
    fig, axes = plt.subplots(1, len(panels), figsize=(5.5 * len(panels), 4.5), squeeze=False)
    n_frames = max((len(p[1]) - 1) // every + 1 for p in panels)
    artists = []
    for ax, (title, traj, radius, group, obstacles) in zip(axes[0], panels, strict=True):
        draw_obstacles(ax, obstacles)
        lo = traj.reshape(-1, 2).min(axis=0) - 1.0
        hi = traj.reshape(-1, 2).max(axis=0) + 1.0
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal")
        ax.set_title(title)
        ax.grid(alpha=0.3)
        colours = [GROUP_COLOURS[int(g) % len(GROUP_COLOURS)] for g in group]
        discs = [Circle(tuple(p), r) for p, r in zip(traj[0], radius, strict=True)]
        coll = PatchCollection(discs, facecolors=colours, edgecolors="black", lw=0.4, alpha=0.85)
        ax.add_collection(coll)
        label = ax.text(0.02, 0.95, "", transform=ax.transAxes, va="top")
        artists.append((traj, radius, coll, label))

    def update(frame: int) -> list[Artist]:
        changed: list[Artist] = []
        for traj, radius, coll, label in artists:
            k = min(frame * every, len(traj) - 1)
            coll.set_paths([Circle(tuple(p), r) for p, r in zip(traj[k], radius, strict=True)])
            label.set_text(f"t = {k * time_step:5.1f} s")
            changed += [coll, label]
        return changed

    anim = FuncAnimation(fig, update, frames=n_frames, blit=False)
    try:
        return io.write_with(
            path, lambda tmp: anim.save(tmp, writer=PillowWriter(fps=fps), dpi=dpi)
        )
    finally:
        plt.close(fig)
