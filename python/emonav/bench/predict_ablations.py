"""The ablations of `emonav bench predict --ablations`: emonav's prediction with one choice
changed, scored like the benchmark (:mod:`emonav.bench.predict`)."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from emonav.bench.predict import BenchResult, EmonavConfig, run
from emonav.datasets import Scene

__all__ = ["ABLATIONS", "ablation_config", "run_ablations"]

#: The ablations of `emonav bench predict --ablations`: emonav with one choice changed.
ABLATIONS: dict[str, dict[str, Any]] = {
    "no_patterns": {"prediction": {"use_patterns": False}},
    "with_exits": {"prediction": {"use_exits": True}},
    "exits_instead_of_field": {"prediction": {"use_patterns": False, "use_exits": True}},
    "no_interactions": {"prediction": {"max_neighbors": 0}},
    "clamp_from_clipped_E": {"bounds_from_raw": False},
    "filtered_velocity": {"velocity_mix": 0.0},
    "observed_velocity": {"velocity_mix": 1.0},
    "pref_blend_0.3": {"prediction": {"pref_blend": 0.3}},
    "no_adapt": {"prediction": {"adapt": False}},
    "no_adapt_no_interactions": {"prediction": {"adapt": False, "max_neighbors": 0}},
    "no_adapt_no_patterns": {"prediction": {"adapt": False, "use_patterns": False}},
    "no_adapt_observed_velocity": {"velocity_mix": 1.0, "prediction": {"adapt": False}},
}


def ablation_config(name: str, base: EmonavConfig | None = None) -> EmonavConfig:
    """`base` (default: EmonavConfig()) with the changes of ABLATIONS[name]."""
    cfg = base if base is not None else EmonavConfig()
    change = dict(ABLATIONS[name])
    pred = change.pop("prediction", {})
    return replace(cfg, **change, prediction=cfg.prediction.replace(**pred))


def run_ablations(
    scene: Scene, cv: BenchResult, *, limit: int | None = None
) -> dict[str, dict[str, float]]:
    """emonav's ADE and FDE (and their ratios to cv) with each of ABLATIONS changed."""
    out = {}
    cv_e = cv.errors("cv")
    for name in ABLATIONS:
        r = run(scene, config=ablation_config(name), limit=limit)
        e = r.errors("emonav")
        out[name] = {
            "ade": float(e.mean()),
            "fde": float(e[:, -1].mean()),
            "ade_over_cv": float(e.mean() / cv_e.mean()),
            "fde_over_cv": float(e[:, -1].mean() / cv_e[:, -1].mean()),
        }
    return out
