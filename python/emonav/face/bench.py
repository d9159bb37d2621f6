"""Speed of the face channel, for `emonav bench perf`."""

from __future__ import annotations

import time

import numpy as np
import torch

from emonav.face.classifier import FaceClassifier

__all__ = ["face_ms_per_face_b16"]


def face_ms_per_face_b16(
    *, weights: str = "emonav", threads: int = 1, repeats: int = 50, warmup: int = 5
) -> float:
    """Milliseconds per face to classify batches of 16 face crops on the CPU.

    Times `FaceClassifier.classify` on 16 random 64×64 uint8 crops — preprocessing (scaling to
    [−1, 1]), the mini-Xception and the 4-class restriction — with `threads` PyTorch threads
    (restored afterwards); the median over `repeats` calls, divided by 16.
    """
    if threads < 1 or repeats < 1 or warmup < 0:
        raise ValueError(
            f"need threads ≥ 1, repeats ≥ 1, warmup ≥ 0; got {threads}, {repeats}, {warmup}"
        )
    clf = FaceClassifier.load(weights)
    crops = np.random.default_rng(0).integers(0, 256, (16, 64, 64), dtype=np.uint8)
    before = torch.get_num_threads()
    torch.set_num_threads(threads)
    try:
        for _ in range(warmup):
            clf.classify(crops)
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            clf.classify(crops)
            times.append(time.perf_counter() - t0)
    finally:
        torch.set_num_threads(before)
    return float(np.median(times)) * 1000.0 / 16
