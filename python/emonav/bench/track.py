"""Perception speed for `emonav bench perf`: `track_ms_per_frame_768x576`, detection + tracking
+ projection of one PETS09-S2L1 frame (768 × 576) with the default detector, OpenCV on one
thread. Frames are decoded before timing (decoding is the camera driver's work); the figure is
the median over repetitions of the mean over the frames, the background model learnt afresh in
each repetition (so its first frames, which see more foreground, are included)."""

from __future__ import annotations

import statistics
import time
from pathlib import Path

import cv2
import numpy as np

from emonav import _core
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


def perf_figures(repeats: int, frames: int = 60) -> tuple[dict[str, float], str]:
    """({"track_ms_per_frame_768x576": ms}, a note) — no figure without the data folder."""
    try:
        images = pets09_frames(frames)
    except FileNotFoundError as exc:
        return {}, f"no perception figure: {exc}"
    ms = track_ms_per_frame(images, repeats=max(1, min(repeats, 3)))
    return {"track_ms_per_frame_768x576": ms}, f"{len(images)} PETS09 frames"
