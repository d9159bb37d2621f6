"""Tracking evaluation: MOTChallenge files, the metrics on cases with known counts, and the
tracks as a scene.

Counts expected here follow the libraries' documented definitions (motmetrics for CLEAR MOT
and identity, TrackEval for HOTA); PETS09-S2L1 cases skip when the shared data is absent.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from emonav.datasets import detect_format, load_mot, load_scene
from emonav.perception import mot_io
from emonav.perception.evaluate import (
    JSON_KEYS,
    TrackMetrics,
    box_iou,
    evaluate_sequence,
    evaluate_tracks,
    sequence_frames,
)
from emonav.perception.mot_io import MotBoxes, read_gt, read_tracks, write_gt, write_tracks

PETS = "video/PETS09-S2L1"

#: An image → ground homography (pixels → metres) for the synthetic scenes.
H_GI = np.array([[0.02, 0.001, -3.0], [0.0005, 0.03, -5.0], [0.0, 0.0004, 1.0]])


def _project(h: np.ndarray, px: np.ndarray) -> np.ndarray:
    q = np.column_stack([px, np.ones(len(px))]) @ h.T
    return q[:, :2] / q[:, 2:]


def walkers(frames: int = 10, people: int = 3) -> MotBoxes:
    """Ground truth: `people` 40 × 80 px boxes 100 px apart, walking 5 px right and 3 px down a
    frame, world positions their bottom centres through H_GI."""
    f, i = np.meshgrid(np.arange(1, frames + 1), np.arange(people), indexing="ij")
    f, i = f.ravel(), i.ravel()
    boxes = np.column_stack([100.0 * i + 5.0 * f, 50.0 + 30 * i + 3.0 * f, 40 + 0 * f, 80 + 0 * f])
    gt = MotBoxes.from_arrays(f, i + 1, boxes)
    return MotBoxes.from_arrays(f, i + 1, boxes, world=_project(H_GI, gt.bottom_centres()))


def as_tracks(gt: MotBoxes, **change: Any) -> MotBoxes:
    """`gt`'s rows as a tracker's output (no ignore flags), with fields replaced."""
    fields: dict[str, Any] = {"frame": gt.frame, "ids": gt.ids, "boxes": gt.boxes}
    fields["world"] = gt.world
    fields.update(change)
    return MotBoxes.from_arrays(**fields)


def with_ignored(gt: MotBoxes, rows: Any) -> MotBoxes:
    ignore = gt.ignore.copy()
    ignore[rows] = True
    return MotBoxes.from_arrays(gt.frame, gt.ids, gt.boxes, world=gt.world, ignore=ignore)


# --- the metrics on cases with known answers ------------------------------------------------


def test_ground_truth_against_itself_is_perfect() -> None:
    gt = walkers()
    m = evaluate_tracks(gt, as_tracks(gt))
    assert (m.mota, m.idf1, m.hota, m.motp_iou, m.deta, m.assa) == (1.0, 1.0, 1.0, 1.0, 1.0, 1.0)
    assert (m.id_switches, m.false_positives, m.misses, m.matches) == (0, 0, 0, 30)
    assert (m.frames, m.first_frame, m.last_frame, m.gt_ids, m.track_ids) == (10, 1, 10, 3, 3)
    assert m.ground_error_median_m == pytest.approx(0.0, abs=1e-12)
    assert (m.ground_pairs, m.ground_source) == (30, "tracks")


def test_a_dropped_box_is_one_miss() -> None:
    gt = walkers()
    m = evaluate_tracks(gt, as_tracks(gt).select(np.arange(len(gt)) != 7))
    assert (m.misses, m.false_positives, m.id_switches) == (1, 0, 0)
    assert m.mota == pytest.approx(1 - 1 / 30)
    assert m.recall == pytest.approx(29 / 30) and m.precision == 1.0


def test_a_box_shifted_below_the_iou_threshold_is_a_false_positive_and_a_miss() -> None:
    gt = walkers()
    boxes = gt.boxes.copy()
    boxes[4, 0] += 20.0  # IoU of a 40 px wide box moved by 20 px: 20 / 60 = 1/3 < 0.5
    assert box_iou(gt.boxes[4], boxes[4])[0, 0] == pytest.approx(1 / 3)
    m = evaluate_tracks(gt, as_tracks(gt, boxes=boxes))
    assert (m.false_positives, m.misses, m.id_switches) == (1, 1, 0)
    assert m.mota == pytest.approx(1 - 2 / 30)
    # Above the threshold it is a match: moved by 10 px, IoU 30 / 50 = 0.6.
    boxes[4, 0] -= 10.0
    m = evaluate_tracks(gt, as_tracks(gt, boxes=boxes))
    assert (m.false_positives, m.misses) == (0, 0)
    assert evaluate_tracks(gt, as_tracks(gt, boxes=boxes), iou_threshold=0.7).misses == 1


def test_two_ids_swapped_mid_sequence_are_two_switches() -> None:
    # motmetrics: a ground-truth id matched to another track than its last one is a SWITCH;
    # both people change track at frame 6, so 2 switches, MOTA = 1 − 2 / 20.
    gt = walkers(people=2)
    ids = gt.ids.copy()
    late = gt.frame >= 6
    ids[late] = 3 - ids[late]
    m = evaluate_tracks(gt, as_tracks(gt, ids=ids))
    assert (m.id_switches, m.false_positives, m.misses) == (2, 0, 0)
    assert m.mota == pytest.approx(0.9)
    assert m.idf1 == pytest.approx(0.5)  # each track follows one person for 5 of 10 frames
    assert m.hota < 1.0 and m.deta == 1.0


def test_a_box_on_an_ignore_region_is_neither_false_positive_nor_miss() -> None:
    gt = walkers()
    ignored = (gt.ids == 2) & (gt.frame <= 4)  # 4 boxes not to be evaluated
    gt_i = with_ignored(gt, ignored)
    m = evaluate_tracks(gt_i, as_tracks(gt))  # the tracker reports them anyway
    assert (m.false_positives, m.misses, m.id_switches) == (0, 0, 0)
    assert (m.ignored_gt_boxes, m.removed_track_boxes, m.gt_boxes) == (4, 4, 26)
    assert (m.mota, m.idf1, m.hota) == (1.0, 1.0, 1.0)
    # Not reporting them is no miss either.
    m = evaluate_tracks(gt_i, as_tracks(gt).select(~ignored))
    assert (m.false_positives, m.misses, m.removed_track_boxes, m.mota) == (0, 0, 0, 1.0)
    # A tracker box beside the ignored one (IoU 1/3) is not on it: a false positive.
    boxes = gt.boxes.copy()
    boxes[np.flatnonzero(ignored)[0], 0] += 20.0
    m = evaluate_tracks(gt_i, as_tracks(gt, boxes=boxes))
    assert (m.false_positives, m.misses, m.removed_track_boxes) == (1, 0, 3)


def test_mot16_classes_other_than_pedestrian_are_ignored(tmp_path: Path) -> None:
    path = tmp_path / "gt.txt"
    path.write_text("1,1,0,0,10,20,1,1,1.0\n1,2,50,0,10,20,1,7,0.5\n1,3,90,0,10,20,0,1,0.2\n")
    gt = read_gt(path)
    assert gt.ignore.tolist() == [False, True, True]
    m = evaluate_tracks(gt, as_tracks(gt))
    assert (m.gt_boxes, m.false_positives, m.misses, m.mota) == (1, 0, 0, 1.0)


def test_hota_of_one_identity_split_in_half() -> None:
    # Perfect boxes, one person whose track changes id halfway: every detection is a true
    # positive (DetA 1) and each is associated with half of its trajectory (AssA = 5 / 10),
    # so HOTA = √(DetA · AssA) = √0.5, the HOTA paper's definition, computed by TrackEval.
    gt = walkers(people=1)
    ids = np.where(gt.frame <= 5, 1, 2)
    half = evaluate_tracks(gt, as_tracks(gt, ids=ids))
    assert (half.deta, half.assa, half.hota) == pytest.approx((1.0, 0.5, math.sqrt(0.5)))
    assert half.idf1 == pytest.approx(0.5) and half.id_switches == 1
    # Worse: split in five pieces, or half the boxes missing; better: the true identity.
    fifths = evaluate_tracks(gt, as_tracks(gt, ids=(gt.frame - 1) // 2))
    missing = evaluate_tracks(gt, as_tracks(gt).select(gt.frame % 2 == 0))
    perfect = evaluate_tracks(gt, as_tracks(gt))
    assert fifths.hota < half.hota < perfect.hota == 1.0
    assert fifths.assa == pytest.approx(0.2) and fifths.deta == 1.0
    # Half the boxes: DetA 5 / 10, and the track covers half its person's boxes: AssA 5 / 10.
    assert (missing.deta, missing.assa, missing.hota) == pytest.approx((0.5, 0.5, 0.5))


def test_motmetrics_and_trackeval_agree_on_clear_and_identity() -> None:
    """The same preprocessed frames through TrackEval's own CLEAR and Identity classes."""
    from trackeval.metrics import CLEAR, Identity

    from emonav.perception import evaluate

    rng = np.random.default_rng(5)
    gt = walkers(frames=40, people=6)
    keep = rng.random(len(gt)) > 0.1
    boxes = gt.boxes + rng.normal(0.0, 6.0, gt.boxes.shape)
    ids = gt.ids.copy()
    ids[(gt.frame > 20) & (ids <= 2)] = 3 - ids[(gt.frame > 20) & (ids <= 2)]
    tracks = as_tracks(gt, boxes=boxes, ids=ids).select(keep)
    m = evaluate_tracks(gt, tracks)
    frames = evaluate._preprocess(gt, tracks, 1, 40, 0.5)
    data = evaluate._trackeval_data(frames, gt, tracks)
    clear = CLEAR().eval_sequence(data)
    ident = Identity().eval_sequence(data)
    assert 0 < m.mota < 1 and m.id_switches > 0 and m.misses > 0 and m.false_positives > 0
    assert (m.false_positives, m.misses, m.id_switches) == (
        clear["CLR_FP"],
        clear["CLR_FN"],
        clear["IDSW"],
    )
    assert m.mota == pytest.approx(clear["MOTA"]) and m.motp_iou == pytest.approx(clear["MOTP"])
    assert m.idf1 == pytest.approx(ident["IDF1"])


def test_iou_agrees_with_trackeval() -> None:
    from trackeval.datasets._base_dataset import _BaseDataset

    rng = np.random.default_rng(1)
    a = np.column_stack([rng.uniform(0, 100, (30, 2)), rng.uniform(0, 40, (30, 2))])
    b = np.column_stack([rng.uniform(0, 100, (20, 2)), rng.uniform(0, 40, (20, 2))])
    a[0, 2] = 0.0  # an empty box: IoU 0
    np.testing.assert_allclose(box_iou(a, b), _BaseDataset._calculate_box_ious(a, b), atol=1e-12)
    assert box_iou(a, b).shape == (30, 20) and box_iou(a[:0], b).shape == (0, 20)


def test_frames_restrict_the_evaluation() -> None:
    gt = walkers(frames=10)
    tracks = as_tracks(gt).in_frames(1, 6)
    everything = evaluate_tracks(gt, tracks)
    assert (everything.frames, everything.misses) == (10, 12)
    first = evaluate_tracks(gt, tracks, frames=(1, 6))
    assert (first.frames, first.misses, first.mota, first.gt_boxes) == (6, 0, 1.0, 18)
    later = evaluate_tracks(gt, tracks, frames=(5, 14))  # frames past the data count, empty
    assert (later.frames, later.misses, later.matches) == (10, 12, 6)
    with pytest.raises(ValueError, match=r"frames must be \(first, last\) with 1 ≤ first ≤ last"):
        evaluate_tracks(gt, tracks, frames=(6, 1))


def test_no_tracks_scores_every_box_a_miss() -> None:
    gt = walkers()
    m = evaluate_tracks(gt, as_tracks(gt).select(np.zeros(len(gt), bool)))
    assert (m.misses, m.false_positives, m.mota, m.hota, m.track_ids) == (30, 0, 0.0, 0.0, 0)
    assert (m.ground_error_median_m, m.ground_source) == (None, "none")
    assert json.dumps(m.to_json(), allow_nan=False)


def test_ground_error_from_world_columns_or_a_homography() -> None:
    gt = walkers()
    world = gt.world.copy()
    world[:, 0] += 0.3  # every track 30 cm off in x
    m = evaluate_tracks(gt, as_tracks(gt, world=world))
    assert m.ground_error_median_m == pytest.approx(0.3)
    assert (m.ground_source, m.ground_pairs) == ("tracks", 30)
    # Tracks without world columns: the box's bottom centre through the homography.
    no_world = as_tracks(gt, world=None)
    assert evaluate_tracks(gt, no_world).ground_source == "none"
    m = evaluate_tracks(gt, no_world, homography=H_GI)
    assert m.ground_source == "homography"
    assert m.ground_error_median_m == pytest.approx(0.0, abs=1e-9)
    # A homography is not used where the tracks have positions.
    m = evaluate_tracks(gt, as_tracks(gt, world=world), homography=H_GI)
    assert (m.ground_source, m.ground_error_median_m) == ("tracks", pytest.approx(0.3))


def test_to_json_has_exactly_the_bench_keys() -> None:
    gt = walkers()
    m = evaluate_tracks(gt, as_tracks(gt), sequence="walkers")
    out = m.to_json()
    assert tuple(out) == JSON_KEYS
    assert set(out) == {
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
    }
    assert (out["sequence"], out["frames"], out["ms_per_frame"]) == ("walkers", 10, None)
    import dataclasses

    timed = dataclasses.replace(m, ms_per_frame=12.5)
    assert isinstance(timed, TrackMetrics) and timed.to_json()["ms_per_frame"] == 12.5
    assert json.loads(json.dumps(m.to_dict(), allow_nan=False))["ground_source"] == "tracks"


def test_a_trackers_in_memory_output_is_evaluated_like_its_file(tmp_path: Path) -> None:
    from emonav.perception.pipeline import Tracks
    from emonav.perception.pipeline import write_tracks as write_pipeline_tracks

    gt = walkers()
    keep = np.arange(len(gt)) % 7 != 3
    tracks = Tracks(
        name="walkers",
        fps=5.0,
        frames=10,
        frame=gt.frame[keep],
        t=(gt.frame[keep] - 1) / 5.0,
        ped_id=gt.ids[keep],
        boxes=gt.boxes[keep],
        score=np.full(int(keep.sum()), 0.9),
        position=gt.world[keep],
        velocity=np.zeros((int(keep.sum()), 2)),
        has_ground=True,
        ms_per_frame=12.5,
    )
    m = evaluate_tracks(gt, tracks, frames=(1, 10), sequence="walkers", ms_per_frame=12.5)
    assert (m.misses, m.false_positives, m.ms_per_frame) == (4, 0, 12.5)
    assert m.ground_error_median_m == pytest.approx(0.0, abs=1e-12)
    path = write_pipeline_tracks(tmp_path / "tracks.txt", tracks)
    from_file = evaluate_tracks(gt, path, frames=(1, 10), sequence="walkers", ms_per_frame=12.5)
    assert from_file.ground_error_median_m == pytest.approx(0.0, abs=1e-4)  # 4 decimals
    assert from_file.to_json() | {"ground_error_median_m": 0.0} == m.to_json()
    text = m.format()
    assert text.startswith("walkers frames 1–10 (10): MOTA 0.867  IDF1 0.")
    assert "misses 4 of 30 boxes (3 people)" in text and "12.5 ms per frame" in text


# --- MOTChallenge files ---------------------------------------------------------------------


def test_tracks_and_ground_truth_files_round_trip(tmp_path: Path) -> None:
    gt = with_ignored(walkers(), [2, 5])
    tracks = as_tracks(gt, conf=np.linspace(0.1, 0.9, len(gt)))
    back = read_tracks(write_tracks(tmp_path / "tracks.txt", tracks))
    for name in ("frame", "ids", "boxes", "conf", "world"):
        np.testing.assert_allclose(getattr(back, name), getattr(tracks, name), rtol=1e-9)
    first = (tmp_path / "tracks.txt").read_text().splitlines()[0].split(",")
    assert len(first) == 10 and first[-1] == "-1"
    back_gt = read_gt(write_gt(tmp_path / "gt.txt", gt))
    assert np.flatnonzero(back_gt.ignore).tolist() == [2, 5]
    np.testing.assert_allclose(back_gt.world, gt.world, rtol=1e-9)
    no_world = read_tracks(write_tracks(tmp_path / "t2.txt", as_tracks(gt, world=None)))
    assert np.isnan(no_world.world).all()
    assert ",-1,-1,-1" in (tmp_path / "t2.txt").read_text().splitlines()[0]
    mot16 = MotBoxes.from_arrays(
        [1, 1], [1, 2], np.ones((2, 4)), classes=[1, 7], visibility=[1, 0.5]
    )
    back16 = read_gt(write_gt(tmp_path / "gt16.txt", mot16))
    assert back16.classes is not None and back16.classes.tolist() == [1, 7]
    assert (tmp_path / "gt16.txt").read_text().splitlines()[1] == "1,2,1,1,1,1,1,7,0.5"
    assert len(read_tracks(write_tracks(tmp_path / "none.txt", tracks.select([])))) == 0


def test_a_failed_write_leaves_no_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    tracks = as_tracks(walkers())
    real = mot_io._format_row
    written: list[int] = []

    def fail_on_the_fifth(boxes: MotBoxes, i: int, *, gt: bool) -> str:
        if i == 4:
            raise OSError("disk full")
        written.append(i)
        return real(boxes, i, gt=gt)

    monkeypatch.setattr(mot_io, "_format_row", fail_on_the_fifth)
    with pytest.raises(OSError, match="disk full"):
        write_tracks(tmp_path / "tracks.txt", tracks)
    assert written == [0, 1, 2, 3] and list(tmp_path.iterdir()) == []
    (tmp_path / "tracks.txt").write_text("old\n")
    with pytest.raises(OSError, match="disk full"):
        write_tracks(tmp_path / "tracks.txt", tracks)
    assert [p.name for p in tmp_path.iterdir()] == ["tracks.txt"]
    assert (tmp_path / "tracks.txt").read_text() == "old\n"


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("1,1,0,0,10,20,1,2,3,0\n1,2,a,0,10,20,1,2,3,0\n", r"gt.txt line 2: not a number: 'a'"),
        ("1,1,0,0,10,20,1,2,3,0\n\n1,2,0,0,10,20,1,2,3\n", r"gt.txt line 3: expected 10 comma"),
        ("1,1,0,0,10,20,2,2,3,0\n", r"gt.txt line 1: flag \(column 7\) must be 0 or 1, got 2"),
        ("1.5,1,0,0,10,20,1,2,3,0\n", r"gt.txt line 1: frame must be a whole number, got 1.5"),
        ("1,1,0,0,10,20,1,2,3,0\n1,1,5,0,10,20,1,2,3,0\n", r"gt.txt line 2: id 1 appears twice"),
        ("1,1,0,0,-10,20,1,2,3,0\n", r"gt.txt line 1: box must be finite with width, height"),
        ("1,1,0,0,10,20,1,2\n", r"gt.txt line 1: 8 comma-separated fields; a MOTChallenge"),
        ("\n\n", r"gt.txt: empty"),
        ("1,1,0,0,10,20,1,nan,3,0\n", r"gt.txt line 1: not finite: 'nan'"),
    ],
)
def test_a_bad_ground_truth_line_is_named(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "gt.txt"
    path.write_text(text)
    with pytest.raises(ValueError, match=message):
        read_gt(path)


def test_a_bad_tracks_line_is_named(tmp_path: Path) -> None:
    path = tmp_path / "tracks.txt"
    path.write_text("1,1,0,0,10,20,0.9,-1,-1,-1\n2,1,0,0,10,20,0.9,-1,-1\n")
    with pytest.raises(ValueError, match=r"tracks.txt line 2: expected 10 comma-separated"):
        read_tracks(path)
    path.write_text("1,1,0,0,10,20,0.9,-1,-1,-1\n1,1,0,0,10,20,0.9,-1,-1,-1\n")
    with pytest.raises(ValueError, match=r"tracks.txt line 2: id 1 appears twice in frame 1 "):
        evaluate_tracks(walkers(), path)
    with pytest.raises(FileNotFoundError, match=r"nothing.txt: no such tracks file"):
        read_tracks(tmp_path / "nothing.txt")


# --- the tracks as a scene ------------------------------------------------------------------


def test_load_scene_reads_a_trackers_output(tmp_path: Path) -> None:
    gt = walkers(frames=6)
    tracks = as_tracks(gt).select(gt.frame >= 3)  # confirmed from frame 3 on
    path = write_tracks(tmp_path / "tracks.txt", tracks)
    assert detect_format(path) == "tracks"
    with pytest.raises(ValueError, match=r"tracks.txt: no frame rate for these tracks: pass fps"):
        load_scene(path)
    (tmp_path / "seqinfo.ini").write_text("[Sequence]\nname=walkers\nframeRate=5\n")
    s = load_scene(path)
    assert (s.name, s.num_rows, s.time_step) == ("walkers", 12, 0.2)
    assert s.t.min() == pytest.approx(0.4)  # frame 3 at (3 − 1) / 5 s: the video's clock
    ids, xy = s.frame(0.4)
    assert ids.tolist() == [1, 2, 3]
    np.testing.assert_allclose(xy, gt.world[(gt.frame == 3)])
    assert s.homography is not None  # fitted to the boxes' bottom centres
    np.testing.assert_allclose(s.homography / s.homography[2, 2], H_GI / H_GI[2, 2], atol=1e-6)
    assert load_scene(path, fps=10).time_step == 0.1
    # Tracks made without a homography have no positions: an error naming the file and line.
    bare = write_tracks(tmp_path / "bare" / "tracks.txt", as_tracks(gt, world=None))
    with pytest.raises(ValueError, match=r"bare/tracks.txt line 1: world coordinates are -1"):
        load_scene(bare, fps=5)
    (tmp_path / "seven.txt").write_text("1,1,0,0,10,20,0.9\n")
    with pytest.raises(ValueError, match=r"seven.txt line 1: 7 columns, no world positions"):
        load_scene(tmp_path / "seven.txt", fps=5)


def test_a_ground_truth_file_still_loads_as_ground_truth(tmp_path: Path) -> None:
    seq = tmp_path / "SEQ"
    (seq / "gt").mkdir(parents=True)
    (seq / "seqinfo.ini").write_text("[Sequence]\nname=SEQ\nframeRate=5\n")
    write_gt(seq / "gt" / "gt.txt", walkers())
    assert [detect_format(p) for p in (seq, seq / "gt" / "gt.txt")] == ["mot", "mot"]
    assert load_scene(seq).num_rows == 30 == load_mot(seq).num_rows


def test_evaluate_sequence_on_a_motchallenge_folder(tmp_path: Path) -> None:
    seq = tmp_path / "SEQ"
    (seq / "gt").mkdir(parents=True)
    (seq / "img1").mkdir()
    (seq / "seqinfo.ini").write_text("[Sequence]\nname=SEQ\nframeRate=5\nseqLength=10\n")
    gt = walkers()
    write_gt(seq / "gt" / "gt.txt", gt)
    tracks = write_tracks(tmp_path / "tracks.txt", as_tracks(gt).in_frames(1, 4))
    for k in range(1, 5):
        (seq / "img1" / f"{k:06d}.jpg").write_bytes(b"")
    assert sequence_frames(seq) == (1, 4)
    m = evaluate_sequence(seq, tracks)
    assert (m.sequence, m.frames, m.mota) == ("SEQ", 4, 1.0)
    for k in range(1, 5):
        (seq / "img1" / f"{k:06d}.jpg").unlink()
    assert sequence_frames(seq) == (1, 10)  # no images (a video): seqLength
    assert evaluate_sequence(seq, tracks).misses == 18
    (seq / "img1" / "000003.jpg").write_bytes(b"")
    (seq / "img1" / "000005.jpg").write_bytes(b"")
    with pytest.raises(ValueError, match=r"img1: images of frames 3–5 with gaps"):
        sequence_frames(seq)


# --- PETS09-S2L1 ----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def pets(data: Path) -> Path:
    folder = data / PETS
    if not (folder / "gt" / "gt.txt").is_file():
        pytest.skip(f"{folder / 'gt' / 'gt.txt'} not found")
    return folder


def test_pets09_ground_truth_against_itself(pets: Path) -> None:
    gt = read_gt(pets)
    assert (len(gt), int(gt.ignore.sum())) == (4650, 174)
    m = evaluate_sequence(pets, as_tracks(gt))
    assert (m.first_frame, m.last_frame) == (1, 400)  # the frames with images
    assert (m.mota, m.idf1, m.hota, m.id_switches, m.false_positives, m.misses) == (
        1.0,
        1.0,
        1.0,
        0,
        0,
        0,
    )
    assert m.removed_track_boxes == m.ignored_gt_boxes > 0
    assert m.ground_error_median_m == 0.0 and m.ground_source == "tracks"


def test_pets09_jittered_and_dropped_boxes(pets: Path) -> None:
    gt = read_gt(pets)
    rng = np.random.default_rng(16)
    keep = rng.random(len(gt)) >= 0.1
    boxes = gt.boxes + rng.normal(0.0, 1.0, gt.boxes.shape)
    tracks = as_tracks(gt, boxes=boxes, world=None).select(keep)
    homography = load_mot(pets).homography
    start = time.perf_counter()
    m = evaluate_tracks(gt, tracks, frames=(1, 400), homography=homography)
    seconds = time.perf_counter() - start
    assert 0.8 < m.mota < 1.0 and m.false_positives == 0 and m.misses > 0
    assert m.frames == 400 and m.gt_boxes == int(((gt.frame <= 400) & ~gt.ignore).sum())
    assert m.hota < 1.0 and m.idf1 < 1.0
    # Bottom centres through the fitted homography: the annotation's own 2.6 cm median, plus
    # the jitter (1 px is 3–8 cm on the ground here).
    assert m.ground_source == "homography" and m.ground_error_median_m is not None
    assert 0.03 < m.ground_error_median_m < 0.15
    print(f"PETS09 frames 1–400 evaluated in {seconds:.2f} s: {m.to_json()}")
