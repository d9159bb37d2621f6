"""The replay benchmark at Pepper's limits (0.35 m/s, 0.3 m/s²) on the rehearsal's episodes —
episode s of each scene is `generate_episodes(scene, 1, seed=s)`, as docs/experiments/rehearsal.py
draws them — without real time: the screen of passive safety (docs/experiments/gvo.md). Prints,
per scene, successes, collisions while moving (of which with people seen < 1 s), at rest, and
comfort intrusions of `proxemic`.

    python docs/experiments/pepper_limits.py --episodes 20 --gvo brake_spread=0.3
    python docs/experiments/pepper_limits.py --episodes 20 --navigator negotiate_ramp=4
"""

from __future__ import annotations

import argparse
from multiprocessing import Pool
from typing import Any

from emonav.bench.nav import evaluation_labels
from emonav.datasets import DEV_SCENES, load_scene
from emonav.navigation import GvoParams, NavigatorParams
from emonav.replay import RobotConfig, generate_episodes, run_planner

KEYS = ("success", "collisions_moving", "collisions_moving_appeared", "collisions_standing",
        "comfort_intrusions")  # fmt: skip


def one(job: tuple[str, int, float, dict[str, Any], dict[str, Any]]) -> dict[str, float]:
    name, episodes, max_speed, gvo, nav = job
    scene = load_scene(name)
    eps = [generate_episodes(scene, 1, seed=s)[0] for s in range(episodes)]
    results = run_planner(
        scene, eps, "proxemic", evaluation_labels(scene),
        robot=RobotConfig(max_speed=max_speed, max_accel=0.3),
        navigator=NavigatorParams(gvo=GvoParams(**gvo), **nav),
    )  # fmt: skip
    return {k: sum(float(m[k]) for m, _ in results) for k in KEYS}


def _settings(items: list[str]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for item in items:
        k, v = item.split("=", 1)
        out[k] = v.lower() == "true" if v.lower() in ("true", "false") else float(v)
    return out


def cli() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--gvo", action="append", default=[], metavar="NAME=VALUE")
    ap.add_argument("--navigator", action="append", default=[], metavar="NAME=VALUE")
    ap.add_argument("--max-speed", type=float, default=0.35, help="MaxVelXY [m/s] (default 0.35)")
    a = ap.parse_args()
    gvo, nav = _settings(a.gvo), _settings(a.navigator)
    with Pool(2) as pool:
        rows = pool.map(one, [(name, a.episodes, a.max_speed, gvo, nav) for name in DEV_SCENES])
    total = {k: sum(r[k] for r in rows) for k in KEYS}
    print("scene        success  moving (appeared)  at rest  comfort")
    for name, r in [*zip(DEV_SCENES, rows, strict=True), ("all", total)]:
        print(f"{name:<12} {r['success']:7.0f}  {r['collisions_moving']:6.0f} "
              f"({r['collisions_moving_appeared']:.0f})  {r['collisions_standing']:12.0f}  "
              f"{r['comfort_intrusions']:7.0f}")  # fmt: skip


if __name__ == "__main__":
    cli()
