"""Perception in the loop (`emonav bench nav --perceive`): the planners see only what the tracker
made of the video, while the metrics are judged against the ground truth — side by side with
the same planners seeing the ground truth, which is what perception costs the robot."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from emonav.datasets import Scene
from emonav.perception.pipeline import Tracks


def clip_scene(scene: Scene, t_end: float) -> Scene:
    """The rows of `scene` up to `t_end` [s] (a video with fewer frames than its ground truth)."""
    keep = scene.t <= t_end + 1e-9
    if not keep.any():
        raise ValueError(f"{scene.name}: no ground truth before t = {t_end:.3f} s")
    return Scene(
        name=scene.name,
        source=scene.source,
        t=scene.t[keep],
        ped_id=scene.ped_id[keep],
        x=scene.x[keep],
        y=scene.y[keep],
        time_step=scene.time_step,
        obstacles=scene.obstacles,
        destinations=scene.destinations,
        reference_image=scene.reference_image,
        homography=scene.homography,
    )


def tracks_scene(tracks: Tracks, *, time_offset: float = 0.0, min_rows: int = 2) -> Scene:
    """The tracker's ground-plane tracks as a Scene (ids as the tracker numbered them), each
    track with at least `min_rows` rows; `time_offset` [s] is added to every time (to put them
    on the ground truth's clock)."""
    if not tracks.has_ground:
        raise ValueError(f"{tracks.name}: the tracks have no ground positions (no homography)")
    ids, counts = np.unique(tracks.ped_id, return_counts=True)
    keep = np.isin(tracks.ped_id, ids[counts >= min_rows])
    if not keep.any():
        raise ValueError(f"{tracks.name}: no track has {min_rows} rows or more")
    return Scene(
        name=f"{tracks.name}-tracked",
        source=Path(tracks.name),
        t=tracks.t[keep] + time_offset,
        ped_id=tracks.ped_id[keep],
        x=tracks.position[keep, 0],
        y=tracks.position[keep, 1],
        time_step=1.0 / tracks.fps,
    )


COMPARED = ("success_rate", "collisions", "comfort_intrusions", "reachability_intrusions",
            "mean_time_s", "min_distance_m")  # fmt: skip


def side_by_side(truth: dict[str, Any], perceived: dict[str, Any]) -> dict[str, Any]:
    """Per planner and metric: {"truth", "perceived"} from the two bench nav reports."""
    out: dict[str, Any] = {}
    for name, agg in truth["planners"].items():
        other = perceived["planners"][name]
        out[name] = {k: {"truth": agg[k], "perceived": other[k]} for k in COMPARED}
    return out


def format_side_by_side(table: dict[str, Any]) -> str:
    rows = [["planner", *(f"{k} (truth → perceived)" for k in COMPARED)]]

    def cell(v: Any) -> str:
        return f"{v:.3g}" if isinstance(v, float) else str(v)

    for name, metrics in table.items():
        rows.append(
            [name, *(f"{cell(m['truth'])} → {cell(m['perceived'])}" for m in metrics.values())]
        )
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)
