"""Score `_core.Tracker` on cached detections of PETS09-S2L1 (fused_cache.py) with emonav's own
evaluation (`evaluate_tracks`: motmetrics + TrackEval HOTA, flag-0 boxes as don't-care), the
homography fitted to the ground truth's world columns, as `emonav bench track` does. Issue #16.

  .venv/bin/python docs/experiments/tracking_ablation.py --dets /tmp/pets09_fused_t1.npz \
      [--set field=value ...] [--step 2] [--analyse] [--data FOLDER]

--data scores another MOTChallenge folder (frame rate and image size from its seqinfo.ini, its
own gt/gt.txt and homography fitted to it, every frame that has an image), e.g. the 3.5 fps and
×0.75 folders of pets09_variants.py with detections cached on them by fused_cache.py --data;

--set overrides TrackerParams fields; --step 2 feeds every second frame's detections at 3.5 fps
(the detector itself still ran at 7 fps, so this checks the tracker's time handling, not a
3.5 fps camera); --analyse prints, per track id, the ground-truth people it followed and when.
With the same detections and parameters the tracker's output equals `emonav bench track`'s.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from emonav import _core
from emonav.datasets.mot import read_seqinfo
from emonav.datasets.registry import find_data_root
from emonav.perception import calibration
from emonav.perception.evaluate import _clear_and_identity, _preprocess, _rows_of, evaluate_tracks
from emonav.perception.mot_io import MotBoxes, read_gt, read_tracks


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--dets", required=True)
    ap.add_argument("--set", nargs="*", default=[])
    ap.add_argument("--step", type=int, default=1)
    ap.add_argument("--analyse", action="store_true")
    ap.add_argument("--bias", action="store_true", help="print the box-bottom and ground bias")
    ap.add_argument("--data", type=Path, default=None, help="sequence folder (default PETS09)")
    args = ap.parse_args()
    seq = args.data or find_data_root(None) / "video" / "PETS09-S2L1"
    info = read_seqinfo(seq / "seqinfo.ini")
    fps = float(info["framerate"])
    n_frames = len(list((seq / "img1").glob("*.jpg")))
    dets = np.load(args.dets)["dets"]
    params = _core.TrackerParams()
    for kv in args.set:
        key, value = kv.split("=")
        current = getattr(params, key)
        setattr(
            params,
            key,
            value == "True" if isinstance(current, bool) else type(current)(float(value)),
        )
    tracker = _core.Tracker(
        params, calibration.calibrate_from_mot(seq / "gt" / "gt.txt").to_core_homography()
    )
    tracker.set_image_size(float(info["imwidth"]), float(info["imheight"]))  # as Perception does
    frames = list(range(1, n_frames + 1, args.step))
    rows = []
    for k, f in enumerate(frames):
        out = tracker.update(k * args.step / fps, np.ascontiguousarray(dets[dets[:, 0] == f, 1:6]))
        for i, b, p in zip(out.ids, out.boxes, out.positions, strict=True):
            rows.append([k + 1, i, *b, 1, p[0], p[1], 0])
    gt_table = np.loadtxt(seq / "gt" / "gt.txt", delimiter=",")
    gt_table = gt_table[(gt_table[:, 0] - 1) % args.step == 0]
    gt_table[:, 0] = (gt_table[:, 0] - 1) // args.step + 1
    with tempfile.TemporaryDirectory() as tmp:
        np.savetxt(Path(tmp) / "t.txt", np.array(rows), delimiter=",", fmt="%.6f")
        np.savetxt(Path(tmp) / "gt.txt", gt_table, delimiter=",", fmt="%.6f")
        tracks, gt = read_tracks(Path(tmp) / "t.txt"), read_gt(Path(tmp) / "gt.txt")
    m = evaluate_tracks(gt, tracks, frames=(1, len(frames)))
    print(
        f"MOTA {m.mota:.4f} IDF1 {m.idf1:.4f} HOTA {m.hota:.4f} ID sw. {m.id_switches} "
        f"FP {m.false_positives} FN {m.misses} ids {m.track_ids} "
        f"ground {m.ground_error_median_m:.3f} m  {' '.join(args.set)}"
    )
    if args.bias:
        print_bias(gt, tracks, len(frames))
    if args.analyse:
        pre = _preprocess(gt, tracks, 1, len(frames), 0.5)
        _, events = _clear_and_identity(pre, gt, tracks, 0.5)
        events = events[events.Type.isin(["MATCH", "SWITCH"])]
        frame = events.index.get_level_values("FrameId").to_numpy()
        for hid in np.unique(events.HId):
            sel = events.HId.to_numpy() == hid
            spans: list[list[int]] = []
            for o, f in zip(events.OId.to_numpy()[sel], frame[sel], strict=True):
                if spans and spans[-1][0] == o:
                    spans[-1][2] = int(f)
                else:
                    spans.append([int(o), int(f), int(f)])
            print(f"track {int(hid)}: " + " ".join(f"person {o} {a}-{b}" for o, a, b in spans))


def print_bias(gt: MotBoxes, tracks: MotBoxes, n_frames: int) -> None:
    """Over the matched pairs: the median of (track box bottom − ground truth's) / the ground
    truth's height (> 0: the track's bottom lower in the image), its spread (half the 16-84 %
    range), and the signed median ground error (track − ground truth) [m]."""
    pre = _preprocess(gt, tracks, 1, n_frames, 0.5)
    _, events = _clear_and_identity(pre, gt, tracks, 0.5)
    pairs = events[events.Type.isin(["MATCH", "SWITCH"])]
    frame = pairs.index.get_level_values("FrameId").to_numpy(dtype=np.int64)
    g = _rows_of(gt, frame, pairs.OId.to_numpy(dtype=np.int64))
    t = _rows_of(tracks, frame, pairs.HId.to_numpy(dtype=np.int64))
    gb, tb = gt.boxes[g], tracks.boxes[t]
    rel = (tb[:, 1] + tb[:, 3] - gb[:, 1] - gb[:, 3]) / gb[:, 3]
    lo, hi = np.percentile(rel, [16, 84])
    err = tracks.world[t] - gt.world[g]
    ok = np.isfinite(err).all(axis=1)
    dx, dy = np.median(err[ok], axis=0)
    print(
        f"box bottom - gt: median {100 * np.median(rel):+.1f} % of the height "
        f"(spread {50 * (hi - lo):.1f} %); signed median ground error ({dx:+.3f}, {dy:+.3f}) m "
        f"over {len(rel)} pairs"
    )


if __name__ == "__main__":
    main()
