"""The replay benchmark's Python side (C++ `replay.hpp`, `planner.hpp`): robot episodes on a
real scene — generated deterministically, saved and reloaded as JSON so that every planner runs
the same ones — and running them in C++ with a planner by name: a preset (a named parameter set
of an algorithm, planner_presets()) or an algorithm of the registry.
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from emonav import _core, io
from emonav._validate import FloatArray
from emonav.datasets import Scene
from emonav.navigation import NavigatorParams
from emonav.obstacles import ObstacleMap


@dataclass(frozen=True)
class Episode:
    """One robot task: start and goal [m], the scene time it sets off [s], and its time limit."""

    start: tuple[float, float]
    goal: tuple[float, float]
    start_time: float
    timeout: float

    @property
    def distance(self) -> float:
        return float(np.hypot(self.goal[0] - self.start[0], self.goal[1] - self.start[1]))


PEDESTRIAN_MODELS = ("replay", "reactive")


@dataclass(frozen=True)
class RobotConfig:
    """The robot and the replay: Pepper-like holonomic disc, 0.1 s control period. `model`
    "unicycle" keeps the disc of `radius` with this speed and acceleration and the default turn
    limits; "bicycle" is the default 0.8 m × 0.5 m car body with this speed and acceleration (the
    `straight` and `orca` baselines plan for a disc of `radius` and the model tracks their
    velocity)."""

    radius: float = 0.3  #: [m]
    max_speed: float = 0.83  #: [m/s], the IROS paper's Pepper
    max_accel: float = 1.0  #: [m/s²]
    dt: float = 0.1  #: control period [s]
    goal_tolerance: float = 0.5  #: success within this of the goal [m]
    pedestrian_radius: float = 0.25  #: body radius of pedestrians, for collisions [m]
    model: str = "holonomic"  #: "holonomic", "unicycle" or "bicycle"
    #: "replay": pedestrians walk their recordings and never react to the robot (the IROS paper's
    #: protocol); "reactive": each walks its recording as an ORCA agent that gives way to the
    #: robot and returns to its track (replay.hpp, ReactiveCrowd)
    pedestrians: str = "replay"

    def __post_init__(self) -> None:
        if self.pedestrians not in PEDESTRIAN_MODELS:
            raise ValueError(
                f"pedestrians must be one of {', '.join(PEDESTRIAN_MODELS)}, "
                f"got {self.pedestrians!r}"
            )


def generate_episodes(
    scene: Scene, n: int, *, seed: int = 0, robot: RobotConfig | None = None
) -> list[Episode]:
    """`n` episodes, deterministic in (scene, n, seed): start and goal on opposite sides of the
    walkable area (the central 90 % of all recorded positions) on a line through the crowd, both
    clear of obstacles by 0.6 m and the start clear of pedestrians by 1.5 m when the robot sets
    off; start times drawn among frames with at least the median number of people present;
    timeout 3 × the straight-line time at top speed, plus 10 s."""
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n}")
    cfg = robot or RobotConfig()
    rng = np.random.default_rng(seed)
    pos = scene.positions
    lo = np.percentile(pos, 5, axis=0)
    hi = np.percentile(pos, 95, axis=0)
    centre, half = (lo + hi) / 2, (hi - lo) / 2
    times = scene.times()
    counts = np.array([len(scene.frame(t)[0]) for t in times])
    busy = times[counts >= max(1, int(np.median(counts)))]
    walls = walls_of(scene)
    episodes: list[Episode] = []
    tries = 0
    while len(episodes) < n:
        tries += 1
        if tries > 1000 * n:
            raise ValueError(
                f"could not place {n} episodes in {scene.name}: the area is too cluttered"
            )
        angle = rng.uniform(0, 2 * np.pi)
        d = np.array([np.cos(angle), np.sin(angle)])
        c = centre + rng.uniform(-0.2, 0.2, 2) * half
        # Half the length of the line through c inside the box, shrunk by 10 %.
        with np.errstate(divide="ignore"):
            reach = np.where(np.abs(d) > 1e-9, (half - np.abs(c - centre)) / np.abs(d), np.inf)
        length = 0.9 * float(reach.min())
        if length < 2.0:
            continue
        start, goal = c - length * d, c + length * d
        t0 = float(rng.choice(busy))
        if walls is not None and walls.distance(np.stack([start, goal])).min() < 0.6:
            continue
        _, xy = scene.frame(t0)
        if len(xy) and np.linalg.norm(xy - start, axis=1).min() < 1.5:
            continue
        timeout = 3.0 * 2 * length / cfg.max_speed + 10.0
        episodes.append(
            Episode(
                (float(start[0]), float(start[1])),
                (float(goal[0]), float(goal[1])),
                t0,
                round(timeout, 3),
            )
        )
    return episodes


def save_episodes(
    path: str | os.PathLike[str], scene: Scene, seed: int, episodes: list[Episode]
) -> Path:
    """Writes the episodes as JSON (atomically)."""
    return io.write_json(
        path, {"scene": scene.name, "seed": seed, "episodes": [asdict(e) for e in episodes]}
    )


def load_episodes(path: str | os.PathLike[str]) -> tuple[str, list[Episode]]:
    """(scene name, episodes) from a file written by save_episodes; errors name the file."""
    try:
        doc = json.loads(Path(path).read_text(encoding="utf-8"))
        episodes = [
            Episode(
                tuple(e["start"]), tuple(e["goal"]), float(e["start_time"]), float(e["timeout"])
            )
            for e in doc["episodes"]
        ]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ValueError(f"{path}: not an episodes file ({exc})") from None
    return str(doc["scene"]), episodes


def walls_of(scene: Scene) -> ObstacleMap | None:
    """The scene's static obstacles as an ObstacleMap, or None when it has none."""
    return scene.obstacle_map() if not scene.obstacles.is_empty else None


def episode_rows(episodes: list[Episode]) -> FloatArray:
    """(E, 6) rows [start x, start y, goal x, goal y, start_time, timeout] (the C++ input)."""
    arr = np.array([[*e.start, *e.goal, e.start_time, e.timeout] for e in episodes], dtype=float)
    return arr.reshape(-1, 6)


def tracks_of(scene: Scene) -> Any:
    """The scene's recorded tracks as the C++ replay reads them."""
    return _core.PedestrianTracks(scene.t, scene.ped_id, scene.positions)


def run_planner(
    scene: Scene,
    episodes: list[Episode],
    planner: str,
    labels: dict[int, str],
    *,
    robot: RobotConfig | None = None,
    tracks: Any = None,
    navigator: NavigatorParams | None = None,
    perceived: Any = None,
) -> list[tuple[dict[str, Any], FloatArray]]:
    """Runs every episode of `scene` with `planner` (a name from planner_names()) in C++;
    returns, per episode, its metrics and the robot's trajectory (T, 3) [t, x, y]. `tracks`
    (from tracks_of) may be passed to save rebuilding them. `navigator`: the Navigator's
    parameters (default NavigatorParams(); each Navigator preset sets proxemics and
    constant_velocity_hypothesis over them, the episode the control period from `robot`; the
    `navigator` algorithm takes them as they are). `perceived`
    (tracks_of a tracker's output of the same crowd): all the planner sees, while the metrics
    are judged against the scene's own tracks."""
    walls = walls_of(scene)
    return run_on_tracks(
        tracks if tracks is not None else tracks_of(scene), episodes, planner, labels,
        obstacles=walls, robot=robot, navigator=navigator, perceived=perceived,
    )  # fmt: skip


def run_on_tracks(
    tracks: Any,
    episodes: list[Episode],
    planner: str,
    labels: dict[int, str],
    *,
    obstacles: ObstacleMap | None = None,
    robot: RobotConfig | None = None,
    navigator: NavigatorParams | None = None,
    perceived: Any = None,
) -> list[tuple[dict[str, Any], FloatArray]]:
    """run_planner on tracks that need not come from a Scene (e.g. synthetic ones)."""
    if navigator is not None and not isinstance(navigator, NavigatorParams):
        raise ValueError(
            f"navigator must be an emonav.navigation.NavigatorParams, got {navigator!r}"
        )
    if planner not in planner_names():
        raise ValueError(
            f"unknown planner {planner!r}: known planners are {', '.join(planner_names())}"
        )
    cfg = robot or RobotConfig()
    results = _core.run_episodes(
        tracks,
        obstacles._impl if obstacles is not None else None,
        dict[Any, str](labels),
        episode_rows(episodes),
        planner,
        cfg.dt,
        cfg.goal_tolerance,
        cfg.pedestrian_radius,
        cfg.radius,
        cfg.max_speed,
        cfg.max_accel,
        cfg.model,
        cfg.pedestrians == "reactive",
        navigator,
        perceived,
    )
    return [(dict(m), np.asarray(traj)) for m, traj in results]


def planner_names() -> list[str]:
    """Every planner name run_planner (and `emonav bench nav --planners`) takes: the presets and
    the algorithms of the C++ registry, sorted."""
    return list(_core.planner_names())


@dataclass(frozen=True)
class PlannerPreset:
    """A named parameter set of an algorithm (C++ planner.hpp, PlannerPreset)."""

    name: str  #: what run_planner and --planners take, and the name in the report
    algorithm: str  #: the registered algorithm it runs
    changes: tuple[tuple[str, str], ...]  #: (NAME, VALUE) over the caller's parameters, in order
    description: str  #: one line


def planner_presets() -> list[PlannerPreset]:
    """The presets of the C++ table, in its order."""
    return [
        PlannerPreset(p.name, p.algorithm, tuple((n, v) for n, v in p.changes), p.description)
        for p in _core.planner_presets()
    ]


def algorithm_names() -> list[str]:
    """The algorithms of the C++ registry (the presets run them), sorted."""
    return list(_core.algorithm_names())
