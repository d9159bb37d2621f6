"""Path prediction from Python, the protocol's windows, and `emonav bench predict`."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import emonav
from emonav import cli
from emonav.bench import predict as bench
from emonav.datasets import load_scene
from emonav.prediction import PredictionParams, Predictor


def test_a_lone_walker_is_predicted_straight() -> None:
    out = Predictor().predict([7], [[1.0, 2.0]], [[1.2, -0.4]])
    assert out.positions.shape == (1, 12, 2) and out.sigma.shape == (1, 12)
    expected = np.array([1.0, 2.0]) + np.array([1.2, -0.4]) * out.times[:, None]
    np.testing.assert_allclose(out.positions[0], expected, atol=1e-12)
    assert np.all(np.diff(out.sigma[0]) > 0)
    assert emonav.Predictor is Predictor


def test_head_on_walkers_avoid_each_other() -> None:
    out = Predictor().predict(
        [1, 2], [[-4.0, 0.02], [4.0, -0.02]], [[1.3, 0.0], [-1.3, 0.0]], horizon=8.0, dt=0.1
    )
    a, b = out.positions
    assert np.linalg.norm(a - b, axis=1).min() >= 0.35 - 1e-3  # r + neighbour radius
    assert abs(a[-1, 1] - b[-1, 1]) > 0.3  # the lateral separation grew from 0.04 m
    assert a[-1, 0] > 2 and b[-1, 0] < -2  # and they passed


def test_patterns_learnt_from_observed_tracks_steer() -> None:
    pred = Predictor()
    for k in range(60):  # people walking north along x = 0, one starting every 2 s
        t = 0.4 * k
        ids = np.arange(20)
        s = 1.2 * (t - 2.0 * ids)
        ok = (s >= 0) & (s <= 10)
        pred.observe(t, ids[ok], np.column_stack([np.zeros(ok.sum()), s[ok]]))
    assert pred.pattern_samples > 10
    heading = pred.pattern_heading([[0.0, 5.0], [0.0, 5.0]], [[0.3, 1.0], [0.0, -1.0]])
    np.testing.assert_allclose(heading[0], [0.0, 1.0], atol=1e-9)
    assert np.isnan(heading[1]).all()  # nobody walked south
    centres, counts = pred.exit_regions()  # those who reached y = 10 and left
    assert counts.sum() >= 5
    np.testing.assert_allclose(centres[np.argmax(counts)], [0.0, 10.0], atol=0.7)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"positions": [[np.nan, 0.0]]}, r"positions\[0\] is not finite"),
        ({"ids": [3, 3], "positions": [[0, 0], [1, 0]], "velocities": [[1, 0], [1, 0]]}, "id 3"),
        ({"radius": 0.0}, "radius must be finite and > 0"),
        ({"tau": [1.0, 2.0]}, r"tau must be a scalar or have shape \(1,\)"),
        ({"velocities": [[1.0, 0.0, 0.0]]}, r"velocities must have shape \(1, 2\)"),
        ({"dt": 0.0}, "dt must be finite and > 0"),
    ],
)
def test_bad_input_is_a_value_error(kwargs: dict[str, object], message: str) -> None:
    args: dict[str, object] = {"ids": [1], "positions": [[0.0, 0.0]], "velocities": [[1.0, 0.0]]}
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        Predictor().predict(**args)  # type: ignore[arg-type]


def test_bad_params_and_frames_are_value_errors() -> None:
    with pytest.raises(ValueError, match="pref_blend must be in"):
        PredictionParams(pref_blend=2.0)
    with pytest.raises(ValueError, match="max_neighbors must be an integer"):
        PredictionParams(max_neighbors=2.5)  # type: ignore[arg-type]
    pred = Predictor()
    pred.observe(1.0, [1], [[0.0, 0.0]])
    with pytest.raises(ValueError, match="time order"):
        pred.observe(0.5, [1], [[0.0, 0.0]])
    with pytest.raises(ValueError, match="appears twice"):
        pred.observe(2.0, [1, 1], [[0.0, 0.0], [1.0, 0.0]])


def test_window_extraction_counts_consecutive_steps_only() -> None:
    # Pedestrian 1: 25 consecutive steps → 6 windows. Pedestrian 2: 30 steps with a gap after the
    # 22nd (one annotation missing) → 22 − 19 = 3 windows, and the 7 after the gap give none.
    t1 = 0.4 * np.arange(25)
    t2 = 0.4 * np.r_[np.arange(22), np.arange(23, 31)]
    t = np.r_[t1, t2]
    ids = np.r_[np.full(25, 1), np.full(30, 2)]
    xy = np.column_stack([t, ids.astype(float)])
    w = bench.extract_windows(t, ids, xy, 0.4)
    assert len(w) == 9
    assert (w.ped_id == 1).sum() == 6 and (w.ped_id == 2).sum() == 3
    assert w.xy.shape == (9, 20, 2)
    assert np.allclose(np.diff(w.t, axis=1), 0.4)
    assert np.all(np.diff(w.t_obs) >= 0)  # sorted by the last observed step
    assert len(bench.extract_windows(t1[:19], np.ones(19), xy[:19], 0.4)) == 0
    with pytest.raises(ValueError, match="time_step must be finite"):
        bench.extract_windows(t1, np.ones(25), xy[:25], 0.0)


def test_emonav_predictions_use_only_the_past(data: Path) -> None:
    # A window's emonav prediction must not change when everything after its last observed step
    # is removed from the scene (patterns, EnKF and everyone else's positions included).
    scene = load_scene("hotel")
    full = bench.run(scene, limit=60)
    w = len(full.windows) - 1
    t_obs = float(full.windows.t_obs[w])
    # The truncated scene lacks the window's own future: pass the window itself.
    past = scene.until(t_obs)
    one = bench.Windows(full.windows.ped_id[w:], full.windows.t[w:], full.windows.xy[w:])
    cut = bench.run(past, windows=one)
    assert past.t.max() == pytest.approx(t_obs)
    np.testing.assert_array_equal(cut.predictions["emonav"][0], full.predictions["emonav"][w])
    np.testing.assert_array_equal(cut.sigma[0], full.sigma[w])


def test_bench_predict_writes_the_report(
    data: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    target = tmp_path / "predict.json"
    code = cli.main(
        [
            "bench",
            "predict",
            "--scene",
            "zara01-sgan",
            "--limit",
            "80",
            "--json",
            str(target),
            "--plots",
            str(tmp_path),
        ]
    )
    assert code == 0
    rep = json.loads(target.read_text())
    assert rep["scene"] == "zara01-sgan" and rep["windows"] > 0
    for m in ("emonav", "cv", "orca_default"):
        assert rep["methods"][m]["ade"] > 0 and rep["methods"][m]["fde"] > 0
    assert 0 <= rep["methods"]["emonav"]["coverage"] <= 1
    assert (tmp_path / "predict_zara01-sgan_worst.png").stat().st_size > 0
    assert "emonav" in capsys.readouterr().out


def test_bench_predict_names_a_missing_scene(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["bench", "predict", "--scene", "/nonexistent/scene.txt"]) == 2
    assert "nonexistent" in capsys.readouterr().err
