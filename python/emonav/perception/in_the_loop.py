"""Perception in the loop (`emonav bench nav --perceive`): the planners see only what the tracker
made of the video, while the metrics are judged against the ground truth — side by side with
the same planners seeing the ground truth, which is what perception costs the robot."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from emonav.datasets import Scene
from emonav.datasets.mot import load_mot
from emonav.perception.mot_io import read_gt
from emonav.perception.pipeline import Tracks, track
from emonav.perception.source import SourceSpec, resolve_source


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


@dataclass(frozen=True)
class TrackedVideo:
    """A video tracked for planning: the tracker's output, its tracks as a Scene on the ground
    truth's clock, and that ground truth clipped to the frames the video has (None without
    one)."""

    tracks: Tracks
    perceived: Scene
    truth: Scene | None
    time_offset: float  # perceived time − video time [s]


def track_against_truth(
    spec: SourceSpec,
    homography: Any,
    detector: str,
    *,
    truth: Scene | None = None,
    progress: bool = True,
) -> TrackedVideo:
    """Tracks `spec` and puts the tracks on the clock of its ground truth (`truth`, or the MOT
    sequence's own ``gt/gt.txt``), whose time 0 is its first annotated frame while the video's
    image k (from 0) is frame k + 1."""
    tracks = track(spec, homography=homography, detector=detector, progress=progress)
    if truth is None and spec.sequence is not None and spec.gt is not None:
        truth = load_mot(spec.sequence)
    if truth is None or spec.gt is None:
        return TrackedVideo(tracks, tracks_scene(tracks), None, 0.0)
    offset = -(int(read_gt(spec.gt).frame.min()) - 1) / tracks.fps
    end = (tracks.frames - 1) / tracks.fps + offset
    return TrackedVideo(tracks, tracks_scene(tracks, time_offset=offset), truth.until(end), offset)


def perceive(scene: Scene, what: str, detector: str) -> tuple[Scene, Scene, dict[str, Any]]:
    """For `bench nav --perceive`: (the ground truth clipped to what the tracks cover, the
    tracker's tracks as a Scene on the same clock, a note for the report). `what`: ``video``
    (track the scene's own video: a MOT sequence with world ground truth) or a tracks file."""
    from emonav import _core
    from emonav.datasets import load_scene

    if what != "video":
        perceived = load_scene(what)
        return scene.until(float(perceived.t.max())), perceived, {"tracks": what}
    spec = resolve_source(scene.source)
    if spec.gt is None or scene.homography is None:
        raise ValueError(
            f"--perceive video needs a scene recorded as a MOT sequence with video or frames "
            f"and world ground truth (e.g. pets09), got {scene.name!r} from {scene.source}"
        )
    homography = _core.Homography(np.asarray(scene.homography, dtype=float))
    run = track_against_truth(spec, homography, detector, truth=scene)
    assert run.truth is not None  # spec.gt is there
    tracks = run.tracks
    note = {"video": spec.path, "detector": detector, "frames": tracks.frames,
            "tracks": tracks.num_tracks, "ms_per_frame": tracks.ms_per_frame,
            "homography": "fitted to the ground truth's world columns"}  # fmt: skip
    return run.truth, run.perceived, note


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
