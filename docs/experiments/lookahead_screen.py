"""The look-ahead's screen (gvo.md, "The look-ahead on the five development scenes"): a proxemic
variant on the five development scenes against gvo and the omniscient bound, which are cached
(they do not change with the variant). From the checkout, with the data in $EMONAV_DATA:

    .venv/bin/python docs/experiments/lookahead_screen.py 10 NAME '{"detour_margin": 50}'
    .venv/bin/python docs/experiments/lookahead_screen.py 10 local '{"_planner": "proxemic"}'

prints per scene success, comfort intrusions (÷ gvo's), moving collisions (÷ gvo's), time over
the bound and over gvo, and the mean over the scenes; writes out/lookahead/NAME_EPISODES.json."""

import json
import sys
import time
from pathlib import Path

import numpy as np

from emonav import replay
from emonav.bench.nav.protocol import bound, evaluation_labels
from emonav.datasets import load_scene
from emonav.navigation import NavigatorParams

OUT = Path("out/lookahead")
CACHE = OUT / "cache"
CACHE.mkdir(parents=True, exist_ok=True)


def base(scene, name, episodes, n):
    f = CACHE / f"{name}_{n}.json"
    if f.exists():
        return json.loads(f.read_text())
    labels = evaluation_labels(scene)
    tracks = replay.tracks_of(scene)
    times = bound(scene, episodes, labels, tracks=tracks)
    gvo = replay.run_planner(scene, episodes, "gvo", labels, tracks=tracks)
    out = {
        "bound": [float(t) if np.isfinite(t) else None for t in times],
        "gvo": [dict(m) for m, _ in gvo],
    }
    f.write_text(json.dumps(out))
    return out


def metrics(runs):
    return [dict(m) for m, _ in runs]


def summary(b, runs):
    g = b["gvo"]
    t = np.array([np.nan if x is None else x for x in b["bound"]])
    succ = np.mean([m["success"] for m in runs])
    ci = sum(m["comfort_intrusions"] for m in runs)
    cg = sum(m["comfort_intrusions"] for m in g)
    col = sum(m["collisions_moving"] for m in runs)
    colg = sum(m["collisions_moving"] for m in g)
    ok = [k for k in range(len(runs)) if np.isfinite(t[k]) and runs[k]["success"]]
    tob = 100 * (sum(runs[k]["time_s"] for k in ok) - sum(t[k] for k in ok)) / sum(t[k] for k in ok)
    both = [k for k in range(len(runs)) if runs[k]["success"] and g[k]["success"]]
    tog = 100 * (sum(runs[k]["time_s"] for k in both) / sum(g[k]["time_s"] for k in both) - 1)
    return dict(
        success=succ,
        comfort=ci,
        comfort_ratio=ci / max(cg, 1),
        coll=col,
        coll_ratio=col / max(colg, 1),
        over_bound=tob,
        over_gvo=tog,
    )


def main():
    n = int(sys.argv[1])
    tag = sys.argv[2]
    over = json.loads(sys.argv[3])
    planner = over.pop("_planner", "proxemic-look")
    scenes = (
        sys.argv[4].split(",")
        if len(sys.argv) > 4
        else ["eth", "hotel", "zara01", "zara03", "students01"]
    )
    params = NavigatorParams(**over)
    rows = {}
    t0 = time.time()
    for name in scenes:
        scene = load_scene(name)
        episodes = replay.generate_episodes(scene, n, seed=0)
        b = base(scene, name, episodes, n)
        runs = metrics(
            replay.run_planner(scene, episodes, planner, evaluation_labels(scene), navigator=params)
        )
        rows[name] = summary(b, runs)
    out = OUT / f"{tag}_{n}.json"
    out.write_text(json.dumps({"over": over, "planner": planner, "rows": rows}))
    print(f"{tag} ({time.time() - t0:.0f} s) {planner} {over}")
    for name, r in rows.items():
        print(
            f"  {name:10s} succ {r['success']:.2f} comfort {r['comfort']:4d} ({r['comfort_ratio']:.2f}) "
            f"coll {r['coll']:3d} ({r['coll_ratio']:.2f}) over_bound {r['over_bound']:+6.1f}% over_gvo {r['over_gvo']:+6.1f}%"
        )
    m = {
        k: np.mean([r[k] for r in rows.values()])
        for k in ["success", "comfort_ratio", "coll_ratio", "over_bound", "over_gvo"]
    }
    print(
        f"  {'mean':10s} succ {m['success']:.2f} comfort ratio {m['comfort_ratio']:.2f} coll ratio {m['coll_ratio']:.2f} over_bound {m['over_bound']:+6.1f}% over_gvo {m['over_gvo']:+6.1f}%"
    )


main()
