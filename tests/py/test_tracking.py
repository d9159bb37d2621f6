"""Assignment against scipy, calibration, and the tracker's Python bindings (issue #16)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from emonav import _core
from emonav.perception import calibration

# An oblique camera over a plaza: pixels → metres with perspective (the C++ tests' camera).
H_TRUE = np.array([[0.02, 0.004, -5.0], [-0.001, 0.05, -8.0], [0.0001, 0.002, 1.0]])


def grid_pixels() -> np.ndarray:
    u, v = np.meshgrid(np.arange(60.0, 700.0, 120.0), np.arange(120.0, 600.0, 100.0))
    return np.column_stack([u.ravel(), v.ravel()])


def apply(h: np.ndarray, p: np.ndarray) -> np.ndarray:
    q = np.column_stack([p, np.ones(len(p))]) @ h.T
    return q[:, :2] / q[:, 2:]


# ---- assignment ----------------------------------------------------------------------------------


def random_matrices() -> list[np.ndarray]:
    rng = np.random.default_rng(16)
    out = []
    for k in range(360):
        r, c = rng.integers(1, 12, size=2)
        if k % 3 == 0:
            out.append(rng.random((r, c)))  # floats: a unique optimum
        elif k % 3 == 1:
            out.append(rng.integers(0, 4, size=(r, c)).astype(float))  # integer ties
        else:
            out.append(rng.normal(0, 100, size=(r, c)).round(1))  # signed, rectangular
    return out


@pytest.mark.parametrize("kind", [0, 1, 2])
def test_assignment_matches_scipy(kind: int) -> None:
    for cost in random_matrices()[kind::3]:
        rows, cols = _core.solve_assignment(cost)
        ref_rows, ref_cols = linear_sum_assignment(cost)
        assert rows.dtype == np.int64 and cols.dtype == np.int64
        assert cost[rows, cols].sum() == cost[ref_rows, ref_cols].sum()  # exact
        np.testing.assert_array_equal(rows, ref_rows)
        np.testing.assert_array_equal(cols, ref_cols)  # same matching, ties included


def test_assignment_edge_cases_like_scipy() -> None:
    for shape in [(0, 0), (0, 4), (3, 0)]:
        rows, cols = _core.solve_assignment(np.zeros(shape))
        assert rows.shape == (0,) and cols.shape == (0,)
    inf = np.inf
    cost = np.array([[inf, 1.0], [2.0, inf]])
    np.testing.assert_array_equal(_core.solve_assignment(cost)[1], linear_sum_assignment(cost)[1])
    with pytest.raises(ValueError, match="infeasible"):
        _core.solve_assignment(np.array([[inf, inf], [1.0, 2.0]]))
    with pytest.raises(ValueError, match=r"cost\[1, 0\] is invalid: nan"):
        _core.solve_assignment(np.array([[1.0, 2.0], [np.nan, 2.0]]))
    with pytest.raises(ValueError, match="shape"):
        _core.solve_assignment(np.zeros(3))


def test_limited_assignment_never_takes_pairs_over_the_limit() -> None:
    cost = np.array([[0.1, 0.3], [0.3, 1.0]])
    rows, cols = _core.solve_assignment_limited(cost, 0.4)
    assert rows.tolist() == [0] and cols.tolist() == [0]


# ---- calibration ---------------------------------------------------------------------------------


def test_homography_round_trip() -> None:
    h = _core.Homography(H_TRUE)
    px = grid_pixels()
    np.testing.assert_allclose(h.to_image(h.to_ground(px)), px, atol=1e-9, rtol=0)
    np.testing.assert_allclose(h.to_ground(px), apply(H_TRUE, px), rtol=1e-12)
    np.testing.assert_allclose(h.inverse().matrix @ H_TRUE, np.eye(3), atol=1e-12)
    with pytest.raises(ValueError, match="singular"):
        _core.Homography(np.array([[1.0, 2, 3], [2, 4, 6], [0, 0, 1]]))
    with pytest.raises(ValueError, match=r"shape \(3, 3\)"):
        _core.Homography(np.eye(2))


def test_calibrate_recovers_a_known_homography() -> None:
    px = grid_pixels()
    c = calibration.calibrate_from_points(px, apply(H_TRUE, px))
    np.testing.assert_allclose(c.homography, H_TRUE, rtol=1e-9, atol=1e-12)
    assert c.max_error_m < 1e-9 and c.rms_error_px < 1e-6
    assert c.points == c.inliers == len(px)
    np.testing.assert_allclose(c.to_ground(px), apply(H_TRUE, px), atol=1e-9)


def test_ransac_rejects_planted_outliers() -> None:
    rng = np.random.default_rng(3)
    px = grid_pixels()
    g = apply(H_TRUE, px) + rng.normal(0, 0.01, (len(px), 2))
    g[[2, 9, 17, 25]] += [3.0, -2.0]
    lsq = calibration.calibrate_from_points(px, g)
    assert lsq.median_error_m > 0.1
    r = calibration.calibrate_from_points(px, g, method="ransac", ransac_threshold_m=0.1)
    assert r.inliers == len(px) - 4
    assert r.max_error_m < 0.05


def test_degenerate_points_are_clear_errors() -> None:
    square = np.array([[0.0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]])
    with pytest.raises(ValueError, match="at least 4 point pairs, got 3"):
        calibration.calibrate_from_points(square[:3], square[:3])
    line = np.array([[0.0, 0], [1, 1], [2, 2], [3, 3], [5, 5]])
    with pytest.raises(ValueError, match="image points are degenerate"):
        calibration.calibrate_from_points(line, square)
    with pytest.raises(ValueError, match=r"ground_m must have shape \(5, 2\)"):
        calibration.calibrate_from_points(square, square[:4])
    with pytest.raises(ValueError, match="method"):
        calibration.calibrate_from_points(square, square, method="lmeds")  # type: ignore[arg-type]


def test_save_load_round_trip(tmp_path: Path) -> None:
    px = grid_pixels()
    c = calibration.calibrate_from_points(px, apply(H_TRUE, px) + 0.001)
    path = tmp_path / "calib.json"
    calibration.save(path, c)
    doc = json.loads(path.read_text())
    assert doc["points"] == len(px)
    np.testing.assert_array_equal(np.array(doc["image_to_ground"]), c.homography)
    back = calibration.load(path)
    np.testing.assert_array_equal(back.homography, c.homography)
    assert (back.rms_error_m, back.median_error_m, back.max_error_m, back.rms_error_px) == (
        c.rms_error_m,
        c.median_error_m,
        c.max_error_m,
        c.rms_error_px,
    )
    assert [p.name for p in tmp_path.iterdir()] == ["calib.json"]  # no temporary left


def test_load_htxt_and_eth_row_col(tmp_path: Path) -> None:
    path = tmp_path / "H.txt"
    np.savetxt(path, H_TRUE)
    c = calibration.load(path)
    np.testing.assert_array_equal(c.homography, H_TRUE)
    assert np.isnan(c.rms_error_m) and c.points == 0
    np.savetxt(path, H_TRUE[:, [1, 0, 2]])  # ETH's form: H_rc [row, col, 1]
    eth = calibration.load(path, pixel_order="row_col")
    np.testing.assert_allclose(eth.to_ground([[123.0, 456.0]]), apply(H_TRUE, [[123.0, 456.0]]))


@pytest.mark.parametrize(
    ("name", "text", "problem"),
    [
        ("short.txt", "1 0 0 0 1 0 0 0", "8 numbers, expected 9"),
        ("word.txt", "1 0 0 0 x 0 0 0 1", "not a number: 'x'"),
        ("singular.txt", "1 2 3 2 4 6 0 0 1", "singular"),
        ("trunc.json", '{"image_to_ground": [[1, 0, 0], [0, 1', "malformed JSON"),
        ("nokey.json", '{"rms_error_m": 0.1}', 'no "image_to_ground"'),
    ],
)
def test_bad_files_name_the_file_and_problem(
    tmp_path: Path, name: str, text: str, problem: str
) -> None:
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(ValueError, match=problem) as info:
        calibration.load(path)
    assert str(path) in str(info.value)


def test_missing_file_and_unwritable_path(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="cannot open"):
        calibration.load(tmp_path / "nope.json")
    px = grid_pixels()
    cal = calibration.calibrate_from_points(px, apply(H_TRUE, px))
    with pytest.raises(ValueError, match="cannot write"):
        calibration.save(tmp_path / "no_dir" / "c.json", cal)


def test_calibrate_from_mot_on_pets09(data: Path) -> None:
    seq = data / "video" / "PETS09-S2L1"
    if not (seq / "gt" / "gt.txt").is_file():
        pytest.skip(f"PETS09-S2L1 ground truth not found under {seq}")
    c = calibration.calibrate_from_mot(seq)
    assert c.points == 4650
    assert 0.005 < c.median_error_m < 0.05  # a few centimetres
    assert c.rms_error_px < 5


def test_calibrate_from_mot_errors(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match=r"gt\.txt"):
        calibration.calibrate_from_mot(tmp_path)
    gt = tmp_path / "gt.txt"
    gt.write_text("1,1,10,10,5,20,1,-1,-1,-1\n")
    with pytest.raises(ValueError, match="line 1: world coordinates are -1"):
        calibration.calibrate_from_mot(gt)


# ---- tracker bindings ----------------------------------------------------------------------------


def walker(t: float, cx: float, vx: float, score: float = 0.9) -> list[float]:
    return [cx + vx * t - 20, 150.0, 40.0, 100.0, score]


def test_tracker_frames_are_struct_of_arrays() -> None:
    tracker = _core.Tracker(_core.TrackerParams(), _core.Homography(H_TRUE))
    first = tracker.update(0.0, np.array([walker(0, 100, 50), walker(0, 500, -50)]))
    assert len(first) == 0 and first.ids.shape == (0,) and first.boxes.shape == (0, 4)
    f = tracker.update(0.1, np.array([walker(0.1, 100, 50), walker(0.1, 500, -50)]))
    assert f.ids.dtype == np.int64 and f.ids.tolist() == [1, 2]
    assert f.boxes.shape == (2, 4) and f.scores.shape == (2,)
    assert f.positions.shape == (2, 2) and f.velocities.shape == (2, 2)
    foot = np.array([[105.0, 250.0], [495.0, 250.0]])
    np.testing.assert_allclose(f.positions, apply(H_TRUE, foot), atol=1e-9)
    np.testing.assert_allclose(f.scores, [0.9, 0.9])
    coast = tracker.update(0.2, np.zeros((0, 5)))
    assert len(coast) == 0
    live = tracker.tracks()
    assert live.ids.tolist() == [1, 2] and live.confirmed.all()
    np.testing.assert_allclose(live.time_since_update, [0.1, 0.1])
    tracker.reset()
    assert len(tracker.tracks()) == 0


def test_tracker_errors_are_value_errors() -> None:
    tracker = _core.Tracker(_core.TrackerParams())
    with pytest.raises(ValueError, match=r"shape \(N, 5\)"):
        tracker.update(0.0, np.zeros((2, 4)))
    tracker.update(1.0, np.zeros((0, 5)))
    with pytest.raises(ValueError, match="t = 1 after t = 1"):
        tracker.update(1.0, np.zeros((0, 5)))
    with pytest.raises(ValueError, match="detection 1 is not finite"):
        tracker.update(2.0, np.array([walker(0, 100, 0), [np.nan, 0, 10, 10, 0.5]]))
    p = _core.TrackerParams()
    p.min_hits = 0
    with pytest.raises(ValueError, match="min_hits must be >= 1, got 0"):
        _core.Tracker(p)


def test_tracker_params_expose_every_field() -> None:
    p = _core.TrackerParams()
    assert (p.high_score, p.low_score, p.new_track_score) == (0.5, 0.1, 0.6)
    assert p.max_coast == 1.0 and p.min_hits == 2
    assert p.std_weight_position == 1 / 20 and p.std_weight_velocity == 1 / 160
    # DeepSORT's χ² 95 % levels: 4 dof (box; ground position and velocity), 2 dof (ground).
    assert (p.reacquire_gate, p.reid_gate, p.ground_gate) == (9.4877, 9.4877, 5.9915)
    assert p.reid_memory == 3.0


def test_a_lost_track_is_listed_and_its_id_revived() -> None:
    tracker = _core.Tracker(_core.TrackerParams(), _core.Homography(H_TRUE))
    tracker.set_image_size(768, 576)
    for k in range(10):
        tracker.update(k * 0.1, np.array([walker(k * 0.1, 100, 50)]))
    for k in range(10, 25):  # 1.5 s unseen: past max_coast, within reid_memory
        tracker.update(k * 0.1, np.zeros((0, 5)))
    assert len(tracker.tracks()) == 0
    lost = tracker.lost()
    assert lost.ids.tolist() == [1] and lost.time_since_update[0] == pytest.approx(1.5)
    # Its ground prediction walked on at the walker's speed (to 2 cm: a constant pixel speed is
    # not quite a constant ground speed through this perspective).
    foot = np.array([[100 + 50 * 2.4, 250.0]])
    np.testing.assert_allclose(lost.positions, apply(H_TRUE, foot), atol=0.02)
    tracker.update(2.5, np.array([walker(2.5, 100, 50)]))
    back = tracker.update(2.6, np.array([walker(2.6, 100, 50)]))
    assert back.ids.tolist() == [1] and len(tracker.lost()) == 0
    with pytest.raises(ValueError, match="image size must be finite"):
        tracker.set_image_size(np.inf, 576)


def test_tracker_perf_figure_runs_on_a_deterministic_scene() -> None:
    from emonav.bench import track as track_bench

    a, b = track_bench.crowd_detections(frames=5), track_bench.crowd_detections(frames=5)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert all(f.shape[1] == 5 and 40 <= len(f) <= 50 for f in a)
    figures = track_bench.tracker_figures(repeats=1)
    assert list(figures) == ["tracker_us_per_frame_50"]
    assert math.isfinite(figures["tracker_us_per_frame_50"])
