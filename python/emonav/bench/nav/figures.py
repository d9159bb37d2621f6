"""`emonav bench nav --plots` (and the demo's plots): each episode's paths over the scene, one
chart per metric, and the GIF of the first episode — drawn with emonav.figures, whose
animate_episode is the one episode animation of the package."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from emonav import plots
from emonav.bench.nav.protocol import PlannerRuns
from emonav.datasets import Scene
from emonav.figures import animate_episode, robot_colour, scene_background
from emonav.replay import Episode

#: The metrics that get a chart each.
SUMMARY_KEYS = (
    "success_rate",
    "collisions",
    "comfort_intrusions",
    "reachability_intrusions",
    "mean_time_s",
    "mean_path_m",
    "min_distance_m",
)


def write_plots(
    scene: Scene,
    episodes: list[Episode],
    results: dict[str, PlannerRuns],
    report: dict[str, Any],
    folder: Path,
    labels: dict[int, str],
    *,
    gif: bool = True,
) -> list[Path]:
    """Per-episode paths, one summary chart per metric, and one GIF of the first episode."""
    written: list[Path] = []
    names = list(results)
    for k, ep in enumerate(episodes):
        fig, ax = plt.subplots(figsize=(6, 5))
        view = scene_background(ax, scene)
        for c, name in enumerate(names):
            m, traj = results[name][k]
            path = view(traj[:, 1:3])
            ax.plot(
                path[:, 0],
                path[:, 1],
                color=robot_colour(c),
                lw=1.5,
                label=f"{name} ({'ok' if m['success'] else 'failed'}, {m['time_s']:.1f} s)",
            )
        ends = view(np.array([ep.start, ep.goal]))
        ax.plot(*ends[0], "ko")
        ax.plot(*ends[1], "k*", ms=12)
        ax.set_title(f"{scene.name} episode {k}: t0 = {ep.start_time:.1f} s")
        ax.legend(fontsize=7)
        written.append(
            plots.save_figure(fig, folder / f"nav_{scene.name}_episode_{k:03d}.png", dpi=80)
        )
    for key in SUMMARY_KEYS:
        fig, ax = plt.subplots(figsize=(5, 3.5))
        values = [report["planners"][n][key] for n in names]
        ax.bar(names, values, color=[robot_colour(i) for i in range(len(names))])
        ax.set_title(f"{scene.name}: {key} ({len(episodes)} episodes)")
        fig.tight_layout()
        written.append(plots.save_figure(fig, folder / f"nav_{scene.name}_{key}.png"))
    if gif and episodes:
        written.append(
            animate_episode(
                scene,
                episodes[0],
                {n: results[n][0][1] for n in names},
                labels,
                folder / f"nav_{scene.name}_episode_000.gif",
            )
        )
    return written
