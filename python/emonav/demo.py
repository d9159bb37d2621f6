"""`emonav demo`: the proxemic robot crosses a real crowd beside plain GVO.

The hotel scene of ETH/UCY (recorded pedestrians, replayed; they do not react to the robot, as in
the paper's evaluation) gets the benchmark's episodes (`emonav bench nav`, same seed, same
generator); `gvo` (physical radii), `proxemic` (emotion-aware, through the Navigator) and
`proxemic-neutral` (neutral distances for everyone) run each of them, and the demo writes a
metrics table (Markdown and JSON, with the omniscient reference of `bench nav --bound`: how soon
a robot that knew the future could have arrived without any comfort intrusion), the robots' paths
over the scene image, one chart per metric, and a GIF of one episode with both robots, each
pedestrian coloured by its evaluation label and drawn with its comfort disc. Without the data
folder it runs the same on a synthetic ORCA crowd and says so.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from emonav import figures, io, replay
from emonav._validate import FloatArray
from emonav.bench import nav
from emonav.datasets import Scene, find_data_root, load_scene
from emonav.orca import AgentParams, Crowd

DEFAULT_SCENE = "hotel"
DEFAULT_PLANNERS = ("gvo", "proxemic", "proxemic-neutral")
DEFAULT_EPISODES = 20  # enough for the table to say what 50 say (5 hinged on one blocked goal)
TABLE_KEYS = (
    "success_rate",
    "collisions",
    "comfort_intrusions",
    "comfort_time_s",
    "reachability_intrusions",
    "reachability_time_s",
    "mean_time_s",
    "mean_path_m",
    "min_distance_m",
    "braked_episodes",
)


@dataclass(frozen=True)
class DemoScene:
    """The crowd the demo runs on: a recorded scene, or the synthetic stand-in and why."""

    scene: Scene
    synthetic: bool
    description: str


def synthetic_crossing(*, seed: int = 0, duration: float = 90.0, time_step: float = 0.4) -> Scene:
    """A synthetic stand-in for a recorded scene: an ORCA crowd in a 14 m × 10 m square, two
    streams crossing at right angles (each walker turns back on reaching the far side) and two
    groups of three standing in conversation, recorded every `time_step` seconds for `duration`
    seconds like the ETH/UCY annotations."""
    rng = np.random.default_rng(seed)
    half = np.array([7.0, 5.0])
    n_walk = 10
    # Stream 0 walks along x, stream 1 along y; lateral places spread over the square.
    axis = np.arange(n_walk) % 2
    start = rng.uniform(-1, 1, (n_walk, 2)) * (half - 0.8)
    side = rng.choice([-1.0, 1.0], n_walk)
    goal = start.copy()
    goal[np.arange(n_walk), axis] = side * (half[axis] + 1.0)
    standing = np.array([[-2.0, 2.0], [-1.4, 2.6], [-1.3, 1.6], [2.5, -2.2], [3.1, -1.6]])
    standing = standing + rng.normal(0, 0.1, standing.shape)
    positions = np.concatenate([start, standing])
    speeds = np.concatenate([rng.uniform(0.8, 1.3, n_walk), np.zeros(len(standing))])
    crowd = Crowd(positions, params=AgentParams(max_speed=1.8, time_horizon=2.0, neighbor_dist=6.0))
    goals = np.concatenate([goal, positions[n_walk:]])
    dt = crowd.time_step
    every = round(time_step / dt)
    rows: list[FloatArray] = []
    ids = np.arange(len(positions), dtype=float)
    for k in range(round(duration / dt) + 1):
        if k % every == 0:
            p = crowd.positions
            rows.append(np.column_stack([np.full(len(p), k * dt), ids, p]))
        arrived = np.linalg.norm(crowd.positions[:n_walk] - goals[:n_walk], axis=1) < 0.5
        if arrived.any():  # turn back towards the other side
            goals[:n_walk][arrived, axis[arrived]] *= -1.0
        crowd.steer_towards(goals, speeds)
        crowd.step()
    table = np.concatenate(rows)
    return Scene(
        name="synthetic",
        source=Path("synthetic-orca-crossing"),
        t=np.round(table[:, 0], 6),
        ped_id=table[:, 1].astype(np.int64),
        x=table[:, 2],
        y=table[:, 3],
        time_step=time_step,
    )


def demo_scene(name: str = DEFAULT_SCENE, *, synthetic: bool = False, seed: int = 0) -> DemoScene:
    """The recorded scene `name`, or — when there is no data folder at all, or `synthetic` is
    asked for — the synthetic ORCA crossing. With a data folder, a scene that does not load is
    an error (a typo must not pass for a run on recorded data)."""
    if not synthetic:
        try:
            if not Path(name).exists():
                find_data_root()
        except FileNotFoundError as exc:
            reason = f"scene {name!r} is not available ({exc})"
        else:
            scene = load_scene(name)
            return DemoScene(
                scene,
                False,
                f"{scene.name}: recorded crowd ({scene.num_pedestrians} pedestrians, "
                f"{scene.duration:.0f} s, from {scene.source})",
            )
    else:
        reason = "asked for with --synthetic"
    scene = synthetic_crossing(seed=seed)
    return DemoScene(
        scene,
        True,
        f"SYNTHETIC ORCA crowd, not recorded data: {reason}. Two streams crossing a 14 m × 10 m "
        f"square and two standing groups ({scene.num_pedestrians} pedestrians, "
        f"{scene.duration:.0f} s). Set EMONAV_DATA to the data folder to run on {name}.",
    )


def _finite(obj: Any) -> Any:
    """`obj` with every NaN or infinity replaced by None (JSON has neither)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_finite(v) for v in obj]
    return obj


def markdown_table(report: dict[str, Any], description: str) -> str:
    """The report's planners as a Markdown table, with the paired comparisons below."""

    def cell(v: Any) -> str:
        if isinstance(v, float):
            return f"{v:.3g}" if math.isfinite(v) else "-"
        return str(v)

    lines = [
        f"# emonav demo: {report['scene']}, {report['episodes']} episodes",
        "",
        description,
        "",
        "Evaluation labels (EnKF-EM + TEM over each whole track): "
        + ", ".join(f"{k} {v}" for k, v in report["labels"].items()),
        "",
        "| planner | " + " | ".join(TABLE_KEYS) + " |",
        "|---" * (len(TABLE_KEYS) + 1) + "|",
    ]
    for name, agg in report["planners"].items():
        lines.append(f"| {name} | " + " | ".join(cell(agg[k]) for k in TABLE_KEYS) + " |")
    lines.append("")
    for name, p in report["paired"].items():
        lines.append(
            f"- {name} vs {p['baseline']}: additional time {cell(p['additional_time_pct'])} % "
            f"({p['both_succeeded']} episodes both finished), intrusions avoided "
            f"{p['intrusions_avoided']} (comfort {p['comfort_intrusions_avoided']})"
        )
    if "bound" in report:
        b = report["bound"]
        lines += [
            "",
            f"A robot that knew the future (top speed, no acceleration limit) could have reached "
            f"the goal without any comfort intrusion in {b['episodes_free']} of {b['episodes']} "
            "episodes (`emonav bench nav --bound`); against that reference:",
        ]
        for name, p in b["planners"].items():
            lines.append(
                f"- {name}: time {_signed(p['time_over_bound_pct'])} % against it "
                f"({p['both']} episodes), "
                f"comfort intrusions {p['comfort_where_avoidable']} where avoidable, "
                f"{p['comfort_where_unavoidable']} where not"
            )
    lines += [
        "",
        "Counts are totals over the episodes; times and paths are means over the successful "
        "ones. collisions: while the robot moves; intrusions: events of the robot's body "
        "entering a pedestrian's comfort (reachability) distance of Table III.",
    ]
    return "\n".join(lines) + "\n"


def _signed(v: float) -> str:
    return f"{v:+.1f}" if math.isfinite(v) else "-"


def showcase_episode(report: dict[str, Any], planners: Sequence[str]) -> int:
    """The episode where the emotion-aware planner avoids the most comfort intrusions of the
    baseline (the first episode when nobody intrudes)."""
    per = report["per_episode"]
    base = per[planners[0]]
    other = per["proxemic"] if "proxemic" in per else per[planners[-1]]
    gain = [
        b["comfort_intrusions"] - o["comfort_intrusions"] for b, o in zip(base, other, strict=True)
    ]
    return int(np.argmax(gain)) if max(gain) > 0 else 0


def main(
    out: Path,
    *,
    scene: str = DEFAULT_SCENE,
    episodes: int = DEFAULT_EPISODES,
    planners: Sequence[str] = DEFAULT_PLANNERS,
    seed: int = 0,
    gif: bool = True,
    synthetic: bool = False,
    progress: bool = True,
) -> list[Path]:
    """Runs the demo into `out`; returns the files written. The first planner is the baseline
    the others are compared with."""
    planners = list(planners)
    known = replay.planner_names()
    unknown = [p for p in planners if p not in known]
    if unknown or not planners:
        what = f"unknown planner {unknown[0]!r}" if unknown else "no planner given"
        raise ValueError(f"{what}: known planners are {', '.join(known)}")
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    data = demo_scene(scene, synthetic=synthetic, seed=seed)
    print(("NOTE: " if data.synthetic else "scene: ") + data.description, flush=True)
    s = data.scene
    eps = replay.generate_episodes(s, episodes, seed=seed)
    labels = nav.evaluation_labels(s)
    report, results = nav.run(
        s, eps, planners, baseline=planners[0], labels=labels, progress=progress, with_bound=True
    )
    report = {"data": {"synthetic": data.synthetic, "description": data.description}, **report}
    print(nav.format_table(report))
    with io.atomic_folder(out) as tmp:  # all the files, or none of them
        written = [
            io.write_text(tmp / "metrics.md", markdown_table(report, data.description)),
            io.write_json(tmp / "metrics.json", _finite(report)),
        ]
        written += nav.write_plots(s, eps, results, report, tmp, labels, gif=False)
        if gif:
            k = showcase_episode(report, planners)
            shown = [n for n in planners if n in ("gvo", "proxemic")] or planners[:2]
            print(f"animating episode {k} ({', '.join(shown)})", file=sys.stderr, flush=True)
            written.append(
                figures.animate_episode(
                    s,
                    eps[k],
                    {n: results[n][k][1] for n in shown},
                    labels,
                    tmp / f"demo_{s.name}_episode_{k:03d}.gif",
                )
            )
        return [out / p.relative_to(tmp) for p in written]
