"""`emonav estimate`: EnKF-EM over a real scene, then TEM — each pedestrian's motion parameters
P = (τ, r, s), their spread, the tracking confidence α, the trajectory emotion E_t and its label;
the distribution of P beside the paper's Table I; and the estimator's one-step-ahead position
error beside constant velocity."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from emonav import io, plots
from emonav._validate import FloatArray
from emonav.datasets import Scene
from emonav.emotion import whole_track_emotions
from emonav.enkf import EnkfParams, Estimates
from emonav.figures import EMOTION_COLOURS
from emonav.tem import EMOTIONS, TEM

#: Table I of the IROS paper: (min, max, mean, variance) of each parameter.
PAPER_TABLE_I: dict[str, tuple[float, float, float, float]] = {
    "tau": (0.09, 2.21, 1.25, 0.57),
    "radius": (0.30, 0.92, 0.61, 0.05),
    "speed": (0.93, 2.33, 1.39, 0.11),
}


@dataclass(frozen=True)
class SceneEstimate:
    """What `emonav estimate` computes for one scene."""

    scene: Scene
    estimates: Estimates  #: final estimate of every pedestrian seen at least twice
    emotion: FloatArray  #: (N, 3) E_t = TEM(P), (happy, angry, sad)
    labels: np.ndarray  #: (N,) labels of E_t
    enkf_errors: FloatArray  #: one-step-ahead position errors of the estimator [m]
    cv_errors: FloatArray  #: the same for constant velocity [m]


def run(scene: Scene, params: EnkfParams | None = None, tem: TEM | None = None) -> SceneEstimate:
    """Runs the estimator over every frame of `scene` and maps the final P through TEM
    (emotion.whole_track_emotions)."""
    r = whole_track_emotions(scene.t, scene.ped_id, scene.positions, params, tem)
    return SceneEstimate(scene, r.estimates, r.emotion, r.labels, r.enkf_errors, r.cv_errors)


def summary(r: SceneEstimate) -> dict[str, Any]:
    """The distribution of P beside Table I, the labels, and the one-step errors."""
    P = r.estimates.P
    table = {}
    for i, name in enumerate(PAPER_TABLE_I):
        lo, hi, mean, var = PAPER_TABLE_I[name]
        col = P[:, i]
        table[name] = {
            "min": float(col.min()),
            "max": float(col.max()),
            "mean": float(col.mean()),
            "variance": float(col.var()),
            "paper": {"min": lo, "max": hi, "mean": mean, "variance": var},
        }
    counts = {e: int((r.labels == e).sum()) for e in EMOTIONS}
    return {
        "pedestrians": len(r.estimates),
        "converged": int(r.estimates.converged.sum()),
        "P": table,
        "labels": counts,
        "mean_alpha": float(r.estimates.alpha.mean()),
        "one_step": {
            "predictions": len(r.enkf_errors),
            "enkf_mean_m": float(r.enkf_errors.mean()),
            "cv_mean_m": float(r.cv_errors.mean()),
            "enkf_median_m": float(np.median(r.enkf_errors)),
            "cv_median_m": float(np.median(r.cv_errors)),
            "enkf_over_cv": float(r.enkf_errors.mean() / r.cv_errors.mean()),
        },
    }


def to_json(r: SceneEstimate) -> dict[str, Any]:
    e = r.estimates
    spread = e.spread
    pedestrians = [
        {
            "id": int(e.id[i]),
            "tau": float(e.tau[i]),
            "radius": float(e.radius[i]),
            "speed": float(e.speed[i]),
            "spread": {
                "tau": float(spread[i, 0]),
                "radius": float(spread[i, 1]),
                "speed": float(spread[i, 2]),
            },
            "alpha": float(e.alpha[i]),
            "E": [float(v) for v in r.emotion[i]],
            "label": str(r.labels[i]),
            "converged": bool(e.converged[i]),
            "updates": int(e.updates[i]),
        }
        for i in range(len(e))
    ]
    return {
        "scene": r.scene.name,
        "source": str(r.scene.source),
        "pedestrians": pedestrians,
        "summary": summary(r),
    }


def format_report(r: SceneEstimate) -> str:
    s = summary(r)
    lines = [
        f"scene {r.scene.name}: {s['pedestrians']} pedestrians, {s['converged']} converged, "
        f"mean α {s['mean_alpha']:.2f}",
        "",
        "parameter      min    max    mean   var   | paper: min    max    mean   var",
    ]
    units = {"tau": "τ [s]", "radius": "r [m]", "speed": "s [m/s]"}
    for name, row in s["P"].items():
        p = row["paper"]
        lines.append(
            f"{units[name]:<10} {row['min']:6.2f} {row['max']:6.2f} {row['mean']:6.2f} "
            f"{row['variance']:6.3f} |       {p['min']:6.2f} {p['max']:6.2f} {p['mean']:6.2f} "
            f"{p['variance']:6.3f}"
        )
    lines += ["", "labels: " + ", ".join(f"{k} {v}" for k, v in s["labels"].items())]
    o = s["one_step"]
    lines += [
        "",
        f"one-step-ahead error over {o['predictions']} predictions: EnKF {o['enkf_mean_m']:.3f} m "
        f"(median {o['enkf_median_m']:.3f}), constant velocity {o['cv_mean_m']:.3f} m "
        f"(median {o['cv_median_m']:.3f}); EnKF / CV = {o['enkf_over_cv']:.3f}",
    ]
    return "\n".join(lines)


def write_plots(r: SceneEstimate, folder: Path) -> list[Path]:
    """Histograms of τ, r, s (Table I's range shaded) and the scene coloured by label."""
    written = []
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.5))
    units = {"tau": "τ [s]", "radius": "r [m]", "speed": "s [m/s]"}
    for ax, (i, name) in zip(axes, enumerate(PAPER_TABLE_I), strict=True):
        lo, hi, mean, _ = PAPER_TABLE_I[name]
        ax.axvspan(lo, hi, color="0.9", label="Table I range")
        ax.hist(r.estimates.P[:, i], bins=30, color="#1f77b4")
        ax.axvline(mean, color="black", ls="--", lw=1, label="Table I mean")
        ax.set_xlabel(units[name])
    axes[0].set_ylabel("pedestrians")
    axes[0].legend(fontsize=8)
    fig.suptitle(f"EnKF-EM motion parameters, {r.scene.name} ({len(r.estimates)} pedestrians)")
    fig.tight_layout()
    written.append(plots.save_figure(fig, folder / f"estimate_{r.scene.name}_parameters.png"))

    fig, ax = plt.subplots(figsize=(8, 6))
    image = r.scene.reference_image
    use_pixels = image is not None and image.exists() and r.scene.homography is not None
    if use_pixels:
        ax.imshow(plt.imread(str(image)), cmap="gray")
    for i, pid in enumerate(r.estimates.id):
        _, xy = r.scene.track(int(pid))
        pts = r.scene.world_to_pixel(xy) if use_pixels else xy
        ax.plot(pts[:, 0], pts[:, 1], color=EMOTION_COLOURS[str(r.labels[i])], lw=1, alpha=0.8)
    for name, colour in EMOTION_COLOURS.items():
        ax.plot([], [], color=colour, label=f"{name} ({int((r.labels == name).sum())})")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(f"{r.scene.name}: trajectories coloured by TEM emotion")
    if not use_pixels:
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
    written.append(plots.save_figure(fig, folder / f"estimate_{r.scene.name}_emotions.png"))
    return written


def write_json(r: SceneEstimate, path: Path) -> Path:
    return io.write_json(path, to_json(r))
