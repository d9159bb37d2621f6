"""Path prediction from Python, the protocol's windows, and `emonav bench predict`."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

import emonav
from emonav import cli
from emonav.bench import predict as bench
from emonav.bench import predict_suite as suite
from emonav.datasets import load_scene
from emonav.prediction import COMPONENTS, PredictionParams, Predictor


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
    # The same observation instants up to t_obs (the online adaptation scores the forecasts made
    # at the earlier ones): the windows' future steps are not read by the methods.
    past = scene.until(t_obs)
    keep = full.windows.t_obs <= t_obs
    upto = bench.Windows(full.windows.ped_id[keep], full.windows.t[keep], full.windows.xy[keep])
    cut = bench.run(past, windows=upto)
    assert past.t.max() == pytest.approx(t_obs)
    assert cut.windows.ped_id[-1] == full.windows.ped_id[w]
    np.testing.assert_array_equal(cut.predictions["emonav"][-1], full.predictions["emonav"][w])
    np.testing.assert_array_equal(cut.sigma[-1], full.sigma[w])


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


def test_coverage_of_a_known_gaussian() -> None:
    # Isotropic 2-D Gaussian errors of σ per axis: the 2σ disc holds 1 − e⁻² ≈ 0.865.
    rng = np.random.default_rng(0)
    sigma = np.full(200_000, 0.7)
    err = np.linalg.norm(rng.normal(0.0, 0.7, (200_000, 2)), axis=1)
    assert suite.coverage(err, sigma) == pytest.approx(bench.NOMINAL_COVERAGE_2SIGMA, abs=3e-3)
    assert suite.coverage(err, 2 * sigma) == pytest.approx(1 - np.exp(-8.0), abs=1e-3)
    with pytest.raises(ValueError, match="same shape"):
        suite.coverage(err, sigma[:10])
    with pytest.raises(ValueError, match="sigma >= 0"):
        suite.coverage([1.0], [-1.0])


def test_samples_spread_as_asked() -> None:
    out = Predictor().predict([1, 2], [[0.0, 0.0], [5.0, 5.0]], [[1.0, 0.0], [0.0, 1.2]])
    smp = out.samples(4000, heading_sigma=0.2, speed_sigma=0.1, seed=3)
    assert smp.shape == (4000, 2, 12, 2)
    np.testing.assert_array_equal(smp[0], out.positions)  # sample 0: the forecast itself
    d = smp[1:, :, -1] - out.start[None]  # final displacements
    d0 = out.positions[:, -1] - out.start
    ang = np.arctan2(d[..., 1], d[..., 0]) - np.arctan2(d0[:, 1], d0[:, 0])
    assert ang.std(axis=0) == pytest.approx([0.2, 0.2], rel=0.05)
    ratio = np.log(np.linalg.norm(d, axis=2) / np.linalg.norm(d0, axis=1))
    assert ratio.std(axis=0) == pytest.approx([0.1, 0.1], rel=0.05)
    again = out.samples(4000, heading_sigma=0.2, speed_sigma=0.1, seed=3)
    np.testing.assert_array_equal(smp, again)  # deterministic
    with pytest.raises(ValueError, match="heading_sigma must be finite and >= 0, got -1"):
        out.samples(2, heading_sigma=-1, speed_sigma=0.1)
    with pytest.raises(ValueError, match="k must be >= 1, got 0"):
        out.samples(0, heading_sigma=0.1, speed_sigma=0.1)


def test_online_blend_learns_the_scene() -> None:
    # Walkers east at 1 m/s, the predictor told velocity 0: the track's last step wins.
    pred = Predictor(PredictionParams(adapt=True, use_patterns=False, adapt_min_samples=20))
    ids = np.arange(10)
    for k in range(100):
        t = 0.4 * k
        xy = np.c_[t - 2.0 * ids, 3.0 * ids]
        pred.observe(t, ids, xy)
        pred.predict(ids, xy, np.zeros((10, 2)))
    w = pred.blend_weights(2.0)
    assert w[COMPONENTS.index("last_step")] == pytest.approx(1.0, abs=1e-6)
    assert pred.spread_scale(2.0) < 0.5 and pred.scored_samples(2.0) > 20
    with pytest.raises(ValueError, match=re.escape("coverage_target must be in (0, 1), got 1.5")):
        PredictionParams(coverage_target=1.5)


def test_loso_never_lets_the_held_out_scene_choose() -> None:
    scenes = ["a", "b", "c", "d", "e"]
    seen: list[list[str]] = []
    # Every scene prefers candidate "x", except "e", which strongly prefers "y".
    table = {s: {"x": 1.0, "y": 1.1} for s in scenes[:4]} | {"e": {"x": 9.0, "y": 0.0}}

    def spy(scores: dict[str, dict[str, float]]) -> str:
        seen.append(sorted(scores))
        return suite.choose(scores)

    out = suite.loso(scenes, lambda s: table[s], spy)
    for held, (_chosen, train) in out.items():
        assert held not in train and sorted(train) == sorted(set(scenes) - {held})
    assert all(len(s) == 4 for s in seen) and len(seen) == 5
    assert out["e"][0] == "x"  # e's own preference never reaches its choice
    assert out["a"][0] == "y"  # with e among the four, its scores count: 1.0·3 + 9 vs 1.1·3
    with pytest.raises(ValueError, match="needs ≥ 2 scenes"):
        suite.loso(["a"], lambda s: table[s])


def test_suite_windows_of_the_held_out_scene_never_reach_its_choice(data: Path) -> None:
    # Run the suite's bookkeeping on short scenes and check that each held-out scene's choice
    # equals the one made from the other scenes' runs alone.
    names = ["hotel-sgan", "zara01-sgan", "zara03"]
    scenes = {n: load_scene(n) for n in names}
    short = {n: s.until(float(np.unique(s.t)[40])) for n, s in scenes.items()}
    rep = suite.run_suite(
        names, horizons=["4.8s"], candidates=list(suite.CANDIDATES)[:2], load=short.__getitem__
    )
    per = rep["horizons"]["4.8s"]["scenes"]
    for held in names:
        assert held not in per[held]["chosen_on"]
        assert 0.0 <= per[held]["coverage"] <= 1.0 and per[held]["min_ade_k"] <= per[held]["ade"]
    assert "mean" in rep["horizons"]["4.8s"]


def test_bench_predict_names_a_bad_suite(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["bench", "predict", "--suite", "nope"]) == 2
    assert "--suite must be 'dev', got 'nope'" in capsys.readouterr().err
    assert cli.main(["bench", "predict"]) == 2
    assert "either --scene S or --suite dev" in capsys.readouterr().err
