"""A tracker's scores on one sequence (:class:`TrackMetrics`), as
:func:`emonav.perception.evaluate.evaluate_tracks` computes them and ``emonav bench track``
reports them."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

#: The keys of :meth:`TrackMetrics.to_json` (``emonav bench track --json``), in order.
JSON_KEYS = (
    "sequence",
    "frames",
    "mota",
    "idf1",
    "hota",
    "id_switches",
    "false_positives",
    "misses",
    "ground_error_median_m",
    "ms_per_frame",
)


@dataclass(frozen=True)
class TrackMetrics:
    """A tracker's scores on one sequence (:func:`evaluate_tracks`).

    Attributes
    ----------
    sequence : str
        The sequence's name.
    frames, first_frame, last_frame : int
        Frames evaluated: `first_frame` to `last_frame`, both included (1-based).
    mota, motp_iou, precision, recall : float
        CLEAR MOT (motmetrics): MOTA = 1 − (misses + FP + switches) / gt boxes; `motp_iou` the
        mean IoU of the matched pairs (TrackEval's MOTP; motmetrics' own MOTP is 1 − it). NaN
        when there is no ground truth (MOTA, recall) or no match (MOTP).
    idf1, idp, idr : float
        Identity F1, precision, recall (motmetrics).
    hota, deta, assa, loca : float
        HOTA and its detection, association and localisation accuracies (TrackEval), each the
        mean over α = 0.05 … 0.95.
    id_switches, false_positives, misses, matches, fragmentations : int
        CLEAR MOT counts (motmetrics); `matches` counts the correspondences kept from the
        previous frame or new without a switch (``num_matches``).
    mostly_tracked, partially_tracked, mostly_lost : int
        Ground-truth trajectories covered ≥ 80 %, between, ≤ 20 % (motmetrics).
    gt_boxes, gt_ids, track_boxes, track_ids : int
        Evaluated boxes and distinct ids (ignored boxes and removed tracker boxes excluded).
    ignored_gt_boxes, removed_track_boxes : int
        Ground-truth boxes not evaluated; tracker boxes removed because they matched one.
    iou_threshold : float
        Least IoU of a match in CLEAR MOT, identity metrics and the ignore matching.
    ground_error_median_m, ground_error_mean_m, ground_error_p95_m : float or None
        Ground-plane distance [m] between matched tracks and the ground truth's world
        positions; None when no matched pair has both.
    ground_pairs : int
        The matched pairs the ground error is taken over.
    ground_source : str
        Where the tracks' ground positions come from: ``"tracks"`` (the file's world columns),
        ``"homography"`` (box bottom centres through the given homography), ``"tracks+
        homography"`` (both, row by row), or ``"none"``.
    ms_per_frame : float or None
        Time the tracker took per frame [ms], filled by the caller (None if not measured).
    """

    sequence: str
    frames: int
    first_frame: int
    last_frame: int
    mota: float
    motp_iou: float
    precision: float
    recall: float
    idf1: float
    idp: float
    idr: float
    hota: float
    deta: float
    assa: float
    loca: float
    id_switches: int
    false_positives: int
    misses: int
    matches: int
    fragmentations: int
    mostly_tracked: int
    partially_tracked: int
    mostly_lost: int
    gt_boxes: int
    gt_ids: int
    track_boxes: int
    track_ids: int
    ignored_gt_boxes: int
    removed_track_boxes: int
    iou_threshold: float
    ground_error_median_m: float | None
    ground_error_mean_m: float | None
    ground_error_p95_m: float | None
    ground_pairs: int
    ground_source: str
    ms_per_frame: float | None = None

    def to_json(self) -> dict[str, Any]:
        """The summary of ``emonav bench track --json``: exactly the keys of :data:`JSON_KEYS`
        (NaN written as null)."""
        return {key: _json_value(getattr(self, key)) for key in JSON_KEYS}

    def to_dict(self) -> dict[str, Any]:
        """Every field (NaN written as null)."""
        return {key: _json_value(value) for key, value in asdict(self).items()}

    def format(self) -> str:
        """A few lines for a person: the scores, the counts, the ground error, the speed."""
        name = f"{self.sequence} " if self.sequence else ""
        lines = [
            f"{name}frames {self.first_frame}–{self.last_frame} ({self.frames}): "
            f"MOTA {self.mota:.3f}  IDF1 {self.idf1:.3f}  HOTA {self.hota:.3f} "
            f"(DetA {self.deta:.3f}, AssA {self.assa:.3f})",
            f"  ID switches {self.id_switches}, false positives {self.false_positives}, misses "
            f"{self.misses} of {self.gt_boxes} boxes ({self.gt_ids} people); precision "
            f"{self.precision:.3f}, recall {self.recall:.3f}, MOTP (IoU) {self.motp_iou:.3f}",
        ]
        if self.ground_error_median_m is None:
            lines.append(f"  ground error: none (positions: {self.ground_source})")
        else:
            lines.append(
                f"  ground error median {self.ground_error_median_m:.3f} m (mean "
                f"{self.ground_error_mean_m:.3f}, 95th percentile {self.ground_error_p95_m:.3f}; "
                f"{self.ground_pairs} matched pairs, positions from the {self.ground_source})"
            )
        if self.ignored_gt_boxes:
            lines.append(
                f"  not evaluated: {self.ignored_gt_boxes} ignored ground-truth boxes, "
                f"{self.removed_track_boxes} tracker boxes on them"
            )
        if self.ms_per_frame is not None:
            lines.append(f"  {self.ms_per_frame:.1f} ms per frame")
        return "\n".join(lines)


def _json_value(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


__all__ = ["JSON_KEYS", "TrackMetrics"]
