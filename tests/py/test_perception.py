"""Perception end to end: sources, the per-frame pipeline on a synthetic sequence with known
answers, the outputs (MOT file, ground CSV, overlay) and the commands built on them."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from emonav import _core
from emonav.cli import main
from emonav.perception import synthetic
from emonav.perception.in_the_loop import tracks_scene
from emonav.perception.overlay import Overlay, VideoOut
from emonav.perception.pipeline import track
from emonav.perception.source import resolve_source

# Two walkers crossing (their paths meet at x = 7 m at t = 3 s) and one that walks behind a
# pillar; 10 fps, 8 s.
WALKERS = [
    synthetic.Walker(start=(1.0, 5.0), velocity=(2.0, 0.0), colour=(40, 40, 200)),
    synthetic.Walker(start=(13.0, 5.6), velocity=(-2.0, 0.0), colour=(200, 60, 40)),
    synthetic.Walker(start=(2.0, 1.5), velocity=(1.2, 0.0), colour=(40, 160, 40)),
]
FPS = 10.0
FRAMES = 60


@pytest.fixture(scope="module")
def sequence(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return synthetic.render(tmp_path_factory.mktemp("seq") / "synthetic", WALKERS, frames=FRAMES,
                            fps=FPS)  # fmt: skip


def _homography() -> object:
    return _core.Homography(synthetic.SYNTHETIC_H)


# --- sources ------------------------------------------------------------------------------------


def test_a_mot_folder_gives_its_frames_frame_rate_and_ground_truth(sequence: Path) -> None:
    spec = resolve_source(sequence)
    assert (spec.kind, spec.fps, spec.name) == ("folder", FPS, "synthetic")
    assert spec.path == str(sequence / "img1")
    assert spec.gt == sequence / "gt" / "gt.txt"
    assert resolve_source(sequence, fps=5.0).fps == 5.0


def test_sources_that_cannot_be_read_are_named(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="nowhere: no such video"):
        resolve_source(tmp_path / "nowhere")
    (tmp_path / "frames").mkdir()
    with pytest.raises(ValueError, match="frames: a folder of frames has no frame rate"):
        resolve_source(tmp_path / "frames")
    with pytest.raises(ValueError, match="fps must be finite and > 0, got -1"):
        resolve_source(tmp_path / "frames", fps=-1)
    assert resolve_source("0").kind == "camera"


# --- the pipeline ---------------------------------------------------------------------------------


def test_walkers_are_tracked_with_stable_ids_through_a_crossing(sequence: Path) -> None:
    tracks = track(sequence, homography=_homography(), detector="mog2", progress=False)
    assert tracks.frames == FRAMES
    gt = np.loadtxt(sequence / "gt" / "gt.txt", delimiter=",")
    # After the background model has settled, every walker keeps one id from first to last.
    late = tracks.frame > 10
    assert np.unique(tracks.ped_id[late]).size == len(WALKERS)
    truth = {(int(r[0]), int(r[1])): r[7:9] for r in gt}  # (frame, walker) → ground position
    for pid in np.unique(tracks.ped_id[late]):
        rows = np.flatnonzero(late & (tracks.ped_id == pid))
        # The id follows one walker: its ground positions are that walker's to 0.25 m.
        errors = [
            np.median([np.hypot(*(tracks.position[j] - truth.get((int(tracks.frame[j]), w),
                                                                 np.inf))) for j in rows])
            for w in range(1, len(WALKERS) + 1)
        ]  # fmt: skip
        assert min(errors) < 0.25
        # Its ground velocity is that walker's (the last second of the track).
        walker = WALKERS[int(np.argmin(errors))]
        v = np.median(tracks.velocity[rows[-10:]], axis=0)
        assert np.allclose(v, walker.velocity, atol=0.1)
    assert tracks.has_ground


def test_a_walker_hidden_behind_a_pillar_for_two_seconds_keeps_its_id(tmp_path: Path) -> None:
    # 1.2 m/s along y = 3 m behind a pillar over x = 6 … 9 m: fully hidden for 2 s (and partly
    # for about 0.25 s either side), past the tracker's 1 s of coasting.
    walker = synthetic.Walker(start=(1.0, 3.0), velocity=(1.2, 0.0), colour=(40, 40, 200))
    seq = synthetic.render(tmp_path / "pillar", [walker], frames=90, fps=FPS,
                           occluders=[(280, 240, 120, 90)])  # fmt: skip
    gt = np.loadtxt(seq / "gt" / "gt.txt", delimiter=",")
    unseen = sorted(set(range(1, 91)) - set(gt[:, 0].astype(int)))
    assert len(unseen) >= 20  # the ground truth's own gap: ≥ 2 s
    ids = {}
    for reid_memory in (3.0, 0.0):
        params = _core.PerceptionParams()
        params.tracking.reid_memory = reid_memory
        tracks = track(seq, homography=_homography(), detector="mog2", params=params,
                       progress=False)  # fmt: skip
        settled = tracks.frame > 10
        before = np.unique(tracks.ped_id[settled & (tracks.frame < unseen[0])])
        after = np.unique(tracks.ped_id[tracks.frame > unseen[-1] + 3])
        assert before.size == 1 and after.size == 1
        ids[reid_memory] = (int(before[0]), int(after[0]))
    assert ids[3.0][0] == ids[3.0][1]  # the lost track's id revived
    assert ids[0.0][0] != ids[0.0][1]  # without the memory, a new one


def test_tracking_is_the_same_run_to_run_on_one_thread(sequence: Path) -> None:
    before = _core.opencv_threads()
    runs = [track(sequence, homography=_homography(), detector="fused", progress=False)
            for _ in range(2)]  # fmt: skip
    assert _core.opencv_threads() == before  # restored
    a, b = runs
    assert len(a.ped_id) > 0
    for field in ("frame", "ped_id", "boxes", "score", "position", "velocity"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field), err_msg=field)
    with pytest.raises(ValueError, match="threads must be an integer >= 1 or None, got 0"):
        track(sequence, threads=0, progress=False)


def test_a_frame_of_another_size_is_an_error_and_nothing_is_written(tmp_path: Path) -> None:
    folder = tmp_path / "frames"
    folder.mkdir()
    img = synthetic.background((320, 240))
    for k in range(3):
        cv2.imwrite(str(folder / f"{k:06d}.png"), img)
    cv2.imwrite(str(folder / "000003.png"), cv2.resize(img, (160, 120)))
    out = tmp_path / "tracks.txt"
    code = main(["track", str(folder), "--fps", "5", "--detector", "mog2", "--out", str(out)])
    assert code == 2
    assert not out.exists()


def test_track_writes_mot_rows_ground_csv_and_an_overlay(sequence: Path, tmp_path: Path) -> None:
    calib = tmp_path / "calib.json"
    assert main(["calibrate", "--mot", str(sequence / "gt" / "gt.txt"), "--out", str(calib)]) == 0
    out, ground, overlay = tmp_path / "t.txt", tmp_path / "g.csv", tmp_path / "o.gif"
    args = ["track", str(sequence), "--homography", str(calib), "--detector", "mog2",
            "--out", str(out), "--ground", str(ground), "--overlay", str(overlay),
            "--emotions"]  # fmt: skip
    assert main(args) == 0
    rows = np.loadtxt(out, delimiter=",", ndmin=2)
    assert rows.shape[1] == 10
    assert rows[:, 0].min() >= 1 and rows[:, 0].max() <= FRAMES
    csv = np.loadtxt(ground, delimiter=",", skiprows=1, ndmin=2)
    assert len(csv) == len(rows)
    # The MOT file's world columns are the CSV's positions.
    assert np.allclose(rows[:, 7:9], csv[:, 2:4], atol=1e-3)
    with open(overlay, "rb") as f:
        assert f.read(6) in (b"GIF89a", b"GIF87a")


def test_track_refuses_outputs_it_could_not_write_before_any_work(tmp_path: Path) -> None:
    (tmp_path / "adir").mkdir()
    code = main(["track", "0", "--out", str(tmp_path / "adir")])
    assert code == 2
    code = main(["track", str(tmp_path), "--fps", "5", "--out", str(tmp_path / "t.txt"),
                 "--ground", str(tmp_path / "g.csv")])  # fmt: skip
    assert code == 2 and not (tmp_path / "t.txt").exists()


def test_threads_flag_is_checked(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    commands = [["track", str(tmp_path), "--out", str(tmp_path / "t.txt")],
                ["bench", "track", "--data", str(tmp_path)]]  # fmt: skip
    for args in commands:
        with pytest.raises(SystemExit) as exc:
            main([*args, "--threads", "0"])
        assert exc.value.code == 2
        assert "--threads must be an integer >= 1, got '0'" in capsys.readouterr().err


def test_bench_track_reports_every_metric_the_issue_names(sequence: Path, tmp_path: Path) -> None:
    js = tmp_path / "m.json"
    assert main(["bench", "track", "--data", str(sequence), "--detector", "mog2",
                 "--json", str(js)]) == 0  # fmt: skip
    m = json.loads(js.read_text())
    assert set(m) >= {"sequence", "frames", "mota", "idf1", "hota", "id_switches",
                      "false_positives", "misses", "ground_error_median_m",
                      "ms_per_frame"}  # fmt: skip
    assert m["frames"] == FRAMES
    assert m["mota"] > 0.7 and m["idf1"] > 0.7
    assert m["ground_error_median_m"] < 0.15


# --- outputs --------------------------------------------------------------------------------------


def test_an_overlay_that_fails_mid_way_leaves_no_file(tmp_path: Path) -> None:
    path = tmp_path / "o.mp4"
    video = VideoOut(path, 10.0)
    img = synthetic.background((64, 48))
    with pytest.raises(RuntimeError, match="boom"), video.open() as out:
        out.write(img)
        raise RuntimeError("boom")
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(ValueError, match=r"o\.webp: the overlay must be \.mp4, \.avi or \.gif"):
        VideoOut(tmp_path / "o.webp", 10.0)
    with video.open() as out:
        for _ in range(3):
            out.write(img)
    cap = cv2.VideoCapture(str(path))
    assert int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) == 3


def test_comfort_discs_are_drawn_where_the_ground_circle_projects() -> None:
    h = _homography()
    overlay = Overlay(h)

    class Frame:
        ids = np.array([1])
        boxes = np.array([[300.0, 200.0, 24.0, 60.0]])
        positions = np.array([[7.0, 5.0]])

    img = np.zeros((480, 640, 3), dtype=np.uint8)
    out = overlay.draw(img, 0.0, Frame(), {1: "sad"})
    # sad: cd = 1.1271 m = 45.1 px at 40 px/m; the ground point (7, 5) is pixel (320, 240).
    ring = np.asarray(h.to_image(np.array([[7.0 + 1.1271, 5.0]])))[0]
    assert np.allclose(ring, [320 + 45.084, 240], atol=1e-6)
    u, v = round(ring[0]), round(ring[1])
    assert out[v, u].any()  # the disc's edge is drawn there
    assert not out[240, 320 + 60].any()  # and nothing beyond it


def test_tracks_become_a_scene_on_the_ground_truths_clock(sequence: Path) -> None:
    tracks = track(sequence, homography=_homography(), detector="mog2", progress=False)
    scene = tracks_scene(tracks, time_offset=0.5)
    assert scene.time_step == pytest.approx(1 / FPS)
    assert scene.t.min() >= 0.5
    from emonav.datasets.mot import load_mot

    gt = load_mot(sequence)
    clipped = gt.until(2.0)
    assert clipped.t.max() <= 2.0 and clipped.num_pedestrians == gt.num_pedestrians
    with pytest.raises(ValueError, match="no rows before"):
        gt.until(-1.0)


def test_bench_nav_perceive_runs_the_planners_on_the_trackers_view(
    sequence: Path, tmp_path: Path
) -> None:
    js = tmp_path / "nav.json"
    args = ["bench", "nav", "--scene", str(sequence), "--planners", "gvo", "--episodes", "2",
            "--perceive", "video", "--detector", "mog2", "--json", str(js)]  # fmt: skip
    assert main(args) == 0
    report = json.loads(js.read_text())
    assert set(report) >= {"truth", "perceived", "side_by_side", "perception"}
    assert report["perception"]["frames"] == FRAMES
    assert report["truth"]["episodes"] == report["perceived"]["episodes"] == 2
    row = report["side_by_side"]["gvo"]["comfort_intrusions"]
    assert row == {
        "truth": report["truth"]["planners"]["gvo"]["comfort_intrusions"],
        "perceived": report["perceived"]["planners"]["gvo"]["comfort_intrusions"],
    }


def test_demo_from_video_writes_metrics_and_the_episode_over_the_frames(
    sequence: Path, tmp_path: Path
) -> None:
    out = tmp_path / "demo"
    args = ["demo", "--video", str(sequence), "--detector", "mog2", "--episodes", "1",
            "--planners", "gvo,proxemic", "--out", str(out)]  # fmt: skip
    assert main(args) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == [
        "video_synthetic_episode_000.gif",
        "video_synthetic_episode_000.mp4",
        "video_synthetic_metrics.json",
    ]
    cap = cv2.VideoCapture(str(out / "video_synthetic_episode_000.mp4"))
    ok, frame = cap.read()
    assert ok and frame.shape == (480, 640, 3)
    report = json.loads((out / "video_synthetic_metrics.json").read_text())
    assert report["perception"]["judged_against"].startswith("the ground truth")
