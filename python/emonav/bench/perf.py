"""`emonav bench perf`: named speed figures, measured side by side in one run.

ORCA: microseconds per agent per step of a whole-crowd step, for emonav and for RVO2 (the `pyrvo`
wheel) on the same scene, both single-threaded, and their ratio (emonav / RVO2: < 1 is faster).
The scene: N pedestrians uniformly on a disc at 0.5 people/m², each walking to the antipodal
point, re-steered every step; only the step calls are timed, repetitions interleave the two
implementations, and each figure is the median over repetitions.

Perception's figures (detection + tracking, the tracker alone) are in `emonav.bench.track`.
"""

from __future__ import annotations

import os
import platform
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from emonav import _core
from emonav._validate import FloatArray
from emonav.orca import AgentParams, Crowd, preferred_velocities_towards

SPEED = 1.3  # m/s
TIME_STEP = 0.1  # s


def disc_scene(n: int, seed: int = 7) -> tuple[FloatArray, FloatArray]:
    """n start positions uniformly on a disc at 0.5 people/m² (float-representable), and goals."""
    rng = np.random.default_rng(seed)
    radius = np.sqrt(n / (0.5 * np.pi))
    pts = np.empty((0, 2))
    while len(pts) < n:
        cand = rng.uniform(-radius, radius, (2 * n, 2))
        pts = np.concatenate([pts, cand[(cand**2).sum(axis=1) <= radius**2]])
    pos = pts[:n].astype(np.float32).astype(np.float64)
    return pos, -pos


def time_emonav(positions: FloatArray, goals: FloatArray, steps: int) -> float:
    """Seconds spent in `steps` crowd steps (steering not timed)."""
    crowd = Crowd(positions, params=AgentParams(), time_step=TIME_STEP)
    spent = 0.0
    for _ in range(steps):
        crowd.steer_towards(goals, SPEED)
        t0 = time.perf_counter()
        crowd.step()
        spent += time.perf_counter() - t0
    return spent


def time_rvo2(positions: FloatArray, goals: FloatArray, steps: int) -> float:
    """The same scene in RVO2, same parameters; seconds spent in do_step."""
    import pyrvo

    p = AgentParams()
    sim = pyrvo.RVOSimulator()
    sim.set_time_step(TIME_STEP)
    for pos in positions:
        sim.add_agent(
            (float(pos[0]), float(pos[1])),
            p.neighbor_dist,
            p.max_neighbors,
            p.time_horizon,
            p.obstacle_time_horizon,
            p.radius,
            p.max_speed,
            (0.0, 0.0),
        )
    sim.process_obstacles()
    n = len(positions)
    spent = 0.0
    for _ in range(steps):
        now = np.array([sim.get_agent_position(i).to_tuple() for i in range(n)])
        pref = preferred_velocities_towards(now, goals, np.full(n, SPEED), TIME_STEP)
        for i in range(n):
            sim.set_agent_pref_velocity(i, (float(pref[i, 0]), float(pref[i, 1])))
        t0 = time.perf_counter()
        sim.do_step()
        spent += time.perf_counter() - t0
    return spent


def orca_figures(
    sizes: tuple[int, ...] = (100, 1000),
    steps: int = 100,
    repeats: int = 5,
    progress: Callable[[str], None] | None = None,
) -> dict[str, float]:
    """The ORCA figures; RVO2 ones are left out (with a note) when pyrvo is not installed."""
    try:
        import pyrvo  # noqa: F401

        have_rvo2 = True
    except ImportError:
        have_rvo2 = False
    out: dict[str, float] = {}
    for n in sizes:
        pos, goals = disc_scene(n)
        ours: list[float] = []
        ref: list[float] = []
        for _ in range(repeats):
            ours.append(time_emonav(pos, goals, steps))
            if have_rvo2:
                ref.append(time_rvo2(pos, goals, steps))
        scale = 1e6 / (n * steps)
        out[f"orca_us_per_agent_step_{n}"] = float(np.median(ours)) * scale
        if have_rvo2:
            out[f"rvo2_us_per_agent_step_{n}"] = float(np.median(ref)) * scale
            ratios = np.array(ours) / np.array(ref)  # paired by repetition
            out[f"orca_vs_rvo2_ratio_{n}"] = float(np.median(ratios))
        if progress:
            progress(f"orca n={n}: done")
    return out


def environment() -> dict[str, Any]:
    """Where the figures were measured."""
    return {
        "emonav": _core.__version__,
        "python": platform.python_version(),
        "machine": platform.machine(),
        "processor": platform.processor() or platform.machine(),
        "cpus": os.cpu_count(),
        "single_threaded": True,
    }
