"""emonav's ORCA against the reference implementation, RVO2 (the `pyrvo` wheel).

RVO2 computes in float. emonav's float mode evaluates the same formulas in the same order and
must reproduce RVO2's positions and velocities exactly, bit for bit, on random scenes with and
without obstacles, free-running for 100 steps. emonav's default double mode must agree within
float32 rounding: per step, from RVO2's state, every velocity within 1e-4 m/s, except in the rare
ill-conditioned steps (agents in exact contact, nearly antiparallel constraints) where float
rounding itself moves the answer by more — few, mostly small, and there float mode, fed the same
state, still matches RVO2 exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pyrvo  # the reference: a test dependency that `make setup` installs
import pytest

import emonav
from emonav.orca import preferred_velocities_towards

TOL = 1e-4  # m/s: float32 rounding of velocities of order 1 m/s, accumulated over one step
LARGE = 0.05  # m/s: double mode's outliers beyond this, at most one per scene
WORST = 0.6  # m/s: and none beyond this (measured: 0.55)
DT = 0.1
SPEED = 1.3


def f32(a: np.ndarray) -> np.ndarray:
    """Values representable in float, so both implementations start from the same numbers."""
    return np.asarray(a, dtype=np.float32).astype(np.float64)


@dataclass
class Scene:
    positions: np.ndarray
    goals: np.ndarray
    params: dict[str, np.ndarray]
    segments: np.ndarray
    polygons: list[np.ndarray]


def random_scene(seed: int, n: int, obstacles: bool) -> Scene:
    rng = np.random.default_rng(seed)
    side = np.sqrt(n / 0.3)  # 0.3 people per m²: dense enough for many interactions
    params = {
        "radius": f32(rng.uniform(0.2, 0.5, n)),
        "time_horizon": f32(rng.uniform(0.5, 3.0, n)),
        "obstacle_time_horizon": f32(rng.uniform(0.5, 3.0, n)),
        "max_speed": f32(rng.uniform(1.0, 2.5, n)),
        "neighbor_dist": f32(rng.uniform(2.0, 8.0, n)),
        "max_neighbors": rng.integers(1, 15, n),
    }
    segments = np.zeros((0, 2, 2))
    polygons: list[np.ndarray] = []
    if obstacles:
        k = max(2, n // 10)
        a = rng.uniform(-side / 2, side / 2, (k, 2))
        segments = f32(np.stack([a, a + rng.uniform(-3, 3, (k, 2))], axis=1))
        for _ in range(max(1, n // 40)):  # counter-clockwise boxes
            c = rng.uniform(-side / 2, side / 2, 2)
            h = rng.uniform(0.3, 1.5, 2)
            box = c + np.array([[-h[0], -h[1]], [h[0], -h[1]], [h[0], h[1]], [-h[0], h[1]]])
            polygons.append(f32(box))
    return Scene(
        positions=f32(rng.uniform(-side / 2, side / 2, (n, 2))),
        goals=rng.uniform(-side / 2, side / 2, (n, 2)),
        params=params,
        segments=segments,
        polygons=polygons,
    )


def rvo2_simulator(scene: Scene) -> pyrvo.RVOSimulator:
    sim = pyrvo.RVOSimulator()
    sim.set_time_step(DT)
    p = scene.params
    for i, pos in enumerate(scene.positions):
        sim.add_agent(
            tuple(pos),
            float(p["neighbor_dist"][i]),
            int(p["max_neighbors"][i]),
            float(p["time_horizon"][i]),
            float(p["obstacle_time_horizon"][i]),
            float(p["radius"][i]),
            float(p["max_speed"][i]),
            (0.0, 0.0),
        )
    # The same order as emonav's ObstacleMap: segments first, then polygons.
    for a, b in scene.segments:
        sim.add_obstacle([tuple(a), tuple(b)])
    for poly in scene.polygons:
        sim.add_obstacle([tuple(v) for v in poly])
    sim.process_obstacles()
    return sim


def emonav_crowd(scene: Scene, precision: str) -> emonav.Crowd:
    obstacles = None
    if len(scene.segments) or scene.polygons:
        obstacles = emonav.ObstacleMap(segments=scene.segments, polygons=scene.polygons)
    return emonav.Crowd(
        scene.positions, obstacles=obstacles, time_step=DT, precision=precision, **scene.params
    )


def rvo2_state(sim: pyrvo.RVOSimulator, n: int) -> tuple[np.ndarray, np.ndarray]:
    pos = np.array([sim.get_agent_position(i).to_tuple() for i in range(n)])
    vel = np.array([sim.get_agent_velocity(i).to_tuple() for i in range(n)])
    return pos, vel


def set_rvo2_preferred(sim: pyrvo.RVOSimulator, pref: np.ndarray) -> None:
    for i, v in enumerate(pref):
        sim.set_agent_pref_velocity(i, (float(v[0]), float(v[1])))


SIZES = [2, 10, 50, 200]


@pytest.mark.parametrize("obstacles", [False, True], ids=["open", "obstacles"])
@pytest.mark.parametrize("n", SIZES)
@pytest.mark.parametrize("seed", [0, 1])
def test_float_mode_reproduces_rvo2_free_running(seed: int, n: int, obstacles: bool) -> None:
    scene = random_scene(seed, n, obstacles)
    sim = rvo2_simulator(scene)
    crowd = emonav_crowd(scene, "float")
    speed = np.full(n, SPEED)
    for step in range(100):
        pos, _ = rvo2_state(sim, n)
        np.testing.assert_array_equal(crowd.positions, pos, err_msg=f"step {step}")
        pref = f32(preferred_velocities_towards(pos, scene.goals, speed, DT))
        set_rvo2_preferred(sim, pref)
        crowd.preferred_velocities = pref
        sim.do_step()
        crowd.step()
        _, vel = rvo2_state(sim, n)
        differ = np.flatnonzero((crowd.velocities != vel).any(axis=1))
        assert len(differ) == 0, (
            f"step {step}, agent {differ[0]}: {crowd.velocities[differ[0]]} vs {vel[differ[0]]}"
        )


@pytest.mark.parametrize("obstacles", [False, True], ids=["open", "obstacles"])
@pytest.mark.parametrize("n", SIZES)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_double_mode_agrees_within_float_rounding(seed: int, n: int, obstacles: bool) -> None:
    scene = random_scene(seed, n, obstacles)
    sim = rvo2_simulator(scene)
    double = emonav_crowd(scene, "double")
    single = emonav_crowd(scene, "float")
    speed = np.full(n, SPEED)
    beyond, large, worst = 0, 0, 0.0
    for step in range(100):
        pos, vel = rvo2_state(sim, n)
        pref = f32(preferred_velocities_towards(pos, scene.goals, speed, DT))
        set_rvo2_preferred(sim, pref)
        for crowd in (double, single):  # both start the step from RVO2's state
            crowd.positions, crowd.velocities, crowd.preferred_velocities = pos, vel, pref
            crowd.step()
        sim.do_step()
        _, rvo_vel = rvo2_state(sim, n)
        np.testing.assert_array_equal(single.velocities, rvo_vel, err_msg=f"float, step {step}")
        err_double = np.abs(double.velocities - rvo_vel).max(axis=1)
        beyond += int((err_double > TOL).sum())
        large += int((err_double > LARGE).sum())
        worst = max(worst, float(err_double.max()))
    # Ill-conditioned steps are rare: 35 of the 157,200 agent-steps of these 24 scenes (0.02 %),
    # at most 1 % in one scene (seed 1, n = 10: two agents pressed together for several steps,
    # the leg length sqrt(d² − (r₁ + r₂)²) cancels catastrophically in float). All but two are
    # below 0.05 m/s (the largest 0.042); the two, 0.45 and 0.55 m/s, in different scenes.
    assert beyond <= max(3, n * 100 // 100), f"{beyond} of {n * 100} agent-steps beyond {TOL}"
    assert large <= 1, f"{large} agent-steps beyond {LARGE} m/s"
    assert worst <= WORST, f"an agent-step {worst} m/s off RVO2's"
