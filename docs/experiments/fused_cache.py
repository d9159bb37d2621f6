"""Cache emonav's own detections ("fused", default parameters) on PETS09-S2L1 frames 1-400 (or
another MOTChallenge folder with `img1/`), so that tracker variants can be scored in seconds
(tracking_ablation.py) instead of re-running the detector (about 3 minutes a pass on one thread
here). Issue #16.

  .venv/bin/python docs/experiments/fused_cache.py --out /tmp/pets09_fused_t1.npz [--threads N] \
      [--data FOLDER] [--set fused.foot_search=0 ...]

The npz holds `dets` (K, 6): frame (1-based), x, y, w, h, score. `--threads 0` leaves OpenCV's
own thread count (2 on this machine): two such passes differed in one score of frame 68 (see
tracking.md, "Determinism"); with `--threads 1` (the default) every pass is the same.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import cv2
import numpy as np

from emonav import _core
from emonav.datasets.registry import find_data_root


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--threads", type=int, default=1, help="OpenCV threads; 0: OpenCV's default")
    ap.add_argument("--last", type=int, default=0, help="last frame; 0: every image")
    ap.add_argument("--data", type=Path, default=None, help="sequence folder (default PETS09)")
    ap.add_argument("--set", nargs="*", default=[], help="DetectorParams fields: part.field=value")
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    if args.threads:
        _core.set_opencv_threads(args.threads)
    seq = args.data or find_data_root(None) / "video" / "PETS09-S2L1"
    folder = seq / "img1"
    last = args.last or len(list(folder.glob("*.jpg")))
    params = _core.DetectorParams()
    for kv in args.set:
        key, value = kv.split("=")
        part, field = key.split(".")
        owner = getattr(params, part)
        setattr(owner, field, type(getattr(owner, field))(float(value)))
        setattr(params, part, owner)
    detector = _core.make_detector("fused", params)
    rows = []
    t0 = time.perf_counter()
    for f in range(1, last + 1):
        image = cv2.imread(str(folder / f"{f:06d}.jpg"), cv2.IMREAD_COLOR)
        if image is None:
            sys.exit(f"{folder}: no frame {f}")
        d = detector.detect(image)
        rows.append(np.column_stack([np.full(len(d), f), d]))
    np.savez(Path(args.out), dets=np.concatenate(rows))
    print(f"{_core.opencv_threads()} threads, {time.perf_counter() - t0:.0f} s", file=sys.stderr)


if __name__ == "__main__":
    main()
