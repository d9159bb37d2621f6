"""`emonav demo --video SEQ`: the paper's Figure 1 from public data. The tracker follows the
people in the real frames; each tracked person gets an emotion label (EnKF-EM + TEM on the whole
track) and a comfort disc; the emotion-aware robot and plain GVO cross among them, planning only
on what the tracker saw. With a ground truth beside the video (a MOT sequence), the robots are
judged against it (bench nav --perceive); the video shows them over the real frames."""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from emonav import _core, io, replay
from emonav.bench import nav
from emonav.demo import _finite, showcase_episode
from emonav.perception.in_the_loop import track_against_truth
from emonav.perception.overlay import Overlay, VideoOut
from emonav.perception.pipeline import Tracks
from emonav.perception.source import resolve_source

#: Robots in colours that no emotion label uses (BGR): the emotion-aware one green, GVO magenta.
ROBOT_BGR = {"proxemic": (60, 200, 40), "gvo": (200, 40, 220)}
OTHER_ROBOT_BGR = (0, 140, 255)


@dataclass(frozen=True)
class _FrameView:
    ids: np.ndarray
    boxes: np.ndarray
    positions: np.ndarray


def _frame_rows(tracks: Tracks, frame: int) -> _FrameView:
    rows = tracks.frame == frame
    return _FrameView(tracks.ped_id[rows], tracks.boxes[rows], tracks.position[rows])


def _draw_robot(
    image: np.ndarray, homography: Any, traj: np.ndarray, t: float, name: str, radius: float
) -> None:
    """The robot at time `t` after its start: its body (the disc on the ground, projected), a
    heading arrow, its path so far, and its name."""
    colour = ROBOT_BGR.get(name, OTHER_ROBOT_BGR)
    k = int(np.searchsorted(traj[:, 0], t, side="right")) - 1
    k = max(0, min(k, len(traj) - 1))
    path = np.asarray(homography.to_image(traj[: k + 1, 1:3])).round().astype(np.int32)
    if len(path) > 1:
        cv2.polylines(image, [path], False, colour, 2, cv2.LINE_AA)
    p = traj[k, 1:3]
    j = min(k + 1, len(traj) - 1)
    step = traj[j, 1:3] - traj[max(j - 1, 0), 1:3]
    heading = step / np.linalg.norm(step) if np.linalg.norm(step) > 1e-9 else np.array([1.0, 0])
    a = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    body = p + radius * np.stack([np.cos(a), np.sin(a)], axis=1)
    poly = np.asarray(homography.to_image(body)).round().astype(np.int32)
    cv2.fillPoly(image, [poly], colour)
    cv2.polylines(image, [poly], True, (0, 0, 0), 1, cv2.LINE_AA)
    tip = np.asarray(homography.to_image(np.array([p, p + 2.2 * radius * heading])))
    tip = tip.round().astype(np.int32)
    cv2.arrowedLine(image, tuple(tip[0]), tuple(tip[1]), (0, 0, 0), 2, cv2.LINE_AA, tipLength=0.4)
    cv2.putText(image, f"robot: {name}", (int(tip[0][0]) + 8, int(tip[0][1]) - 8),
                cv2.FONT_HERSHEY_SIMPLEX, 0.45, colour, 2, cv2.LINE_AA)  # fmt: skip


def render_episode(
    spec: Any,
    tracks: Tracks,
    homography: Any,
    episode: replay.Episode,
    trajectories: dict[str, np.ndarray],
    labels: dict[int, str],
    paths: Sequence[Path],
    *,
    time_offset: float = 0.0,
    robot_radius: float = 0.3,
) -> list[Path]:
    """The episode over the real frames, into each of `paths` (.mp4 at full size, .gif every
    second frame 400 px wide): tracked people by label with their comfort discs, the robots,
    start and goal, a legend and the time; `time_offset`: tracks time − video time."""
    end = episode.start_time + max(float(tr[-1, 0]) for tr in trajectories.values())
    overlay = Overlay(homography)
    frames = _core.FrameSource(spec.path, spec.fps or 0.0)
    videos = [VideoOut(p, frames.info.fps, gif_stride=2, gif_width=400) for p in paths]
    start_px, goal_px = np.asarray(
        homography.to_image(np.array([episode.start, episode.goal]))
    ).round().astype(np.int32)  # fmt: skip
    with contextlib.ExitStack() as stack:
        outs = [stack.enter_context(v.open()) for v in videos]
        while (got := frames.read()) is not None:
            index, t_video, image = got
            t = t_video + time_offset
            if t < episode.start_time - 1e-9:
                continue
            if t > end + 1.0:
                break
            img = overlay.draw(image, t, _frame_rows(tracks, index + 1), labels)
            cv2.circle(img, tuple(start_px), 6, (0, 0, 0), -1)
            cv2.drawMarker(img, tuple(goal_px), (0, 0, 0), cv2.MARKER_STAR, 18, 2)
            for name, traj in trajectories.items():
                _draw_robot(img, homography, traj, t - episode.start_time, name, robot_radius)
            y = img.shape[0] - 12
            for name in trajectories:
                colour = ROBOT_BGR.get(name, OTHER_ROBOT_BGR)
                cv2.putText(img, f"robot {name}", (8, y), cv2.FONT_HERSHEY_SIMPLEX, 0.5,
                            colour, 2, cv2.LINE_AA)  # fmt: skip
                y -= 18
            for out in outs:
                out.write(img)
    return list(paths)


def main(
    out: Path,
    video: str | Path,
    *,
    homography_path: Path | None = None,
    episodes: int = 10,
    planners: Sequence[str] = ("gvo", "proxemic"),
    seed: int = 0,
    detector: str = "fused",
    gif: bool = True,
    progress: bool = True,
) -> list[Path]:
    """Tracks `video`, runs the planners on the tracked crowd and writes the metrics and the
    showcase episode over the real frames (an animated GIF) into `out`; returns the files."""
    from emonav.perception import calibration

    spec = resolve_source(video)
    if homography_path is not None:
        homography = calibration.load(homography_path).to_core_homography()
    elif spec.gt is not None:
        homography = calibration.calibrate_from_mot(spec.gt).to_core_homography()
    else:
        raise ValueError(f"{video}: no ground truth to fit a homography to: give --homography")
    run = track_against_truth(spec, homography, detector, progress=progress)
    tracks, perceived, offset = run.tracks, run.perceived, run.time_offset
    world = run.truth if run.truth is not None else perceived
    judged = (
        f"the ground truth ({spec.gt})"
        if run.truth is not None
        else "the tracker's own tracks (no ground truth)"
    )
    print(f"{tracks.frames} frames, {tracks.num_tracks} tracks at {tracks.ms_per_frame:.0f} ms "
          f"a frame; the robots plan on the tracks and are judged against {judged}",
          flush=True)  # fmt: skip
    eps = replay.generate_episodes(world, episodes, seed=seed)
    labels = nav.evaluation_labels(world)
    seen_labels = nav.evaluation_labels(perceived)
    report, results = nav.run(
        world, eps, list(planners), labels=labels, progress=progress,
        perceived=perceived if world is not perceived else None,
    )  # fmt: skip
    print(nav.format_table(report))
    report["perception"] = {"video": spec.path, "frames": tracks.frames,
                            "tracks": tracks.num_tracks, "ms_per_frame": tracks.ms_per_frame,
                            "judged_against": judged}  # fmt: skip
    written = [io.write_json(out / f"video_{spec.name}_metrics.json", _finite(report))]
    if gif:
        k = showcase_episode(report, list(planners))
        shown = [n for n in planners if n in ROBOT_BGR] or list(planners)[:2]
        print(f"rendering episode {k} over the frames", file=sys.stderr, flush=True)
        stem = out / f"video_{spec.name}_episode_{k:03d}"
        written += render_episode(
            spec, tracks, homography, eps[k], {n: results[n][k][1] for n in shown}, seen_labels,
            [stem.with_suffix(".mp4"), stem.with_suffix(".gif")], time_offset=offset,
        )  # fmt: skip
    return written
