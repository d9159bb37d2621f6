"""The EnKF-EM estimator from Python, the estimate command on real scenes, and its benchmarks."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from emonav import cli, estimate
from emonav.bench import enkf as enkf_bench
from emonav.datasets import load_scene
from emonav.enkf import EnkfEstimator, EnkfParams, one_step_errors


def straight_walk(n: int = 30, speed: float = 1.2, seed: int = 0) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.4
    xy = np.stack([-8 + speed * t, np.full(n, 1.0)], 1) + rng.normal(0, 0.05, (n, 2))
    return t, np.full(n, 4), xy


def test_a_straight_walker_is_estimated_at_its_speed() -> None:
    t, ids, xy = straight_walk()
    final, enkf_err, cv_err = one_step_errors(t, ids, xy)
    assert len(final) == 1 and final.converged[0]
    assert final.speed[0] == pytest.approx(1.2, rel=0.05)
    assert 0 <= final.alpha[0] <= 1
    assert len(enkf_err) == len(cv_err) == 30 - 2  # from the third frame on
    assert enkf_err.mean() < cv_err.mean(), "filtering beats differencing noisy positions"


def speeds_through_a_turn(seed: int, **params: float) -> np.ndarray:
    """Speed estimates of a walker at 1.5 m/s who turns by 120° after 6 s, frame by frame."""
    rng = np.random.default_rng(seed)
    steps = np.array([[1.0, 0.0]] * 15 + [[-0.5, np.sqrt(3) / 2]] * 14) * 1.5 * 0.4
    xy = np.vstack([[0.0, 0.0], np.cumsum(steps, axis=0)]) + rng.normal(0, 0.05, (30, 2))
    est = EnkfEstimator(EnkfParams(**params))  # type: ignore[arg-type]
    out = []
    for k in range(30):
        est.update(0.4 * k, [4], xy[k : k + 1])
        out.append(est.estimates().speed[0] if k else np.nan)
    return np.array(out)


@pytest.mark.parametrize("seed", range(5))
def test_a_sharp_turn_does_not_read_as_slowing_down(seed: int) -> None:
    """Without manoeuvre handling the linear update turns v_pref along a chord and |v_pref|
    drops for a few frames (by 15–30 %, and more with an isotropic random walk of v_pref); with
    it the speed holds through the turn (one frame may overshoot while the re-aimed members take
    over)."""
    handled = speeds_through_a_turn(seed)
    plain = speeds_through_a_turn(seed, maneuver_nis=0.0)
    after = slice(16, 20)  # the four frames after the turn
    assert np.median(handled[after]) == pytest.approx(1.5, rel=0.05)
    assert 0.7 * 1.5 < handled[after].min() and handled[after].max() < 1.25 * 1.5
    assert plain[after].mean() < 0.85 * 1.5  # the failure it prevents is real
    assert handled[-1] == pytest.approx(1.5, rel=0.1)


def speed_errors_on_a_curve(seed: int, ratio: float) -> np.ndarray:
    """Relative speed errors, from the 16th frame on, for a walker at 1.3 m/s on a curve
    (0.15 rad/s, 16 s) tracked with σ = 0.05 m."""
    rng = np.random.default_rng(seed)
    heading = np.cumsum(np.full(39, 0.06))
    steps = np.stack([np.cos(heading), np.sin(heading)], 1) * 1.3 * 0.4
    xy = np.vstack([[0.0, 0.0], np.cumsum(steps, axis=0)]) + rng.normal(0, 0.05, (40, 2))
    est = EnkfEstimator(EnkfParams(pref_speed_noise_ratio=ratio, seed=seed))
    speeds = []
    for k in range(40):
        est.update(0.4 * k, [7], xy[k : k + 1])
        speeds.append(est.estimates().speed[0] if k else np.nan)
    return np.abs(np.array(speeds[15:]) / 1.3 - 1)


def test_the_preferred_speed_holds_while_the_heading_turns() -> None:
    """v_pref's random walk is mostly across the preferred direction: a walker who keeps
    turning at a constant pace has their speed estimated more steadily than with an isotropic
    walk (the failure mode: the heading's noise leaks into the speed)."""
    anisotropic = np.array([speed_errors_on_a_curve(seed, 0.5) for seed in range(5)])
    isotropic = np.array([speed_errors_on_a_curve(seed, 1.0) for seed in range(5)])
    assert anisotropic.mean() < 0.8 * isotropic.mean()
    assert anisotropic.mean(axis=1).max() < 0.03
    assert anisotropic.max() < 0.1


def heading_spread(seed: int, **params: float) -> float:
    """The members' spread of v_pref across the walk after 10 s of a lone straight walker."""
    rng = np.random.default_rng(seed)
    xy = np.stack([0.48 * np.arange(25), np.zeros(25)], 1) + rng.normal(0, 0.05, (25, 2))
    est = EnkfEstimator(EnkfParams(seed=seed, **params))  # type: ignore[arg-type]
    for k in range(25):
        est.update(0.4 * k, [5], xy[k : k + 1])
    return float(np.std(est.members(5)[:, 5]))


def test_zero_floors_for_tau_and_r_keep_the_rest_of_the_process_noise() -> None:
    """τ and r held constant (zero floors: a singular Q) must not switch off the kinematic
    noise: Q's factor is taken by LDLᵀ when Cholesky fails (it used to fall back to zero)."""
    still = {"floor_position": 0.0, "floor_velocity": 0.0, "floor_pref": 0.0, "em_pref": False}
    for seed in range(4):
        constant_p = heading_spread(seed, floor_tau=0.0, floor_radius=0.0)
        default = heading_spread(seed)
        no_noise = heading_spread(seed, floor_tau=0.0, floor_radius=0.0, **still)
        assert constant_p == pytest.approx(default, rel=0.4)
        assert constant_p > 1.5 * no_noise


def test_estimates_are_deterministic_and_respect_bounds() -> None:
    world = enkf_bench.synthetic_crowd(12, 4.0, side=8.0, seed=5)
    runs = []
    for _ in range(2):
        est = EnkfEstimator(EnkfParams(seed=9, members=16))
        for t, ids, xy in world["frames"]:
            est.update(t, ids, xy)
        runs.append(est.estimates())
    np.testing.assert_array_equal(runs[0].P, runs[1].P)
    b = est.bounds
    for i in runs[0].id:
        m = est.members(int(i))
        assert (m[:, 6] >= b["tau"][0]).all() and (m[:, 6] <= b["tau"][1]).all()
        assert (m[:, 7] >= b["radius"][0]).all() and (m[:, 7] <= b["radius"][1]).all()
    assert runs[0].covariance.shape == (12, 3, 3)


def test_synthetic_truth_marks_who_was_held_up() -> None:
    """The validation splits s by whether others held the walker up: alone, never; packed
    eight to a 4 m square, most of the time."""
    alone = enkf_bench.synthetic_crowd(1, 6.0, side=8.0, seed=1)
    assert alone["slowed"].tolist() == [0.0]
    packed = enkf_bench.synthetic_crowd(8, 6.0, side=4.0, seed=1)
    assert packed["slowed"].shape == (8,)
    assert ((packed["slowed"] >= 0) & (packed["slowed"] <= 1)).all()
    assert packed["slowed"].mean() > 0.5


def test_bad_frames_raise_naming_the_problem() -> None:
    est = EnkfEstimator()
    est.update(0.0, [1, 2], [[0, 0], [1, 1]])
    with pytest.raises(ValueError, match=r"pedestrian 2 at time 0.4 has a non-finite position"):
        est.update(0.4, [1, 2], [[0.4, 0], [np.nan, 1]])
    with pytest.raises(ValueError, match=r"pedestrian 1 appears twice in the frame at time 0\.4"):
        est.update(0.4, [1, 1], [[0.4, 0], [1, 1]])
    with pytest.raises(ValueError, match=r"positions must have shape \(2, 2\), got \(3, 2\)"):
        est.update(0.4, [1, 2], np.zeros((3, 2)))
    with pytest.raises(ValueError, match=r"ids\[0\] must be a whole number, got 1.5"):
        est.update(0.4, [1.5, 2], np.zeros((2, 2)))
    with pytest.raises(ValueError, match=r"members must be in \[2, 10000\], got 1"):
        EnkfParams(members=1)
    with pytest.raises(ValueError, match=r"measurement_sigma must be finite and >= 0, got -1"):
        EnkfParams(measurement_sigma=-1)
    with pytest.raises(ValueError, match=r"pref_speed_noise_ratio must be in \[0, 1\], got 1.5"):
        EnkfParams(pref_speed_noise_ratio=1.5)


@pytest.mark.usefixtures("data")
@pytest.mark.parametrize("name", ["eth", "hotel"])
def test_one_step_prediction_beats_constant_velocity_on_eth_and_hotel(name: str) -> None:
    r = estimate.run(load_scene(name))
    s = estimate.summary(r)
    assert s["pedestrians"] >= 359
    assert s["one_step"]["enkf_over_cv"] < 0.95, s["one_step"]
    assert np.isfinite(r.estimates.P).all() and (r.estimates.alpha >= 0).all()


@pytest.mark.usefixtures("data")
def test_estimate_command_writes_json_and_plots(tmp_path: Path) -> None:
    code = cli.main(
        [
            "estimate",
            "--scene",
            "zara01",
            "--json",
            str(tmp_path / "e.json"),
            "--plots",
            str(tmp_path),
        ]
    )
    assert code == 0
    out = json.loads((tmp_path / "e.json").read_text())
    assert out["scene"] == "zara01"
    assert len(out["pedestrians"]) == 148
    first = out["pedestrians"][0]
    assert set(first) >= {"id", "tau", "radius", "speed", "alpha", "E", "label", "converged"}
    assert first["label"] in ("happy", "angry", "sad", "neutral")
    assert set(out["summary"]["P"]) == {"tau", "radius", "speed"}
    assert (tmp_path / "estimate_zara01_emotions.png").stat().st_size > 0


def test_estimate_of_an_unknown_scene_is_a_clear_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["estimate", "--scene", "no-such-scene"]) == 2
    assert "no-such-scene" in capsys.readouterr().err


def test_neighbours_observations_teach_each_radius_more_than_its_own_walk() -> None:
    """In an ORCA crowd a pair's avoidance depends on r_i + r_j: updating each track's r from
    its neighbours' observations too must estimate radii better, without over-confidence
    (30 synthetic crowds, 1200 pedestrians: 14.5 % against 15.9 %)."""
    seeds = tuple(range(30))
    own = enkf_bench.synthetic_validation(seeds=seeds, overrides={"neighbor_observations": 0})
    both = enkf_bench.synthetic_validation(seeds=seeds)
    assert both["enkf_median_rel_error_radius"] < 0.95 * own["enkf_median_rel_error_radius"]
    assert both["enkf_median_rel_error_radius"] <= 0.15
    assert both["enkf_coverage90_radius"] >= 0.85
    assert both["enkf_median_rel_error_speed"] <= 1.05 * own["enkf_median_rel_error_speed"]


def test_perf_figures_ratios_are_their_parts() -> None:
    figures = enkf_bench.perf_figures(repeats=1)
    # One repetition: each ratio is its update time over M = 64 ORCA queries' time.
    for name in ("enkf", "enkf_combined_radius"):
        assert figures[f"{name}_vs_orca_limit_ratio"] == pytest.approx(
            figures[f"{name}_us_per_ped_frame"] / (64 * figures["orca_query_us"]), rel=1e-9
        )
    assert figures["enkf_orca_share"] >= 1.0  # its ORCA transitions are part of the update


def test_bench_enkf_writes_the_validation_side_by_side(tmp_path: Path) -> None:
    """`emonav bench enkf` reports the defaults, the truth's preference model and the isotropic
    v_pref walk on the same crowds; the preferred speed held as a trait is estimated better."""
    out = tmp_path / "enkf.json"
    assert cli.main(["bench", "enkf", "--seeds", "0,1,2,3,4", "--json", str(out)]) == 0
    figures = json.loads(out.read_text())
    assert figures["enkf_validation_pedestrians"] == 200
    for prefix in ("enkf_", "enkf_known_model_", "enkf_isotropic_pref_"):
        for name in ("speed", "radius", "tau_interacting", "speed_free", "speed_held_up"):
            assert 0 < figures[f"{prefix}median_rel_error_{name}"] < 0.5, (prefix, name)
    assert 0.8 <= figures["enkf_coverage90_all"] <= 1
    assert (
        figures["enkf_median_rel_error_speed"]
        < 0.85 * figures["enkf_isotropic_pref_median_rel_error_speed"]
    )
    assert 0 < figures["enkf_own_observations_median_rel_error_radius"] < 0.5
    assert 0.8 <= figures["enkf_own_observations_coverage90_all"] <= 1


def test_random_frames_in_every_mode_give_finite_estimates() -> None:
    """Tracks that come and go every frame, exact or noisy measurements, small or large
    ensembles, with and without the neighbours' observations: never a crash, never a NaN. (The
    first sequences, seed 0, once wrote past a buffer: two members and exact measurements make
    a covariance of rank one.)"""
    for seed, combined_only in ((0, True), (1, False)):
        rng = np.random.default_rng(seed)
        for trial in range(20):
            params = EnkfParams(
                neighbors_estimated_radius=combined_only or bool(rng.integers(0, 2)),
                members=int(rng.integers(2, 40)),
                neighbor_observations=int(rng.integers(0, 6)),
                neighbor_gain=float(rng.uniform(0, 1)),
                measurement_sigma=float(rng.choice([0.0, 0.01, 0.05])),
                seed=trial,
            )
            est = EnkfEstimator(params)
            pos = rng.uniform(-3, 3, (30, 2))
            for k in range(40):
                ids = np.sort(rng.choice(30, size=int(rng.integers(1, 30)), replace=False))
                pos[ids] += rng.normal(0, 0.3, (len(ids), 2))
                est.update(0.4 * k, ids, pos[ids])
                e = est.estimates()
                for field in (e.radius, e.tau, e.speed, e.position, e.covariance, e.alpha):
                    assert np.all(np.isfinite(field)), (seed, trial, k)
