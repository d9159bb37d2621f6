"""Crowd scenarios for demos, tests and benchmarks: start positions, goals and walking speeds."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from emonav._validate import FloatArray
from emonav.obstacles import ObstacleMap
from emonav.orca import AgentParams, Crowd


@dataclass(frozen=True)
class Scenario:
    """Who starts where, walks where, how fast, among which obstacles.

    Attributes
    ----------
    name : short identifier, used in file names
    positions, goals : (N, 2) float, metres, world frame
    speeds : (N,) preferred walking speed [m/s]
    group : (N,) int, which stream or party each person belongs to (for colours)
    obstacles : ObstacleMap or None
    params : ORCA parameters of every agent
    """

    name: str
    positions: FloatArray
    goals: FloatArray
    speeds: FloatArray
    group: np.ndarray
    obstacles: ObstacleMap | None = None
    params: AgentParams = field(default_factory=AgentParams)

    def crowd(self, time_step: float = 0.1) -> Crowd:
        """A fresh ORCA crowd at the start positions."""
        return Crowd(
            self.positions, params=self.params, obstacles=self.obstacles, time_step=time_step
        )


def circle_swap(n: int = 24, radius: float = 10.0, *, seed: int = 0) -> Scenario:
    """`n` people evenly spaced on a circle walk to the antipodal point, at speeds spread over
    0.9–1.5 m/s (people do not all walk alike, and ORCA needs no perturbation then)."""
    if n < 2 or radius <= 0:
        raise ValueError(f"circle_swap needs n >= 2 and radius > 0, got n={n}, radius={radius}")
    rng = np.random.default_rng(seed)
    angle = 2 * np.pi * np.arange(n) / n
    start = radius * np.stack([np.cos(angle), np.sin(angle)], axis=1)
    return Scenario(
        name="circle",
        positions=start,
        goals=-start,
        speeds=rng.uniform(0.9, 1.5, n),
        group=np.arange(n) % 2,
        params=AgentParams(max_speed=2.0, time_horizon=3.0, neighbor_dist=10.0),
    )


def corridor(
    n_per_side: int = 14, length: float = 20.0, width: float = 4.0, *, seed: int = 0
) -> Scenario:
    """Two opposing streams in a corridor `length` × `width` metres bounded by two walls: one
    stream starts at the left end and walks to the right end, the other the reverse."""
    if n_per_side < 1 or length <= 4 or width <= 1.2:
        raise ValueError(
            f"corridor needs n_per_side >= 1, length > 4 and width > 1.2, got "
            f"{n_per_side}, {length}, {width}"
        )
    rng = np.random.default_rng(seed)
    half_l, half_w = length / 2, width / 2
    lane = half_w - 0.6  # people keep 0.6 m from the walls at the start

    def stream(x0: float, direction: float) -> FloatArray:
        # Rows of three, 0.9 m apart along the corridor, each person at a random lateral offset.
        k = np.arange(n_per_side)
        xs = x0 + direction * 0.9 * (k // 3) + rng.uniform(-0.1, 0.1, n_per_side)
        ys = np.linspace(-lane, lane, 3)[k % 3] + rng.uniform(-0.25, 0.25, n_per_side)
        return np.stack([xs, ys], axis=1)

    left = stream(-half_l + 0.5, +1.0)
    right = stream(half_l - 0.5, -1.0)
    positions = np.concatenate([left, right])
    # Each walks straight down the corridor and out of it, keeping its place in the formation,
    # so no two people share a goal.
    shift = np.array([length + 1.0, 0.0])
    goals = np.concatenate([left + shift, right - shift])
    walls = np.array(
        [[[-half_l, -half_w], [half_l, -half_w]], [[-half_l, half_w], [half_l, half_w]]]
    )
    return Scenario(
        name="corridor",
        positions=positions,
        goals=goals,
        speeds=rng.uniform(1.0, 1.4, 2 * n_per_side),
        group=np.repeat([0, 1], n_per_side),
        obstacles=ObstacleMap(segments=walls),
        params=AgentParams(max_speed=1.8, time_horizon=2.0, neighbor_dist=6.0),
    )
