"""TEM's readings on the five development scenes: the label distribution of each and how each ranks
pedestrians against the paper's prose (docs/experiments/tem_readings.md).

    EMONAV_DATA=/work/shared/data .venv/bin/python docs/experiments/tem_readings.py \
        --json docs/experiments/data/tem_readings.json

Each pedestrian's P is the final EnKF-EM estimate of their whole recorded track (the replay
benchmark's evaluation labels, `emonav.emotion.whole_track_emotions`), converged estimates only.
The prose's three claims are checked as Spearman rank correlations over those pedestrians, on the
unclipped scores M · P_n + b (the clip ties most scores at 0):

- slower → sad: ρ(s, sad) < 0;
- larger radius → sad: ρ(r, sad) > 0;
- shorter horizon → happy: ρ(τ, happy) < 0.
"""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
from scipy.stats import spearmanr

from emonav import io
from emonav.datasets import DEV_SCENES, load_scene
from emonav.emotion import whole_track_emotions
from emonav.tem import EMOTIONS, NORMALISATIONS, SPEED_SIGNS, TEM, label

#: (prose claim, column of P, row of E, the sign the prose says)
CLAIMS = (
    ("slower -> sad", 2, 2, -1),
    ("larger radius -> sad", 1, 2, +1),
    ("shorter horizon -> happy", 0, 0, -1),
)


def reading_name(normalisation: str, speed_sign: str) -> str:
    return normalisation if speed_sign == "matrix" else f"{normalisation}+text-speed"


def study(scene_P: dict[str, np.ndarray]) -> dict[str, Any]:
    readings: dict[str, Any] = {}
    for normalisation in NORMALISATIONS:
        for speed_sign in SPEED_SIGNS:
            tem = TEM(normalisation=normalisation, speed_sign=speed_sign)
            a, c = tem.affine()
            per_scene: dict[str, Any] = {}
            for name, P in scene_P.items():
                raw = tem.raw(P)
                labels = label(np.clip(raw, 0.0, 1.0))
                counts = Counter(str(x) for x in labels)
                claims = {}
                for text, col, row, sign in CLAIMS:
                    rho = float(spearmanr(P[:, col], raw[:, row]).statistic)
                    claims[text] = {"rho": rho, "agrees": bool(np.sign(rho) == sign)}
                per_scene[name] = {
                    "pedestrians": len(P),
                    "labels": {e: counts.get(e, 0) for e in EMOTIONS},
                    "claims": claims,
                    "raw_mean": raw.mean(axis=0).tolist(),
                }
            readings[reading_name(normalisation, speed_sign)] = {
                "normalisation": normalisation,
                "speed_sign": speed_sign,
                "affine_matrix": a.tolist(),
                "affine_intercept": c.tolist(),
                "scenes": per_scene,
            }
    return readings


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", type=Path, required=True, help="where to write the figures")
    args = ap.parse_args()
    scene_P: dict[str, np.ndarray] = {}
    stats: dict[str, Any] = {}
    for name in DEV_SCENES:
        scene = load_scene(name)
        r = whole_track_emotions(scene.t, scene.ped_id, scene.positions)
        keep = np.asarray(r.estimates.converged, bool)
        P = np.asarray(r.estimates.P, np.float64)[keep]
        scene_P[name] = P
        stats[name] = {
            "pedestrians_converged": int(keep.sum()),
            "pedestrians_seen": len(keep),
            "P_median": np.median(P, axis=0).tolist(),
            "P_p10": np.percentile(P, 10, axis=0).tolist(),
            "P_p90": np.percentile(P, 90, axis=0).tolist(),
            "rank_correlation_of_P": spearmanr(P).statistic.tolist(),
        }
        print(
            f"{name}: {int(keep.sum())} of {len(keep)} converged; median P {stats[name]['P_median']}"
        )
    readings = study(scene_P)
    for rname, rd in readings.items():
        print(f"\n{rname}")
        for name, sd in rd["scenes"].items():
            labs = " ".join(f"{e} {n:4d}" for e, n in sd["labels"].items())
            cl = "  ".join(f"{k} {v['rho']:+.2f}" for k, v in sd["claims"].items())
            print(f"  {name:11s} {labs}   {cl}")
    io.write_json(
        args.json,
        {
            "command": "EMONAV_DATA=/work/shared/data .venv/bin/python "
            f"docs/experiments/tem_readings.py --json {args.json}",
            "scenes": stats,
            "readings": readings,
        },
    )
    print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
