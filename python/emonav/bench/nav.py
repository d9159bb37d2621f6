"""`emonav bench nav`: planners on the same episodes of a real scene, measured the same way.

Every planner runs the same episodes (generated from the seed, or loaded with --episodes-file);
intrusions are judged with each pedestrian's evaluation label — estimated once per scene from the
whole recorded track (EnKF-EM + TEM) and shared by every planner. Counts in the JSON are totals
over the episodes; times and paths are means over the successful episodes.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from tqdm import tqdm

from emonav import _core, plots
from emonav.datasets import Scene
from emonav.estimate import run as estimate_scene
from emonav.figures import EMOTION_COLOURS, animate_episode, robot_colour, scene_background
from emonav.navigation import NavigatorParams
from emonav.replay import (
    Episode,
    RobotConfig,
    episode_rows,
    run_on_tracks,
    run_planner,
    tracks_of,
    walls_of,
)

SUMMARY_KEYS = (
    "success_rate",
    "collisions",
    "comfort_intrusions",
    "reachability_intrusions",
    "mean_time_s",
    "mean_path_m",
    "min_distance_m",
)


def evaluation_labels(scene: Scene) -> dict[int, str]:
    """Each pedestrian's label from its whole recorded track (EnKF-EM, then TEM)."""
    r = estimate_scene(scene)
    return {int(i): str(lab) for i, lab in zip(r.estimates.id, r.labels, strict=True)}


def aggregate(metrics: list[dict[str, Any]]) -> dict[str, float | int]:
    ok = [m for m in metrics if m["success"]]

    def mean_ok(key: str) -> float:
        return float(np.mean([m[key] for m in ok])) if ok else float("nan")

    return {
        "episodes": len(metrics),
        "success_rate": len(ok) / len(metrics),
        "collisions": int(sum(m["collisions_moving"] for m in metrics)),
        "collisions_standing": int(sum(m["collisions_standing"] for m in metrics)),
        "comfort_intrusions": int(sum(m["comfort_intrusions"] for m in metrics)),
        # where they came from (replay.hpp, EpisodeMetrics): people seen for under a second,
        # within a second of the planner braking (no feasible control), the rest planned
        **{
            f"{key}_{kind}": int(sum(m[f"{key}_{kind}"] for m in metrics))
            for key in ("comfort", "collisions_moving")
            for kind in ("appeared", "braking")
        },
        "comfort_time_s": float(sum(m["comfort_time_s"] for m in metrics)),
        "reachability_intrusions": int(sum(m["reachability_intrusions"] for m in metrics)),
        "reachability_time_s": float(sum(m["reachability_time_s"] for m in metrics)),
        "mean_time_s": mean_ok("time_s"),
        "mean_path_m": mean_ok("path_m"),
        "min_distance_m": float(min(m["min_distance_m"] for m in metrics)),
        "mean_accel": float(np.mean([m["mean_accel"] for m in metrics])),
        "max_accel": float(max(m["max_accel"] for m in metrics)),
        "mean_jerk": float(np.mean([m["mean_jerk"] for m in metrics])),
        "braked_episodes": int(sum(m["braked"] for m in metrics)),
    }


def paired(base: list[dict[str, Any]], other: list[dict[str, Any]]) -> dict[str, float | int]:
    """`other` against `base` on the same episodes: additional time (%) over the episodes both
    finished, and intrusions (comfort + reachability events) avoided over all of them."""
    both = [(b, o) for b, o in zip(base, other, strict=True) if b["success"] and o["success"]]
    tb = sum(b["time_s"] for b, _ in both)
    to = sum(o["time_s"] for _, o in both)

    def intrusions(ms: list[dict[str, Any]]) -> int:
        return int(sum(m["comfort_intrusions"] + m["reachability_intrusions"] for m in ms))

    return {
        "both_succeeded": len(both),
        "additional_time_pct": 100.0 * (to - tb) / tb if tb > 0 else float("nan"),
        "intrusions_avoided": intrusions(base) - intrusions(other),
        "comfort_intrusions_avoided": int(
            sum(b["comfort_intrusions"] for b in base) - sum(o["comfort_intrusions"] for o in other)
        ),
    }


def bound(
    scene: Scene,
    episodes: list[Episode],
    labels: dict[int, str],
    *,
    robot: RobotConfig | None = None,
    cell: float = 0.01,
    tracks: Any = None,
) -> np.ndarray:
    """The omniscient reference per episode (replay.hpp, intrusion_free_arrival): the earliest
    arrival [s] of a disc robot of the configured radius that knows the recorded future, moves at
    up to top speed in any direction with no acceleration limit and never enters a comfort disc
    (the evaluation `labels`) nor comes within its radius of an obstacle; NaN where no such path
    exists within the episode's timeout (every planner intrudes at least once there). `cell`: the
    grid [m] (finer is slower; at 1 cm an arrival is late by at most 5.5 % in free space).
    `tracks` (from tracks_of) may be passed to save rebuilding them. Raises ValueError for a robot
    other than the holonomic one or pedestrians other than replayed ones."""
    cfg = robot or RobotConfig()
    if cfg.model != "holonomic" or cfg.pedestrians != "replay":
        raise ValueError(
            "the bound is for the holonomic robot among replayed pedestrians "
            f"(got robot {cfg.model!r}, pedestrians {cfg.pedestrians!r})"
        )
    walls = walls_of(scene)
    return np.asarray(
        _core.intrusion_free_arrival(
            tracks if tracks is not None else tracks_of(scene),
            walls._impl if walls is not None else None, dict[Any, str](labels),
            episode_rows(episodes), cfg.dt, cfg.goal_tolerance, cfg.radius, cfg.max_speed, cell,
        )
    )  # fmt: skip


def bound_report(times: np.ndarray, results: dict[str, list[dict[str, Any]]]) -> dict[str, Any]:
    """The reference against each planner's per-episode metrics: in how many episodes an
    intrusion-free path exists, and on the episodes where it does and the planner finished, the
    planner's additional time over it (%), its comfort intrusions there (and of those, the ones
    by people seen for under a second, whom the reference knew all along), and those of all the
    episodes where none exists (unavoidable: at least one each)."""
    free = np.isfinite(times)
    out: dict[str, Any] = {
        "episodes_free": int(free.sum()),
        "episodes": len(times),
        "arrival_s": [float(t) if np.isfinite(t) else None for t in times],
        "planners": {},
    }
    for name, metrics in results.items():
        ok = [k for k, m in enumerate(metrics) if free[k] and m["success"]]
        tb = float(sum(times[k] for k in ok))
        tp = float(sum(metrics[k]["time_s"] for k in ok))
        out["planners"][name] = {
            "both": len(ok),
            "time_over_bound_pct": 100.0 * (tp - tb) / tb if tb > 0 else float("nan"),
            "comfort_where_avoidable": int(
                sum(m["comfort_intrusions"] for k, m in enumerate(metrics) if free[k])
            ),
            # of which by people seen for under a second (the reference knew them all along)
            "comfort_where_avoidable_appeared": int(
                sum(m["comfort_appeared"] for k, m in enumerate(metrics) if free[k])
            ),
            "comfort_where_unavoidable": int(
                sum(m["comfort_intrusions"] for k, m in enumerate(metrics) if not free[k])
            ),
        }
    return out


def run(
    scene: Scene,
    episodes: list[Episode],
    planners: list[str],
    *,
    baseline: str | None = None,
    robot: RobotConfig | None = None,
    labels: dict[int, str] | None = None,
    progress: bool = True,
    navigator: NavigatorParams | None = None,
    with_bound: bool = False,
    perceived: Scene | None = None,
) -> tuple[dict[str, Any], dict[str, list[tuple[dict[str, Any], np.ndarray]]]]:
    """Runs the planners; returns (the JSON report, per-planner per-episode results).
    `labels` are the evaluation labels (default: evaluation_labels(scene)); `navigator` the GVO
    planners' parameters (replay.run_planner); `with_bound`: also the omniscient reference
    (bound(), report key "bound"; holonomic robots only); `perceived`: a tracker's tracks of
    the same crowd (same clock): the planners see only them, judged against `scene`."""
    base = baseline or planners[0]
    if base not in planners:
        raise ValueError(f"baseline {base!r} is not among the planners {planners}")
    labels = labels if labels is not None else evaluation_labels(scene)
    tracks = tracks_of(scene)
    seen = tracks_of(perceived) if perceived is not None else None
    # The reference first: a configuration it does not cover is refused before any work.
    times = bound(scene, episodes, labels, robot=robot, tracks=tracks) if with_bound else None
    results: dict[str, list[tuple[dict[str, Any], np.ndarray]]] = {}
    seconds: dict[str, float] = {}
    bar = tqdm(
        total=len(planners) * len(episodes),
        desc=f"bench nav {scene.name}",
        unit="ep",
        disable=not progress,
        file=sys.stderr,
    )
    for name in planners:
        t0 = time.perf_counter()
        out = []
        for ep in episodes:  # one C++ call per episode, for the progress bar
            out += run_planner(
                scene, [ep], name, labels, robot=robot, tracks=tracks, navigator=navigator,
                perceived=seen,
            )  # fmt: skip
            bar.update(1)
        results[name] = out
        seconds[name] = time.perf_counter() - t0
    bar.close()
    report: dict[str, Any] = {
        "scene": scene.name,
        "episodes": len(episodes),
        "labels": {e: sum(1 for v in labels.values() if v == e) for e in EMOTION_COLOURS},
        "planners": {
            name: {**aggregate([m for m, _ in res]), "run_seconds": seconds[name]}
            for name, res in results.items()
        },
        "paired": {
            name: {"baseline": base, **paired([m for m, _ in results[base]], [m for m, _ in res])}
            for name, res in results.items()
            if name != base
        },
        "per_episode": {name: [m for m, _ in res] for name, res in results.items()},
    }
    if times is not None:
        report["bound"] = bound_report(
            times, {name: [m for m, _ in res] for name, res in results.items()}
        )
    return report, results


def format_table(report: dict[str, Any]) -> str:
    keys = (
        "success_rate",
        "collisions",
        "collisions_standing",
        "comfort_intrusions",
        "reachability_intrusions",
        "mean_time_s",
        "mean_path_m",
        "min_distance_m",
    )
    rows = [["planner", *keys]]
    for name, agg in report["planners"].items():
        rows.append(
            [name, *(f"{agg[k]:.3g}" if isinstance(agg[k], float) else str(agg[k]) for k in keys)]
        )
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    for name, agg in report["planners"].items():
        comfort, collisions = agg["comfort_intrusions"], agg["collisions"]
        c_new, c_brake = agg["comfort_appeared"], agg["comfort_braking"]
        m_new, m_brake = agg["collisions_moving_appeared"], agg["collisions_moving_braking"]
        lines.append(
            f"{name}: comfort intrusions {comfort} = {c_new} by people seen < 1 s + {c_brake} "
            f"within 1 s of braking (no feasible control) + {comfort - c_new - c_brake} planned; "
            f"moving collisions {collisions} = {m_new} + {m_brake} + "
            f"{collisions - m_new - m_brake}"
        )
    for name, p in report["paired"].items():
        lines.append(
            f"{name} vs {p['baseline']}: additional time {p['additional_time_pct']:+.1f}% "
            f"({p['both_succeeded']} episodes both finished), intrusions avoided "
            f"{p['intrusions_avoided']} (comfort {p['comfort_intrusions_avoided']})"
        )
    if "bound" in report:
        b = report["bound"]
        lines.append(
            f"bound (knows the future, top speed, no acceleration limit): no comfort intrusion "
            f"needed in {b['episodes_free']}/{b['episodes']} episodes"
        )
        for name, p in b["planners"].items():
            lines.append(
                f"  {name}: {p['time_over_bound_pct']:+.1f}% time over the bound "
                f"({p['both']} episodes), comfort intrusions {p['comfort_where_avoidable']} "
                f"where avoidable ({p['comfort_where_avoidable_appeared']} by people seen < 1 s) "
                f"+ {p['comfort_where_unavoidable']} where not"
            )
    return "\n".join(lines)


def write_plots(
    scene: Scene,
    episodes: list[Episode],
    results: dict[str, list[tuple[dict[str, Any], np.ndarray]]],
    report: dict[str, Any],
    folder: Path,
    labels: dict[int, str],
    *,
    gif: bool = True,
) -> list[Path]:
    """Per-episode paths, one summary chart per metric, and one GIF of the first episode."""
    written: list[Path] = []
    names = list(results)
    for k, ep in enumerate(episodes):
        fig, ax = plt.subplots(figsize=(6, 5))
        view = scene_background(ax, scene)
        for c, name in enumerate(names):
            m, traj = results[name][k]
            path = view(traj[:, 1:3])
            ax.plot(
                path[:, 0],
                path[:, 1],
                color=robot_colour(c),
                lw=1.5,
                label=f"{name} ({'ok' if m['success'] else 'failed'}, {m['time_s']:.1f} s)",
            )
        ends = view(np.array([ep.start, ep.goal]))
        ax.plot(*ends[0], "ko")
        ax.plot(*ends[1], "k*", ms=12)
        ax.set_title(f"{scene.name} episode {k}: t0 = {ep.start_time:.1f} s")
        ax.legend(fontsize=7)
        written.append(
            plots.save_figure(fig, folder / f"nav_{scene.name}_episode_{k:03d}.png", dpi=80)
        )
    for key in SUMMARY_KEYS:
        fig, ax = plt.subplots(figsize=(5, 3.5))
        values = [report["planners"][n][key] for n in names]
        ax.bar(names, values, color=[robot_colour(i) for i in range(len(names))])
        ax.set_title(f"{scene.name}: {key} ({len(episodes)} episodes)")
        fig.tight_layout()
        written.append(plots.save_figure(fig, folder / f"nav_{scene.name}_{key}.png"))
    if gif and episodes:
        written.append(
            animate_episode(
                scene,
                episodes[0],
                {n: results[n][0][1] for n in names},
                labels,
                folder / f"nav_{scene.name}_episode_000.gif",
            )
        )
    return written


def replay_steps_per_s(repeats: int = 5) -> float:
    """Replay speed: control steps per second of one episode with the `straight` planner among
    20 pedestrians crossing the robot's way (1000 steps of 0.1 s), the median over repeats."""
    from emonav import _core

    rng = np.random.default_rng(3)
    times = np.arange(0.0, 120.0, 0.4)
    rows = []
    for pid in range(20):
        y0, speed = rng.uniform(-8, 8), rng.uniform(0.8, 1.5) * rng.choice([-1, 1])
        x = rng.uniform(-10, 10) + speed * times
        rows += [(t, pid, xi, y0 + 0.1 * np.sin(t)) for t, xi in zip(times, x, strict=True)]
    rows.sort(key=lambda r: (r[0], r[1]))
    arr = np.array(rows)
    tracks = _core.PedestrianTracks(arr[:, 0], arr[:, 1].astype(np.int64), arr[:, 2:4])
    episode = [Episode((-20.0, 0.0), (500.0, 0.0), 5.0, 100.0)]  # never reached: 1000 steps
    rates = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        ((_, traj),) = run_on_tracks(tracks, episode, "straight", {})
        rates.append((len(traj) - 1) / (time.perf_counter() - t0))
    return float(np.median(rates))
