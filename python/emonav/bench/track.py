"""Perception speed for `emonav bench perf`.

`track_ms_per_frame_768x576`: detection + tracking + projection of one PETS09-S2L1 frame
(768 × 576) with the default detector, OpenCV on one thread. Frames are decoded before timing
(decoding is the camera driver's work); the figure is the median over repetitions of the mean
over the frames, the background model learnt afresh in each repetition (so its first frames,
which see more foreground, are included).

`tracker_us_per_frame_50`: microseconds per frame of `Tracker.update` alone (association and
both Kalman filters, timed in C++), on a synthetic 30 fps scene of 50 people
(`crowd_detections`).
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path

import cv2
import numpy as np

from emonav import _core
from emonav._validate import FloatArray
from emonav.datasets.registry import find_data_root

PETS09 = Path("video/PETS09-S2L1")


def pets09_frames(count: int, data_root: str | Path | None = None) -> list[np.ndarray]:
    """The first `count` frames of PETS09-S2L1 (BGR); FileNotFoundError naming the folder."""
    folder = find_data_root(data_root) / PETS09 / "img1"
    paths = sorted(folder.glob("*.jpg"))[:count]
    if not paths:
        raise FileNotFoundError(f"{folder}: no PETS09-S2L1 frames")
    images = []
    for p in paths:
        image = cv2.imread(str(p), cv2.IMREAD_COLOR)
        if image is None:
            raise ValueError(f"{p}: not a readable image")
        images.append(np.asarray(image))
    return images


def track_ms_per_frame(
    frames: list[np.ndarray], *, detector: str = "fused", repeats: int = 3, fps: float = 7.0
) -> float:
    """Median over `repeats` of the mean milliseconds per frame of Perception.process."""
    previous = _core.opencv_threads()
    _core.set_opencv_threads(1)
    try:
        means = []
        for _ in range(repeats):
            params = _core.PerceptionParams()
            params.detector = detector
            perception = _core.Perception(params, None)
            t0 = time.perf_counter()
            for k, image in enumerate(frames):
                perception.process(image, k / fps)
            means.append(1000 * (time.perf_counter() - t0) / len(frames))
        return statistics.median(means)
    finally:
        _core.set_opencv_threads(previous)


def crowd_detections(
    n: int = 50, frames: int = 300, fps: float = 30.0, seed: int = 16
) -> list[FloatArray]:
    """Detections (N, 5) [x, y, w, h, score] per frame of n people walking in a 1920 × 1080 image.

    Each person starts at a random place with a random velocity (≤ 80 px/s each way), bouncing
    off the borders; height 80–160 px, width height / 3 (the HOG body box); each box jittered by
    2 px, 5 % missed per frame, one in ten scoring 0.3 (ByteTrack's second stage), the rest 0.6–1.
    Deterministic for a seed.
    """
    rng = np.random.default_rng(seed)
    size = np.array([1920.0, 1080.0])
    h = rng.uniform(80, 160, n)
    w = h / 3
    low = np.array([0.0, 0.0])
    pos = rng.uniform(low, size - 200, (n, 2))
    vel = rng.uniform(-80, 80, (n, 2))
    out: list[FloatArray] = []
    for _ in range(frames):
        seen = rng.random(n) >= 0.05
        score = np.where(rng.random(n) < 0.1, 0.3, rng.uniform(0.6, 1.0, n))
        jitter = rng.normal(0, 2, (n, 2))
        boxes = np.column_stack([pos + jitter, w, h, score])[seen]
        out.append(np.ascontiguousarray(boxes))
        pos = pos + vel / fps
        bounce = (pos < 0) | (pos > size - np.column_stack([w, h]))
        vel = np.where(bounce, -vel, vel)
    return out


def tracker_figures(repeats: int = 5) -> dict[str, float]:
    """``tracker_us_per_frame_50``: µs per `Tracker.update` on `crowd_detections` (50 people,
    300 frames at 30 fps, ground filters through a 1 cm/px homography), the fastest of `repeats`
    runs."""
    frames = crowd_detections()
    h = _core.Homography(np.diag([0.01, 0.01, 1.0]))
    s = _core._time_tracker(_core.TrackerParams(), h, frames, 1 / 30, repeats)
    return {"tracker_us_per_frame_50": 1e6 * s}


def perf_figures(repeats: int, frames: int = 60) -> tuple[dict[str, float], str]:
    """({"tracker_us_per_frame_50": µs, "track_ms_per_frame_768x576": ms}, a note); the second
    needs the data folder."""
    figures = tracker_figures(repeats)
    try:
        images = pets09_frames(frames)
    except FileNotFoundError as exc:
        return figures, f"no track_ms_per_frame_768x576: {exc}"
    figures["track_ms_per_frame_768x576"] = track_ms_per_frame(
        images, repeats=max(1, min(repeats, 3))
    )
    return figures, f"{len(images)} PETS09 frames"
