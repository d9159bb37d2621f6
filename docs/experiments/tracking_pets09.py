"""Score emonav's tracker on PETS09-S2L1 frames 1-400 from cached HOG detections (issue #16).

Detections come from docs/experiments/hog_cache.py (the cv2 wheel's HOG, not emonav's detector,
so that the tracker could be tuned while the detector was being written). Metrics: motmetrics
(CLEAR MOT and identity), with our own IoU distance matrix (motmetrics 1.4's iou_matrix breaks on
NumPy 2); tracker boxes matched (IoU >= 0.5) to ground-truth rows of flag 0 (ignore regions) are
dropped before scoring, as the MOT15 evaluation does.

  python docs/experiments/tracking_pets09.py --dets /tmp/pets09_hog.npz [--step 2] [--scale 0.75]
      [--json out.json] [--set field=value ...]

--step 2 keeps every second frame (3.5 fps); --scale must match the scale the detections were
computed at (the ground-truth boxes and the homography's pixels are scaled alike).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import motmetrics as mm
import numpy as np
from scipy.optimize import linear_sum_assignment

from emonav import _core
from emonav.datasets.mot import gt_ground_pairs, read_gt_table

SEQ = Path("/work/shared/data/video/PETS09-S2L1")
FPS = 7.0


def iou_matrix(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """IoU of boxes (x, y, w, h): (len(a), len(b))."""
    if len(a) == 0 or len(b) == 0:
        return np.zeros((len(a), len(b)))
    ax2, ay2 = a[:, 0] + a[:, 2], a[:, 1] + a[:, 3]
    bx2, by2 = b[:, 0] + b[:, 2], b[:, 1] + b[:, 3]
    iw = np.clip(np.minimum(ax2[:, None], bx2) - np.maximum(a[:, None, 0], b[:, 0]), 0, None)
    ih = np.clip(np.minimum(ay2[:, None], by2) - np.maximum(a[:, None, 1], b[:, 1]), 0, None)
    inter = iw * ih
    union = (a[:, 2] * a[:, 3])[:, None] + b[:, 2] * b[:, 3] - inter
    return inter / union


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--dets", default="/tmp/pets09_hog.npz")
    ap.add_argument("--step", type=int, default=1)
    ap.add_argument("--scale", type=float, default=1.0)
    ap.add_argument("--last", type=int, default=400)
    ap.add_argument("--json")
    ap.add_argument("--set", nargs="*", default=[])
    args = ap.parse_args()

    dets = np.load(args.dets)["dets"]  # frame, x, y, w, h, score, raw weight
    table, _ = read_gt_table(SEQ / "gt" / "gt.txt")
    bottom, world = gt_ground_pairs(SEQ)
    cal = _core.calibrate(bottom * args.scale, world, _core.CalibrationParams())
    params = _core.TrackerParams()
    for kv in args.set:
        k, v = kv.split("=")
        setattr(
            params,
            k,
            type(getattr(params, k))(float(v) if v[0].isdigit() or v[0] == "." else v == "True"),
        )
    tracker = _core.Tracker(params, cal.homography)

    acc = mm.MOTAccumulator(auto_id=False)
    ground_err: list[float] = []
    spent = 0.0
    frames = list(range(1, args.last + 1, args.step))
    for f in frames:
        d = dets[dets[:, 0] == f, 1:6]
        t0 = time.perf_counter()
        out = tracker.update((f - 1) / FPS, np.ascontiguousarray(d))
        spent += time.perf_counter() - t0
        g = table[table[:, 0] == f]
        gboxes = g[:, 2:6] * args.scale
        boxes = out.boxes
        # Drop tracker boxes that cover ignore regions (gt flag 0).
        keep = np.ones(len(boxes), bool)
        ign = g[:, 6] == 0
        if ign.any() and len(boxes):
            iou = iou_matrix(boxes, gboxes)
            r, c = linear_sum_assignment(1 - iou)
            for i, j in zip(r, c):
                if iou[i, j] >= 0.5 and ign[j]:
                    keep[i] = False
        gi = ~ign
        iou = iou_matrix(gboxes[gi], boxes[keep])
        dist = np.where(iou >= 0.5, 1 - iou, np.nan)
        gids = g[gi, 1].astype(int)
        hids = out.ids[keep]
        acc.update(gids, hids, dist, frameid=f)
        # Ground error of this frame's matches.
        ev = acc.mot_events.loc[f]
        pos = dict(zip(hids.tolist(), out.positions[keep]))
        gw = dict(zip(gids.tolist(), g[gi, 7:9]))
        for _, e in ev[
            ev.Type.isin(["MATCH", "SWITCH", "TRANSFER", "ASCEND", "MIGRATE"])
        ].iterrows():
            if not np.isnan(e.OId) and not np.isnan(e.HId):
                ground_err.append(float(np.linalg.norm(pos[int(e.HId)] - gw[int(e.OId)])))
    mh = mm.metrics.create()
    s = mh.compute(
        acc,
        metrics=[
            "mota",
            "idf1",
            "num_switches",
            "num_false_positives",
            "num_misses",
            "precision",
            "recall",
            "num_objects",
            "mostly_tracked",
            "num_unique_objects",
        ],
        name="pets09",
    )
    res = {k: float(s[k].iloc[0]) for k in s.columns}
    res.update(
        frames=len(frames),
        step=args.step,
        scale=args.scale,
        ground_error_median_m=float(np.median(ground_err)),
        tracker_ms_per_frame=1e3 * spent / len(frames),
        params={
            k: getattr(params, k) for k in dir(params) if not k.startswith("_") and k != "validate"
        },
    )
    print(
        json.dumps(
            {
                k: (round(v, 4) if isinstance(v, float) else v)
                for k, v in res.items()
                if k != "params"
            }
        )
    )
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=2) + "\n")


if __name__ == "__main__":
    main()
