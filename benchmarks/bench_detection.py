"""Person detectors on PETS09-S2L1: precision and recall at IoU ≥ 0.5 against gt/gt.txt, and
milliseconds per frame on one OpenCV thread.

Ground-truth rows with flag (column 7) 0 are "ignore": a detection matched to one is neither a
true nor a false positive. Matching per frame is optimal (Hungarian on IoU) against the counted
boxes first, then the remaining detections against the ignored ones. Frames are decoded before
timing starts; the time is that of `detect` alone.

    .venv/bin/python benchmarks/bench_detection.py [--data DIR] [--frames 400] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import linear_sum_assignment

from emonav import _core
from emonav.datasets import find_data_root


@dataclass
class Row:
    detector: str
    variant: str
    precision: float
    recall: float
    precision_high: float  # detections scoring ≥ 0.5 only (a tracker's first stage)
    recall_high: float
    detections_per_frame: float
    ms_per_frame: float  # wall clock
    cpu_ms_per_frame: float  # this thread's CPU time (less disturbed by other loads on the machine)


def iou_matrix(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """IoU of every box of a (N, 4) with every box of b (M, 4), [x, y, w, h]."""
    if len(a) == 0 or len(b) == 0:
        return np.zeros((len(a), len(b)))
    x0 = np.maximum(a[:, None, 0], b[None, :, 0])
    y0 = np.maximum(a[:, None, 1], b[None, :, 1])
    x1 = np.minimum(a[:, None, 0] + a[:, None, 2], b[None, :, 0] + b[None, :, 2])
    y1 = np.minimum(a[:, None, 1] + a[:, None, 3], b[None, :, 1] + b[None, :, 3])
    inter = np.clip(x1 - x0, 0, None) * np.clip(y1 - y0, 0, None)
    union = (a[:, 2] * a[:, 3])[:, None] + (b[:, 2] * b[:, 3])[None, :] - inter
    return np.where(union > 0, inter / np.where(union > 0, union, 1), 0.0)


def match(
    dets: np.ndarray, counted: np.ndarray, ignored: np.ndarray, thr: float = 0.5
) -> tuple[int, int, int]:
    """(true positives, false positives, misses) of one frame."""
    overlap = iou_matrix(dets, counted)
    rows, cols = (
        linear_sum_assignment(-overlap) if overlap.size else (np.array([], int), np.array([], int))
    )
    good = overlap[rows, cols] >= thr
    tp = int(good.sum())
    rest = np.setdiff1d(np.arange(len(dets)), rows[good])
    extra = iou_matrix(dets[rest], ignored)
    if extra.size:
        r, c = linear_sum_assignment(-extra)
        n_ignored = int((extra[r, c] >= thr).sum())
    else:
        n_ignored = 0
    return tp, len(rest) - n_ignored, len(counted) - tp


def evaluate(
    name: str,
    variant: str,
    params: _core.DetectorParams,
    frames: list[np.ndarray],
    gt: np.ndarray,
    stride: int = 1,
) -> tuple[Row, list[np.ndarray]]:
    """One detector over the frames; a stateless one ("hog", "onnx") may skip to every
    `stride`-th frame (frames 1, 1 + stride, ...)."""
    detector = _core.make_detector(name, params)
    all_dets: list[np.ndarray] = []
    elapsed = cpu = 0.0
    numbers = list(range(0, len(frames), stride if name in ("hog", "onnx") else 1))
    for k in numbers:
        image = frames[k]
        t0, c0 = time.perf_counter(), time.thread_time()
        all_dets.append(detector.detect(image))
        elapsed += time.perf_counter() - t0
        cpu += time.thread_time() - c0
    totals = np.zeros((2, 3), int)
    for k, dets in zip(numbers, all_dets, strict=True):
        rows = gt[gt[:, 0] == k + 1]
        counted, ignored = rows[rows[:, 6] != 0, 2:6], rows[rows[:, 6] == 0, 2:6]
        totals[0] += match(dets[:, :4], counted, ignored)
        high = dets[dets[:, 4] >= 0.5]
        totals[1] += match(high[:, :4], counted, ignored)

    def pr(t: np.ndarray) -> tuple[float, float]:
        return float(t[0] / max(1, t[0] + t[1])), float(t[0] / max(1, t[0] + t[2]))

    p, r = pr(totals[0])
    ph, rh = pr(totals[1])
    n = len(numbers)
    per_frame = sum(len(d) for d in all_dets) / n
    row = Row(name, variant, p, r, ph, rh, per_frame, 1000 * elapsed / n, 1000 * cpu / n)
    return row, all_dets


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--data", type=Path, help="the sequence folder (default: <data>/video/PETS09-S2L1)"
    )
    parser.add_argument(
        "--frames", type=int, default=400, help="frames from the first (default 400)"
    )
    parser.add_argument("--threads", type=int, default=1, help="OpenCV threads (default 1)")
    parser.add_argument(
        "--detectors", default="hog,mog2,fused", help="comma-separated registry names"
    )
    parser.add_argument(
        "--upscales", default="1.2,1.6,2.0", help="extra HOG runs at these upscales ('' for none)"
    )
    parser.add_argument(
        "--variant-stride",
        type=int,
        default=1,
        help="the extra HOG runs on every k-th frame only (default 1)",
    )
    parser.add_argument("--json", type=Path, help="write the rows as JSON here")
    args = parser.parse_args(argv)

    seq = args.data or find_data_root() / "video" / "PETS09-S2L1"
    if not (seq / "img1").is_dir() or not (seq / "gt" / "gt.txt").is_file():
        print(f"bench_detection: {seq} has no img1/ or gt/gt.txt", file=sys.stderr)
        return 2
    _core.set_opencv_threads(args.threads)
    source = _core.FrameSource(str(seq / "img1"), 7.0)
    frames: list[np.ndarray] = []
    while len(frames) < args.frames and (item := source.read()) is not None:
        frames.append(item[2])
    gt = np.loadtxt(seq / "gt" / "gt.txt", delimiter=",")

    runs: list[tuple[str, str, _core.DetectorParams, int]] = []
    for name in args.detectors.split(","):
        runs.append((name, "default", _core.DetectorParams(), 1))
    for u in filter(None, args.upscales.split(",")):
        params = _core.DetectorParams()
        params.hog.upscale = float(u)
        runs.append(("hog", f"upscale {u}", params, args.variant_stride))
    raw = _core.DetectorParams()
    raw.hog.upscale = 1.6
    raw.hog.body_box = False
    runs.append(("hog", "upscale 1.6, raw windows", raw, args.variant_stride))

    rows = []
    for name, variant, params, stride in runs:
        rows.append(evaluate(name, variant, params, frames, gt, stride)[0])
        if stride > 1:
            rows[-1].variant += f" (1/{stride})"
        print(f"  {name} {variant}: done", file=sys.stderr, flush=True)
    print(f"PETS09-S2L1 frames 1-{len(frames)}, {args.threads} OpenCV thread(s), IoU >= 0.5")
    head = ("P", "R", "P>=.5", "R>=.5", "det/fr", "ms/fr", "cpu ms")
    print(f"{'detector':9} {'variant':32}" + "".join(f" {h:>7}" for h in head))
    for r in rows:
        values = (r.precision, r.recall, r.precision_high, r.recall_high)
        timing = (r.detections_per_frame, r.ms_per_frame, r.cpu_ms_per_frame)
        print(
            f"{r.detector:9} {r.variant:32}"
            + "".join(f" {v:7.3f}" for v in values)
            + "".join(f" {v:7.1f}" for v in timing)
        )
    if args.json:
        args.json.write_text(
            json.dumps([asdict(r) for r in rows], indent=2) + "\n", encoding="utf-8"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
