"""`emonav bench predict --suite dev`: the prediction protocol over the five development scenes,
with every parameter choice made leave-one-scene-out.

Horizons: "4.8s", the literature's 8 observed / 12 predicted steps (eth-sgan's rows are 0.667 s
apart, so its 12 steps are 8 s, as in every paper that uses that file); "8s", 8 observed and
round(8 s / Δt) predicted (20 steps at 0.4 s; 12 on eth-sgan). Windows as emonav.bench.predict.

Every candidate of CANDIDATES (named predictor settings) runs on every scene; for each held-out
scene the candidate with the lowest mean (ADE ÷ cv + FDE ÷ cv) / 2 over the four other scenes is
chosen (ties, as between candidates that differ only in the spread's calibration: the lowest mean
|2σ coverage − coverage_target|), and the held-out scene's figures are those of that candidate;
likewise the K-sample
spread (SAMPLE_CANDIDATES) by the mean (minADE_K + minFDE_K) / 2 over the four. `choose()` sees
only the training scenes' scores: no window of the held-out scene reaches the choice.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from emonav._validate import FloatArray
from emonav.bench.predict import (
    NOMINAL_COVERAGE_2SIGMA,
    OBSERVED,
    EmonavConfig,
    Windows,
    _emonav_predict,
    _frame_ranges,
    extract_windows,
)
from emonav.datasets import DEV_SCENES_SGAN, Scene, load_scene
from emonav.enkf import EnkfEstimator
from emonav.prediction import Predictor

#: Horizon name → seconds (the 4.8 s protocol is 12 steps whatever the scene's Δt).
HORIZONS: dict[str, float] = {"4.8s": 4.8, "8s": 8.0}
#: Samples per window of the multi-modal figures (the literature's K).
K_SAMPLES = 20

#: The candidates the suite chooses from, leave-one-scene-out: name → (EmonavConfig changes,
#: PredictionParams changes).
CANDIDATES: dict[str, tuple[dict[str, Any], dict[str, Any]]] = {
    "memory_60_rate_0.01": ({}, {"adapt_memory": 60.0, "calibration_rate": 0.01}),
    "memory_60_rate_0.05": ({}, {"adapt_memory": 60.0, "calibration_rate": 0.05}),
    "memory_240_rate_0.01": ({}, {"adapt_memory": 240.0, "calibration_rate": 0.01}),
    "memory_240_rate_0.05": ({}, {"adapt_memory": 240.0, "calibration_rate": 0.05}),
}
#: K-sample spreads: name → (heading_sigma [rad], speed_sigma).
SAMPLE_CANDIDATES: dict[str, tuple[float, float]] = {
    "heading_0.15_speed_0.15": (0.15, 0.15),
    "heading_0.25_speed_0.2": (0.25, 0.2),
    "heading_0.35_speed_0.25": (0.35, 0.25),
}


def predicted_steps(horizon: str, time_step: float) -> int:
    """Predicted steps of a horizon on a scene of annotation interval time_step [s]."""
    if horizon not in HORIZONS:
        raise ValueError(f"horizon must be one of {sorted(HORIZONS)}, got {horizon!r}")
    return 12 if horizon == "4.8s" else max(1, round(HORIZONS[horizon] / time_step))


def candidate_config(name: str, base: EmonavConfig | None = None) -> EmonavConfig:
    """`base` (default EmonavConfig()) with CANDIDATES[name]'s changes."""
    if name not in CANDIDATES:
        raise ValueError(f"candidate must be one of {sorted(CANDIDATES)}, got {name!r}")
    cfg = base if base is not None else EmonavConfig()
    change, pred = CANDIDATES[name]
    return replace(cfg, **change, prediction=cfg.prediction.replace(**pred))


@dataclass
class SceneRun:
    """Every candidate on one scene and horizon: windows, cv's and each candidate's predictions
    (W, pred, 2) and spreads (W, pred), and the K samples' per-window minimum errors."""

    scene: str
    windows: Windows
    cv: FloatArray
    predictions: dict[str, FloatArray]
    sigma: dict[str, FloatArray]
    min_ade: dict[str, dict[str, FloatArray]]  # candidate → sample candidate → (W,)
    min_fde: dict[str, dict[str, FloatArray]]
    seconds: float


def run_scene(
    scene: Scene, horizon: str, candidates: Sequence[str] = tuple(CANDIDATES), *, k: int = K_SAMPLES
) -> SceneRun:
    """Every candidate on every window of `scene` at `horizon`: one EnKF pass per observation
    instant, shared by the candidates (their predictors are separate)."""
    dt = scene.time_step
    pred = predicted_steps(horizon, dt)
    windows = extract_windows(scene.t, scene.ped_id, scene.positions, dt, predicted=pred)
    configs = {c: candidate_config(c) for c in candidates}
    predictors = {
        c: Predictor(cfg.prediction.replace(horizon=pred * dt, dt=dt)) for c, cfg in configs.items()
    }
    times, starts, ends = _frame_ranges(scene)
    W = len(windows)
    out = {c: np.full((W, pred, 2), np.nan) for c in candidates}
    sig = {c: np.full((W, pred), np.nan) for c in candidates}
    min_ade = {c: {s: np.full(W, np.nan) for s in SAMPLE_CANDIDATES} for c in candidates}
    min_fde = {c: {s: np.full(W, np.nan) for s in SAMPLE_CANDIDATES} for c in candidates}
    enkf = next(iter(configs.values())).enkf
    t_start = time.perf_counter()
    observed_upto = -1
    truth = windows.xy[:, OBSERVED:]
    for t_obs in np.unique(windows.t_obs):
        rows = np.flatnonzero(windows.t_obs == t_obs)
        i_end = int(np.searchsorted(times, t_obs - 1e-6))
        i_start = int(np.searchsorted(times, t_obs - (OBSERVED - 1) * dt - 0.25 * dt))
        while observed_upto < i_end:  # every frame up to the last observed one, in time order
            observed_upto += 1
            a, b = starts[observed_upto], ends[observed_upto]
            for p in predictors.values():
                p.observe(float(times[observed_upto]), scene.ped_id[a:b], scene.positions[a:b])
        a, b = starts[i_end], ends[i_end]
        last = {int(i): q for i, q in zip(scene.ped_id[a:b], scene.positions[a:b], strict=True)}
        before: dict[int, FloatArray] = {}
        if i_end > 0 and abs(times[i_end] - times[i_end - 1] - dt) < 0.25 * dt:
            pa, pb = starts[i_end - 1], ends[i_end - 1]
            before = {
                int(i): q for i, q in zip(scene.ped_id[pa:pb], scene.positions[pa:pb], strict=True)
            }
        est = EnkfEstimator(enkf)
        for f in range(i_start, i_end + 1):
            est.update(
                float(times[f]),
                scene.ped_id[starts[f] : ends[f]],
                scene.positions[starts[f] : ends[f]],
            )
        for c, cfg in configs.items():
            forecast = _emonav_predict(predictors[c], est, cfg, last, before, dt)
            index = {int(i): j for j, i in enumerate(forecast.ids)}
            pick = [index[int(i)] for i in windows.ped_id[rows]]
            out[c][rows] = forecast.positions[pick]
            sig[c][rows] = forecast.sigma[pick]
            for s, (h_sigma, s_sigma) in SAMPLE_CANDIDATES.items():
                smp = forecast.samples(k, heading_sigma=h_sigma, speed_sigma=s_sigma, seed=0)
                smp = smp[:, pick]
                err = np.linalg.norm(smp - truth[rows][None], axis=3)  # (k, rows, pred)
                min_ade[c][s][rows] = err.mean(axis=2).min(axis=0)
                min_fde[c][s][rows] = err[:, :, -1].min(axis=0)
    obs = windows.xy[:, :OBSERVED]
    v_cv = (obs[:, -1] - obs[:, -2]) / dt
    cv = obs[:, -1, None] + v_cv[:, None] * (dt * np.arange(1, pred + 1))[None, :, None]
    return SceneRun(
        scene.name, windows, cv, out, sig, min_ade, min_fde, time.perf_counter() - t_start
    )


def scene_metrics(r: SceneRun, candidate: str, samples: str) -> dict[str, float]:
    """ADE/FDE of `candidate` and cv, their ratios, the 2σ coverage, minADE_K/minFDE_K."""
    truth = r.windows.xy[:, OBSERVED:]
    e = np.linalg.norm(r.predictions[candidate] - truth, axis=2)
    e_cv = np.linalg.norm(r.cv - truth, axis=2)
    m = {
        "windows": float(len(e)),
        "ade": float(e.mean()),
        "fde": float(e[:, -1].mean()),
        "cv_ade": float(e_cv.mean()),
        "cv_fde": float(e_cv[:, -1].mean()),
        "coverage": coverage(e, r.sigma[candidate]),
        "coverage_final": coverage(e[:, -1], r.sigma[candidate][:, -1]),
        "min_ade_k": float(r.min_ade[candidate][samples].mean()),
        "min_fde_k": float(r.min_fde[candidate][samples].mean()),
    }
    m["ade_over_cv"] = m["ade"] / m["cv_ade"]
    m["fde_over_cv"] = m["fde"] / m["cv_fde"]
    return m


def coverage(errors: Any, sigma: Any) -> float:
    """Fraction of errors [m] at most 2σ (σ the 1-σ per axis [m]; same shapes): for an isotropic
    Gaussian error, 1 − e⁻² ≈ 0.865."""
    e = np.asarray(errors, dtype=np.float64)
    s = np.asarray(sigma, dtype=np.float64)
    if e.shape != s.shape:
        raise ValueError(f"errors and sigma must have the same shape, got {e.shape}, {s.shape}")
    if e.size == 0:
        raise ValueError("coverage of no errors")
    if not (np.all(np.isfinite(e)) and np.all(np.isfinite(s)) and np.all(s >= 0)):
        raise ValueError("errors and sigma must be finite, sigma >= 0")
    return float((e <= 2.0 * s).mean())


Score = float | tuple[float, ...]


def choose(scores: Mapping[str, Mapping[str, Score]]) -> str:
    """The candidate with the lowest mean score over the given scenes (scores[scene][candidate], a
    number or a tuple compared lexicographically after averaging each element; ties: the first in
    the first scene's order). The caller passes the training scenes only."""
    if not scores:
        raise ValueError("choose() needs at least one training scene")
    names = list(next(iter(scores.values())))

    def mean(c: str) -> tuple[float, ...]:
        rows = np.array(
            [np.atleast_1d(np.asarray(s[c], dtype=np.float64)) for s in scores.values()]
        )
        return tuple(float(v) for v in rows.mean(axis=0))

    means = {c: mean(c) for c in names}
    return min(names, key=lambda c: means[c])


def loso(
    scenes: Sequence[str],
    score: Callable[[str], Mapping[str, Score]],
    choose_fn: Callable[[Mapping[str, Mapping[str, Score]]], str] = choose,
) -> dict[str, tuple[str, list[str]]]:
    """Leave-one-scene-out: held-out scene → (the candidate chosen on the others, those others).
    score(scene) gives scene's score per candidate; the held-out scene's is never passed on."""
    if len(scenes) < 2:
        raise ValueError(f"leave-one-scene-out needs ≥ 2 scenes, got {list(scenes)}")
    table = {s: score(s) for s in scenes}
    out = {}
    for held in scenes:
        train = [s for s in scenes if s != held]
        out[held] = (choose_fn({s: table[s] for s in train}), train)
    return out


def run_suite(
    scenes: Sequence[str] = DEV_SCENES_SGAN,
    *,
    horizons: Sequence[str] = tuple(HORIZONS),
    candidates: Sequence[str] = tuple(CANDIDATES),
    progress: Callable[[str], None] | None = None,
    load: Callable[[str], Scene] = load_scene,
) -> dict[str, Any]:
    """The suite's report (JSON-ready): per horizon, per scene the LOSO-chosen candidate and its
    figures, and the mean over the scenes."""
    report: dict[str, Any] = {
        "protocol": "ETH/UCY windows, 8 observed; leave-one-scene-out choices",
        "scenes": list(scenes),
        "candidates": {
            c: {"config": CANDIDATES[c][0], "prediction": CANDIDATES[c][1]} for c in candidates
        },
        "sample_candidates": {
            s: {"heading_sigma": h, "speed_sigma": v} for s, (h, v) in SAMPLE_CANDIDATES.items()
        },
        "k": K_SAMPLES,
        "coverage_nominal": NOMINAL_COVERAGE_2SIGMA,
        "horizons": {},
    }
    loaded = {s: load(s) for s in scenes}
    for h in horizons:
        runs = {}
        for s in scenes:
            runs[s] = run_scene(loaded[s], h, candidates)
            if progress:
                progress(f"{h} {s}: {len(runs[s].windows)} windows, {runs[s].seconds:.1f} s")
        report["horizons"][h] = _horizon_report(runs, candidates)
    return report


def _coverage_target(candidate: str) -> float:
    return float(candidate_config(candidate).prediction.coverage_target)


def _horizon_report(runs: Mapping[str, SceneRun], candidates: Sequence[str]) -> dict[str, Any]:
    first_samples = next(iter(SAMPLE_CANDIDATES))

    def point_score(s: str) -> dict[str, Score]:
        m = {c: scene_metrics(runs[s], c, first_samples) for c in candidates}
        return {
            c: (
                0.5 * (m[c]["ade_over_cv"] + m[c]["fde_over_cv"]),
                abs(m[c]["coverage"] - _coverage_target(c)),
            )
            for c in candidates
        }

    chosen = loso(list(runs), point_score)
    scenes: dict[str, Any] = {}
    for held, (cand, train) in chosen.items():

        def sample_score(s: str, cand: str = cand) -> dict[str, Score]:
            r = runs[s]
            return {
                k: 0.5 * float(r.min_ade[cand][k].mean() + r.min_fde[cand][k].mean())
                for k in SAMPLE_CANDIDATES
            }

        smp = choose({s: sample_score(s) for s in train})
        scenes[held] = {
            "chosen": cand,
            "samples_chosen": smp,
            "chosen_on": train,
            "steps": int(runs[held].predictions[cand].shape[1]),
            "seconds": round(runs[held].seconds, 2),
            **scene_metrics(runs[held], cand, smp),
        }
    keys = (
        "ade",
        "fde",
        "cv_ade",
        "cv_fde",
        "ade_over_cv",
        "fde_over_cv",
        "coverage",
        "min_ade_k",
        "min_fde_k",
    )
    mean = {k: float(np.mean([scenes[s][k] for s in scenes])) for k in keys}
    mean["ade_mean_over_cv_mean"] = mean["ade"] / mean["cv_ade"]
    mean["fde_mean_over_cv_mean"] = mean["fde"] / mean["cv_fde"]
    return {"scenes": scenes, "mean": mean}


def format_suite(rep: dict[str, Any]) -> str:
    """The suite's tables, one per horizon."""
    lines = []
    for h, hr in rep["horizons"].items():
        lines.append(f"horizon {h} (leave-one-scene-out; K = {rep['k']})")
        lines.append(
            f"{'scene':<13}{'steps':>6}{'emonav ADE/FDE':>16}{'cv ADE/FDE':>14}{'÷cv ADE/FDE':>14}"
            f"{'2σ cov':>8}{'minADE/FDE_K':>15}  chosen"
        )
        rows = list(hr["scenes"].items()) + [("mean", hr["mean"])]
        for s, m in rows:
            steps = f"{m['steps']:>6}" if "steps" in m else " " * 6
            lines.append(
                f"{s:<13}{steps}{m['ade']:>8.3f}/{m['fde']:<7.3f}{m['cv_ade']:>7.3f}/{m['cv_fde']:<6.3f}"
                f"{m['ade_over_cv']:>7.3f}/{m['fde_over_cv']:<6.3f}{m['coverage']:>8.3f}"
                f"{m['min_ade_k']:>8.3f}/{m['min_fde_k']:<6.3f}  {m.get('chosen', '')}"
            )
        lines.append("")
    lines.append(f"(2σ coverage: nominal {NOMINAL_COVERAGE_2SIGMA:.3f} for an isotropic Gaussian)")
    return "\n".join(lines)
