"""`bench perf`'s two tracking figures with a detector or tracker field changed, measured side by
side with the defaults in one process (interleaved), so that a change's cost is read on the same
machine load. Issue #16.

  .venv/bin/python docs/experiments/tracking_speed.py --set fused.foot_search=0 \
      --set tracking.direction_weight=0.2 [--repeats 3]

Prints, for the defaults and the variant, `tracker_us_per_frame_50` (fastest of 5) and
`track_ms_per_frame_768x576` (60 PETS09 frames, median of the repeats).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from emonav import _core
from emonav.bench.track import crowd_detections, pets09_frames


def perception_params(sets: list[str]) -> _core.PerceptionParams:
    params = _core.PerceptionParams()
    for kv in sets:
        key, value = kv.split("=")
        part, field = key.split(".")
        owner = params.tracking if part == "tracking" else getattr(params.detection, part)
        setattr(owner, field, type(getattr(owner, field))(float(value)))
    return params


def track_ms(frames: list, params: _core.PerceptionParams) -> float:
    perception = _core.Perception(params, None)
    t0 = time.perf_counter()
    for k, image in enumerate(frames):
        perception.process(image, k / 7.0)
    return 1000 * (time.perf_counter() - t0) / len(frames)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--set", action="append", default=[], help="part.field=value")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    _core.set_opencv_threads(1)
    variants = {"defaults": perception_params([]), "variant": perception_params(args.set)}
    crowd = crowd_detections()
    h = _core.Homography(np.diag([0.01, 0.01, 1.0]))
    images = pets09_frames(60)
    ms: dict[str, list[float]] = {k: [] for k in variants}
    us: dict[str, float] = {}
    for _ in range(args.repeats):
        for name, params in variants.items():
            s = _core._time_tracker(params.tracking, h, crowd, 1 / 30, 5)
            us[name] = min(us.get(name, float("inf")), 1e6 * s)
            ms[name].append(track_ms(images, params))
    for name in variants:
        print(
            f"{name}: tracker_us_per_frame_50 {us[name]:.1f}  track_ms_per_frame_768x576 "
            f"{statistics.median(ms[name]):.1f} (runs {', '.join(f'{m:.1f}' for m in ms[name])})"
        )
    print("variant:", " ".join(args.set))


if __name__ == "__main__":
    main()
