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


def write_front_plot(front: dict[str, Any], path: Path) -> Path:
    """`bench front`'s figure (front.front_report's document): comfort intrusions against the
    additional time over the baseline [%], the knob's points joined in order and labelled with
    their values, the baselines as markers, the omniscient reference as a star at no intrusion,
    and the paper's reported additional time as a vertical line."""
    fig, ax = plt.subplots(figsize=(7, 5))
    pts = [p for p in front["points"] if p["additional_time_pct"] is not None]
    ax.plot(
        [p["additional_time_pct"] for p in pts],
        [p["comfort_intrusions"] for p in pts],
        "-o",
        color=robot_colour(1),
        label=f"{front['planner']}, {front['knob']} = the values marked",
    )
    for k, p in enumerate(pts):  # each point its value, alternately above and below
        ax.annotate(
            f"{p['value']:g}",
            (p["additional_time_pct"], p["comfort_intrusions"]),
            textcoords="offset points",
            xytext=(4, 6 if k % 2 == 0 else -12),
            fontsize=8,
        )
    for k, (name, p) in enumerate(front["baselines"].items()):
        if p["additional_time_pct"] is None:
            continue
        ax.plot(
            p["additional_time_pct"],
            p["comfort_intrusions"],
            "sD^v<>"[k % 6],
            color=robot_colour(k + 2) if k else "black",
            ms=8,
            ls="none",
            label=name,
        )
    ref = front["bound"]
    if ref is not None and ref["additional_time_pct"] is not None:
        ax.plot(
            ref["additional_time_pct"],
            0,
            "*",
            color="gold",
            mec="black",
            ms=14,
            ls="none",
            label=f"omniscient reference (intrusion-free in {ref['episodes_free']}/"
            f"{ref['episodes']} episodes)",
        )
    paper = front["paper"]
    ax.axvline(
        paper["additional_time_pct"],
        color="grey",
        ls="--",
        label=f"{paper['label']} ({paper['additional_time_pct']:+.2f} %)",
    )
    ax.set_xlabel(f"additional time over {front['baseline']} [%]")
    ax.set_ylabel(f"comfort intrusions (total over {front['episodes']} episodes)")
    ax.set_title(f"{front['scene']}: comfort for time")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return plots.save_figure(fig, path)
