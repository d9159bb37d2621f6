"""The replay benchmark's protocol (`emonav bench nav`): every planner on the same episodes of a
real scene, measured the same way.

Intrusions are judged with each pedestrian's evaluation label — estimated once per scene from the
whole recorded track (EnKF-EM + TEM) and shared by every planner. Aggregates are totals over the
episodes, but times and paths, which are means over the successful episodes; paired figures
compare a planner with the baseline on the same episodes; the omniscient bound says how soon a
robot that knew the future could have arrived without any comfort intrusion.
"""

from __future__ import annotations

import sys
import time
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from tqdm import tqdm

from emonav import _core
from emonav._validate import FloatArray
from emonav.datasets import Scene
from emonav.emotion import whole_track_emotions
from emonav.navigation import NavigatorParams
from emonav.replay import Episode, RobotConfig, episode_rows, run_planner, tracks_of, walls_of

#: One episode's metrics as the C++ replay measures them (replay.hpp, EpisodeMetrics).
EpisodeMetrics = dict[str, Any]
#: One planner's episodes: per episode, its metrics and the robot's trajectory (T, 3) [t, x, y].
PlannerRuns = list[tuple[EpisodeMetrics, FloatArray]]


def evaluation_labels(scene: Scene) -> dict[int, str]:
    """Each pedestrian's label from its whole recorded track (EnKF-EM, then TEM)."""
    return whole_track_emotions(scene.t, scene.ped_id, scene.positions).by_id()


@dataclass(frozen=True)
class Aggregate:
    """One planner over the episodes: counts are totals, times and paths means over the
    successful episodes (NaN when none succeeded)."""

    episodes: int
    success_rate: float
    collisions: int  #: while the robot moves
    collisions_standing: int  #: a pedestrian walking into the standing robot
    comfort_intrusions: int
    # Where they came from (replay.hpp, EpisodeMetrics): people seen for under a second, within a
    # second of the planner braking (no feasible control), the rest planned.
    comfort_appeared: int
    comfort_braking: int
    collisions_moving_appeared: int
    collisions_moving_braking: int
    comfort_time_s: float
    reachability_intrusions: int
    reachability_time_s: float
    mean_time_s: float
    mean_path_m: float
    min_distance_m: float
    mean_accel: float
    max_accel: float
    mean_jerk: float
    braked_episodes: int

    def to_json(self) -> dict[str, float | int]:
        """The report's entry: the fields by name, in this order."""
        return asdict(self)


def aggregate(metrics: list[EpisodeMetrics]) -> Aggregate:
    ok = [m for m in metrics if m["success"]]

    def mean_ok(key: str) -> float:
        return float(np.mean([m[key] for m in ok])) if ok else float("nan")

    def total(key: str) -> int:
        return int(sum(m[key] for m in metrics))

    return Aggregate(
        episodes=len(metrics),
        success_rate=len(ok) / len(metrics),
        collisions=total("collisions_moving"),
        collisions_standing=total("collisions_standing"),
        comfort_intrusions=total("comfort_intrusions"),
        comfort_appeared=total("comfort_appeared"),
        comfort_braking=total("comfort_braking"),
        collisions_moving_appeared=total("collisions_moving_appeared"),
        collisions_moving_braking=total("collisions_moving_braking"),
        comfort_time_s=float(sum(m["comfort_time_s"] for m in metrics)),
        reachability_intrusions=total("reachability_intrusions"),
        reachability_time_s=float(sum(m["reachability_time_s"] for m in metrics)),
        mean_time_s=mean_ok("time_s"),
        mean_path_m=mean_ok("path_m"),
        min_distance_m=float(min(m["min_distance_m"] for m in metrics)),
        mean_accel=float(np.mean([m["mean_accel"] for m in metrics])),
        max_accel=float(max(m["max_accel"] for m in metrics)),
        mean_jerk=float(np.mean([m["mean_jerk"] for m in metrics])),
        braked_episodes=total("braked"),
    )


@dataclass(frozen=True)
class Paired:
    """A planner against the baseline on the same episodes."""

    baseline: str
    both_succeeded: int  #: episodes both finished
    additional_time_pct: float  #: over the episodes both finished (NaN: none)
    intrusions_avoided: int  #: comfort + reachability events, over all the episodes
    comfort_intrusions_avoided: int

    def to_json(self) -> dict[str, float | int | str]:
        return asdict(self)


def paired(base: list[EpisodeMetrics], other: list[EpisodeMetrics], *, baseline: str) -> Paired:
    """`other` against `base` (the planner named `baseline`) on the same episodes: additional
    time (%) over the episodes both finished, and intrusions (comfort + reachability events)
    avoided over all of them."""
    both = [(b, o) for b, o in zip(base, other, strict=True) if b["success"] and o["success"]]
    tb = sum(b["time_s"] for b, _ in both)
    to = sum(o["time_s"] for _, o in both)

    def intrusions(ms: list[EpisodeMetrics]) -> int:
        return int(sum(m["comfort_intrusions"] + m["reachability_intrusions"] for m in ms))

    return Paired(
        baseline=baseline,
        both_succeeded=len(both),
        additional_time_pct=100.0 * (to - tb) / tb if tb > 0 else float("nan"),
        intrusions_avoided=intrusions(base) - intrusions(other),
        comfort_intrusions_avoided=int(
            sum(b["comfort_intrusions"] for b in base) - sum(o["comfort_intrusions"] for o in other)
        ),
    )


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


@dataclass(frozen=True)
class AgainstBound:
    """One planner against the omniscient reference."""

    both: int  #: episodes with an intrusion-free path that the planner finished
    time_over_bound_pct: float  #: the planner's additional time over it there (NaN: none)
    comfort_where_avoidable: int  #: its comfort intrusions where an intrusion-free path exists
    #: of which by people seen for under a second (the reference knew them all along)
    comfort_where_avoidable_appeared: int
    comfort_where_unavoidable: int  #: where none exists (at least one each)

    def to_json(self) -> dict[str, float | int]:
        return asdict(self)


@dataclass(frozen=True)
class BoundReport:
    """The reference over the episodes, and each planner against it."""

    episodes_free: int  #: episodes where an intrusion-free path exists
    episodes: int
    arrival_s: list[float | None]  #: the reference's arrival per episode [s] (None: no path)
    planners: dict[str, AgainstBound]

    def to_json(self) -> dict[str, Any]:
        return {
            "episodes_free": self.episodes_free,
            "episodes": self.episodes,
            "arrival_s": list(self.arrival_s),
            "planners": {name: p.to_json() for name, p in self.planners.items()},
        }


def bound_report(times: np.ndarray, results: dict[str, list[EpisodeMetrics]]) -> BoundReport:
    """The reference against each planner's per-episode metrics: in how many episodes an
    intrusion-free path exists, and on the episodes where it does and the planner finished, the
    planner's additional time over it (%), its comfort intrusions there (and of those, the ones
    by people seen for under a second, whom the reference knew all along), and those of all the
    episodes where none exists (unavoidable: at least one each)."""
    free = np.isfinite(times)
    planners: dict[str, AgainstBound] = {}
    for name, metrics in results.items():
        ok = [k for k, m in enumerate(metrics) if free[k] and m["success"]]
        tb = float(sum(times[k] for k in ok))
        tp = float(sum(metrics[k]["time_s"] for k in ok))
        planners[name] = AgainstBound(
            both=len(ok),
            time_over_bound_pct=100.0 * (tp - tb) / tb if tb > 0 else float("nan"),
            comfort_where_avoidable=int(
                sum(m["comfort_intrusions"] for k, m in enumerate(metrics) if free[k])
            ),
            comfort_where_avoidable_appeared=int(
                sum(m["comfort_appeared"] for k, m in enumerate(metrics) if free[k])
            ),
            comfort_where_unavoidable=int(
                sum(m["comfort_intrusions"] for k, m in enumerate(metrics) if not free[k])
            ),
        )
    return BoundReport(
        episodes_free=int(free.sum()),
        episodes=len(times),
        arrival_s=[float(t) if np.isfinite(t) else None for t in times],
        planners=planners,
    )


@dataclass(frozen=True)
class NavResults:
    """What run_planners measured: per planner (in the order given), its runs of the episodes
    and its wall-clock time [s]; the omniscient reference's arrivals when asked for."""

    scene: str
    episodes: int
    labels: dict[int, str]  #: the evaluation labels, {pedestrian id: label}
    baseline: str  #: the planner the others are paired against
    runs: dict[str, PlannerRuns]
    seconds: dict[str, float]
    bound_s: np.ndarray | None = None  #: (E,) bound()'s arrivals [s], NaN: no path

    def metrics(self, name: str) -> list[EpisodeMetrics]:
        """The planner's per-episode metrics."""
        return [m for m, _ in self.runs[name]]

    def aggregates(self) -> dict[str, Aggregate]:
        return {name: aggregate(self.metrics(name)) for name in self.runs}

    def paired(self) -> dict[str, Paired]:
        """Every planner but the baseline, against it."""
        base = self.metrics(self.baseline)
        return {
            name: paired(base, self.metrics(name), baseline=self.baseline)
            for name in self.runs
            if name != self.baseline
        }

    def against_bound(self) -> BoundReport | None:
        if self.bound_s is None:
            return None
        return bound_report(self.bound_s, {name: self.metrics(name) for name in self.runs})


def run_planners(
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
) -> NavResults:
    """Runs the planners (names from replay.planner_names()) on the episodes. `labels` are the
    evaluation labels (default: evaluation_labels(scene)); `navigator` the Navigator presets'
    parameters (replay.run_planner); `with_bound`: also the omniscient reference (bound();
    holonomic robots only); `perceived`: a tracker's tracks of the same crowd (same clock): the
    planners see only them, judged against `scene`."""
    base = baseline or planners[0]
    if base not in planners:
        raise ValueError(f"baseline {base!r} is not among the planners {planners}")
    labels = labels if labels is not None else evaluation_labels(scene)
    tracks = tracks_of(scene)
    seen = tracks_of(perceived) if perceived is not None else None
    # The reference first: a configuration it does not cover is refused before any work.
    times = bound(scene, episodes, labels, robot=robot, tracks=tracks) if with_bound else None
    runs: dict[str, PlannerRuns] = {}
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
        out: PlannerRuns = []
        for ep in episodes:  # one C++ call per episode, for the progress bar
            out += run_planner(
                scene, [ep], name, labels, robot=robot, tracks=tracks, navigator=navigator,
                perceived=seen,
            )  # fmt: skip
            bar.update(1)
        runs[name] = out
        seconds[name] = time.perf_counter() - t0
    bar.close()
    return NavResults(scene.name, len(episodes), labels, base, runs, seconds, times)
