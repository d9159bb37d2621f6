"""The replay simulator's speed figure of `emonav bench perf`."""

from __future__ import annotations

import time

import numpy as np

from emonav import _core
from emonav.replay import Episode, run_on_tracks


def replay_steps_per_s(repeats: int = 5) -> float:
    """Replay speed: control steps per second of one episode with the `straight` planner among
    20 pedestrians crossing the robot's way (1000 steps of 0.1 s), the median over repeats."""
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
