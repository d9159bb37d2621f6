"""Tracking metrics against MOTChallenge ground truth, from maintained libraries.

- CLEAR MOT (MOTA, MOTP, FP, misses, ID switches) and identity metrics (IDF1) by ``motmetrics``
  1.4.0 on an IoU distance matrix built here (its ``iou_matrix`` calls ``np.asfarray``, gone
  in NumPy 2): distance 1 − IoU, no pairing (NaN) where IoU < `iou_threshold`.
- HOTA (with DetA, AssA, LocA) by TrackEval 1.3.0's ``HOTA.eval_sequence`` on the per-frame IoU
  similarities; HOTA is the mean over its localisation thresholds α = 0.05 … 0.95, as TrackEval
  reports it (it has no single IoU threshold).
- Ignored ground truth (flag 0, or a MOT16+ class other than pedestrian) follows TrackEval's
  MOTChallenge preprocessing (``MotChallenge2DBox.get_preprocessed_seq_data``), applied once
  for both libraries: per frame, tracker boxes are matched to *all* ground-truth boxes by the
  Hungarian algorithm on IoU (pairs below `iou_threshold` zeroed; TrackEval: 0.5, the default),
  tracker boxes matched to an ignored box are removed, then the ignored boxes are removed. So an
  ignored box is no miss and a tracker box on it no false positive. (TrackEval removes matched
  tracker boxes only for its distractor classes and not at all for MOT15, where a box on a
  flag-0 person counts as a false positive; here every ignored box is a don't-care region.)
- Ground-plane error: for every matched pair (motmetrics MATCH and SWITCH events, the
  correspondences MOTP averages), the distance between the track's ground position and the
  ground truth's world columns. The track's position is its file's world columns, or, for rows
  without them and a `homography` given, its box's bottom centre through the homography.

The result type, :class:`~emonav.perception.track_metrics.TrackMetrics`, is in
:mod:`emonav.perception.track_metrics` (re-exported here).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linear_sum_assignment

from emonav.datasets.homography import apply_homography, as_homography
from emonav.datasets.mot import read_seqinfo
from emonav.perception.mot_io import MotBoxes, TrackerOutput, as_boxes, read_gt
from emonav.perception.track_metrics import JSON_KEYS, TrackMetrics

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

_EPS = float(np.finfo(float).eps)  # TrackEval's tolerance on similarity thresholds


def box_iou(a: Any, b: Any) -> FloatArray:
    """(N, M) intersection over union of (N, 4) and (M, 4) boxes ``[left, top, width, height]``;
    0 for pairs whose union is empty."""
    a = np.asarray(a, dtype=float).reshape(-1, 4)
    b = np.asarray(b, dtype=float).reshape(-1, 4)
    lo = np.maximum(a[:, None, :2], b[None, :, :2])
    hi = np.minimum(a[:, None, :2] + a[:, None, 2:], b[None, :, :2] + b[None, :, 2:])
    inter = np.prod(np.clip(hi - lo, 0.0, None), axis=2)
    union = (a[:, 2] * a[:, 3])[:, None] + (b[:, 2] * b[:, 3])[None, :] - inter
    iou: FloatArray = np.divide(inter, union, out=np.zeros_like(inter), where=union > 0)
    return iou


@dataclass(frozen=True)
class _Frame:
    """One frame after the ignore preprocessing: rows into the gt / tracks tables (evaluated
    boxes only) and their (G, H) IoU."""

    frame: int
    gt_rows: IntArray
    track_rows: IntArray
    iou: FloatArray
    removed: int


def _preprocess(
    gt: MotBoxes, tracks: MotBoxes, first: int, last: int, threshold: float
) -> list[_Frame]:
    """Per frame: TrackEval's MOTChallenge preprocessing (see the module docstring)."""
    g_at, t_at = gt.frame_slices(), tracks.frame_slices()
    empty = slice(0, 0)
    out = []
    for f in range(first, last + 1):
        g, h = g_at.get(f, empty), t_at.get(f, empty)
        g_rows = np.arange(g.start, g.stop, dtype=np.int64)
        t_rows = np.arange(h.start, h.stop, dtype=np.int64)
        iou = box_iou(gt.boxes[g], tracks.boxes[h])
        ignored = gt.ignore[g]
        keep_t = np.ones(len(t_rows), dtype=bool)
        if ignored.any() and len(t_rows) > 0:
            score = np.where(iou < threshold - _EPS, 0.0, iou)
            rows, cols = linear_sum_assignment(-score)
            matched = score[rows, cols] > _EPS
            keep_t[cols[matched & ignored[rows]]] = False
        out.append(
            _Frame(
                f,
                g_rows[~ignored],
                t_rows[keep_t],
                iou[~ignored][:, keep_t],
                int((~keep_t).sum()),
            )
        )
    return out


def _clear_and_identity(
    frames: list[_Frame], gt: MotBoxes, tracks: MotBoxes, threshold: float
) -> tuple[dict[str, float], Any]:
    """motmetrics' summary (one row) and its event table."""
    import motmetrics as mm

    acc = mm.MOTAccumulator(auto_id=False)
    for fr in frames:
        distance = np.where(fr.iou >= threshold - _EPS, 1.0 - fr.iou, np.nan)
        acc.update(gt.ids[fr.gt_rows], tracks.ids[fr.track_rows], distance, frameid=fr.frame)
    names = [
        "num_frames",
        "mota",
        "motp",
        "precision",
        "recall",
        "idf1",
        "idp",
        "idr",
        "num_switches",
        "num_false_positives",
        "num_misses",
        "num_matches",
        "num_fragmentations",
        "mostly_tracked",
        "partially_tracked",
        "mostly_lost",
        "num_objects",
        "num_unique_objects",
        "num_predictions",
    ]
    summary = mm.metrics.create().compute(acc, metrics=names, name="seq")
    return {k: float(summary[k].iloc[0]) for k in names}, acc.mot_events


def _relabel(ids: list[IntArray]) -> tuple[list[IntArray], int]:
    """Ids mapped to 0 … K − 1 (TrackEval's contiguous labels), and K."""
    unique = np.unique(np.concatenate(ids)) if ids else np.zeros(0, np.int64)
    return [np.searchsorted(unique, i).astype(int) for i in ids], len(unique)


def _trackeval_data(frames: list[_Frame], gt: MotBoxes, tracks: MotBoxes) -> dict[str, Any]:
    """The preprocessed frames in the layout of TrackEval's ``eval_sequence`` (what its
    ``get_preprocessed_seq_data`` returns): per frame the ids, relabelled 0 … K − 1, and the
    (G, H) IoU similarities; the counts of ids and boxes."""
    gt_ids, num_gt_ids = _relabel([gt.ids[fr.gt_rows] for fr in frames])
    tr_ids, num_tr_ids = _relabel([tracks.ids[fr.track_rows] for fr in frames])
    return {
        "num_timesteps": len(frames),
        "num_gt_ids": num_gt_ids,
        "num_tracker_ids": num_tr_ids,
        "num_gt_dets": sum(len(fr.gt_rows) for fr in frames),
        "num_tracker_dets": sum(len(fr.track_rows) for fr in frames),
        "gt_ids": gt_ids,
        "tracker_ids": tr_ids,
        "similarity_scores": [fr.iou for fr in frames],
    }


def _hota(frames: list[_Frame], gt: MotBoxes, tracks: MotBoxes) -> dict[str, float]:
    """TrackEval's HOTA on the preprocessed frames: each field's mean over α."""
    from trackeval.metrics import HOTA

    res = HOTA().eval_sequence(_trackeval_data(frames, gt, tracks))
    return {k: float(np.mean(res[k])) for k in ("HOTA", "DetA", "AssA", "LocA")}


def _ground_error(
    events: Any, gt: MotBoxes, tracks: MotBoxes, homography: FloatArray | None
) -> tuple[FloatArray, str]:
    """(P,) ground distances [m] of the matched pairs that have both positions, and where the
    tracks' positions came from."""
    pairs = events[events.Type.isin(["MATCH", "SWITCH"])]
    frame = pairs.index.get_level_values("FrameId").to_numpy(dtype=np.int64)
    g_row = _rows_of(gt, frame, pairs.OId.to_numpy(dtype=np.int64))
    t_row = _rows_of(tracks, frame, pairs.HId.to_numpy(dtype=np.int64))
    track_xy = tracks.world[t_row]
    from_tracks: BoolArray = np.isfinite(track_xy[:, 0]) & np.isfinite(track_xy[:, 1])
    projected: BoolArray = np.zeros(len(t_row), dtype=bool)
    if homography is not None and not from_tracks.all():
        projected = ~from_tracks
        track_xy = track_xy.copy()
        track_xy[projected] = apply_homography(
            homography, tracks.bottom_centres()[t_row[projected]]
        )
    gt_xy = gt.world[g_row]
    ok = np.isfinite(gt_xy).all(axis=1) & np.isfinite(track_xy).all(axis=1)
    used_tracks, used_h = bool((ok & from_tracks).any()), bool((ok & projected).any())
    source = {(True, False): "tracks", (False, True): "homography"}.get(
        (used_tracks, used_h), "tracks+homography" if used_tracks else "none"
    )
    return np.hypot(*(track_xy[ok] - gt_xy[ok]).T), source


def _rows_of(boxes: MotBoxes, frame: IntArray, ids: IntArray) -> IntArray:
    """The row of each (frame, id) of `boxes` (sorted by frame, then id; every pair present)."""
    if frame.size == 0:
        return np.zeros(0, dtype=np.int64)
    low, span = int(boxes.ids.min()), int(boxes.ids.max() - boxes.ids.min()) + 1
    key = boxes.frame * span + (boxes.ids - low)  # increasing, as the rows are sorted
    want = frame * span + (ids - low)
    rows = np.searchsorted(key, want)
    assert (key[rows] == want).all(), "a matched pair names a box that is not there"
    return rows.astype(np.int64)


def _frame_range(frames: tuple[int, int] | None, gt: MotBoxes, tracks: MotBoxes) -> tuple[int, int]:
    if frames is None:
        both = np.concatenate([gt.frame, tracks.frame])
        if both.size == 0:
            raise ValueError("no frames to evaluate: the ground truth and the tracks are empty")
        return int(both.min()), int(both.max())
    first, last = frames
    if int(first) != first or int(last) != last or not 1 <= first <= last:
        raise ValueError(f"frames must be (first, last) with 1 ≤ first ≤ last, got {frames}")
    return int(first), int(last)


def evaluate_tracks(
    gt: MotBoxes | str | Path,
    tracks: MotBoxes | TrackerOutput | str | Path,
    *,
    frames: tuple[int, int] | None = None,
    homography: Any = None,
    iou_threshold: float = 0.5,
    sequence: str | None = None,
    ms_per_frame: float | None = None,
) -> TrackMetrics:
    """Scores `tracks` against the ground truth `gt` (boxes, or the paths of their files).

    Parameters
    ----------
    gt : MotBoxes or path
        Ground truth (:func:`~emonav.perception.mot_io.read_gt`: a ``gt.txt`` or a sequence
        folder).
    tracks : MotBoxes, TrackerOutput or path
        A tracker's output: boxes, a tracks file (:func:`~emonav.perception.mot_io.read_tracks`)
        or the tracker's in-memory rows (:class:`TrackerOutput`).
    frames : (first, last) or None
        Frames to evaluate, both included, 1-based; None: from the first to the last frame
        that holds a ground-truth or tracker box. Frames in the range with no box count.
    homography : (3, 3) array or None
        Image pixels → ground metres; used for the ground error of track rows without world
        columns (their box's bottom centre). None: the tracks' own world columns only.
    iou_threshold : float in (0, 1]
        Least IoU of a match (CLEAR MOT, identity, ignore regions). HOTA does not use it.
    sequence : str or None
        Name in the result; None: the ground truth's sequence folder (or ``""``).
    ms_per_frame : float or None
        The tracker's time per frame [ms], passed through to the result.
    """
    gt_boxes = gt if isinstance(gt, MotBoxes) else read_gt(gt)
    track_boxes = as_boxes(tracks)
    if not 0.0 < iou_threshold <= 1.0:
        raise ValueError(f"iou_threshold must be in (0, 1], got {iou_threshold}")
    h = None if homography is None else as_homography(homography)
    first, last = _frame_range(frames, gt_boxes, track_boxes)
    pre = _preprocess(gt_boxes, track_boxes, first, last, iou_threshold)
    mm, events = _clear_and_identity(pre, gt_boxes, track_boxes, iou_threshold)
    hota = _hota(pre, gt_boxes, track_boxes)
    ground, source = _ground_error(events, gt_boxes, track_boxes, h)
    in_range = gt_boxes.in_frames(first, last)
    if sequence is None:
        sequence = _sequence_name(gt_boxes.path)
    return TrackMetrics(
        sequence=sequence,
        frames=last - first + 1,
        first_frame=first,
        last_frame=last,
        **_mot_fields(mm),
        hota=hota["HOTA"],
        deta=hota["DetA"],
        assa=hota["AssA"],
        loca=hota["LocA"],
        track_ids=len(np.unique(np.concatenate([track_boxes.ids[fr.track_rows] for fr in pre]))),
        ignored_gt_boxes=int(in_range.ignore.sum()),
        removed_track_boxes=sum(fr.removed for fr in pre),
        iou_threshold=float(iou_threshold),
        **_ground_fields(ground, source),
        ms_per_frame=None if ms_per_frame is None else float(ms_per_frame),
    )


def _mot_fields(mm: dict[str, Any]) -> dict[str, Any]:
    """TrackMetrics' CLEAR MOT and identity fields from py-motmetrics' summary row."""
    return {
        "mota": mm["mota"],
        "motp_iou": 1.0 - mm["motp"],
        "precision": mm["precision"],
        "recall": mm["recall"],
        "idf1": mm["idf1"],
        "idp": mm["idp"],
        "idr": mm["idr"],
        "id_switches": int(mm["num_switches"]),
        "false_positives": int(mm["num_false_positives"]),
        "misses": int(mm["num_misses"]),
        "matches": int(mm["num_matches"]),
        "fragmentations": int(mm["num_fragmentations"]),
        "mostly_tracked": int(mm["mostly_tracked"]),
        "partially_tracked": int(mm["partially_tracked"]),
        "mostly_lost": int(mm["mostly_lost"]),
        "gt_boxes": int(mm["num_objects"]),
        "gt_ids": int(mm["num_unique_objects"]),
        "track_boxes": int(mm["num_predictions"]),
    }


def _ground_fields(ground: Any, source: str) -> dict[str, Any]:
    """TrackMetrics' ground-error fields (None where no pair was matched)."""

    def error(q: float) -> float | None:
        return float(np.quantile(ground, q)) if ground.size else None

    return {
        "ground_error_median_m": error(0.5),
        "ground_error_mean_m": float(ground.mean()) if ground.size else None,
        "ground_error_p95_m": error(0.95),
        "ground_pairs": int(ground.size),
        "ground_source": source,
    }


def _sequence_name(path: Path | None) -> str:
    if path is None:
        return ""
    return path.parent.parent.name if path.parent.name == "gt" else path.parent.name


def sequence_frames(folder: str | Path) -> tuple[int, int] | None:
    """The frames a MOTChallenge sequence folder has images for: those named by number in its
    ``imDir`` (``img1/``) if it exists, else 1 … ``seqLength``; None if neither is known.
    Images that do not form one run of frames are a ValueError."""
    p = Path(folder)
    info = read_seqinfo(p / "seqinfo.ini") if (p / "seqinfo.ini").is_file() else {}
    images = p / info.get("imdir", "img1")
    if images.is_dir():
        ext = re.escape(info.get("imext", ".jpg"))
        numbers = sorted(
            int(m.group(1)) for f in images.iterdir() if (m := re.fullmatch(rf"(\d+){ext}", f.name))
        )
        if numbers:
            if numbers[-1] - numbers[0] + 1 != len(numbers):
                raise ValueError(
                    f"{images}: images of frames {numbers[0]}–{numbers[-1]} with gaps "
                    f"({len(numbers)} images); pass frames=(first, last)"
                )
            return numbers[0], numbers[-1]
    if "seqlength" in info:
        return 1, int(info["seqlength"])
    return None


def evaluate_sequence(
    folder: str | Path,
    tracks: MotBoxes | TrackerOutput | str | Path,
    *,
    frames: tuple[int, int] | None = None,
    homography: Any = None,
    iou_threshold: float = 0.5,
    ms_per_frame: float | None = None,
) -> TrackMetrics:
    """:func:`evaluate_tracks` on a MOTChallenge sequence folder (``gt/gt.txt``,
    ``seqinfo.ini``, ``img1/`` or a video). `frames` None: the frames the folder has images for
    (:func:`sequence_frames`; PETS09-S2L1 here: 1–400 of the 795 annotated), else those of
    ``seqLength``, else every annotated frame. The name is ``seqinfo.ini``'s."""
    p = Path(folder)
    gt = read_gt(p / "gt" / "gt.txt")
    info = read_seqinfo(p / "seqinfo.ini") if (p / "seqinfo.ini").is_file() else {}
    return evaluate_tracks(
        gt,
        tracks,
        frames=frames if frames is not None else sequence_frames(p),
        homography=homography,
        iou_threshold=iou_threshold,
        sequence=info.get("name", p.name),
        ms_per_frame=ms_per_frame,
    )


__all__ = [
    "JSON_KEYS",
    "TrackMetrics",
    "box_iou",
    "evaluate_sequence",
    "evaluate_tracks",
    "sequence_frames",
]
