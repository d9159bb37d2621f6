"""ORCA crowds (C++ `orca.hpp`): the pedestrian motion model, on whole arrays.

Every method takes or returns arrays over all agents — positions (N, 2), velocities (N, 2),
preferred velocities (N, 2), per-agent parameters (N,) — so a step of the whole crowd is one
call into C++. Semantics follow RVO2 2.0; see the C++ header for the algorithm.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from emonav import _core
from emonav._validate import FloatArray, as_points, per_agent
from emonav.obstacles import ObstacleMap

_DEFAULTS = _core.AgentParams()


@dataclass(frozen=True)
class AgentParams:
    """Per-agent ORCA parameters; defaults (from the C++ struct) describe a walking pedestrian.

    Attributes
    ----------
    radius : effective radius r [m], > 0
    time_horizon : planning horizon τ against other agents [s], > 0
    obstacle_time_horizon : planning horizon against static obstacles [s], > 0
    max_speed : speed limit [m/s], ≥ 0
    neighbor_dist : agents farther than this are ignored [m], ≥ 0
    max_neighbors : at most this many nearest agents are considered, ≥ 0
    """

    radius: float = _DEFAULTS.radius
    time_horizon: float = _DEFAULTS.time_horizon
    obstacle_time_horizon: float = _DEFAULTS.obstacle_time_horizon
    max_speed: float = _DEFAULTS.max_speed
    neighbor_dist: float = _DEFAULTS.neighbor_dist
    max_neighbors: int = _DEFAULTS.max_neighbors

    def __post_init__(self) -> None:
        self.to_core()  # raises ValueError quoting the first bad value

    def to_core(self) -> _core.AgentParams:
        """The C++ struct, validated."""
        p = _core.AgentParams()
        for name, value in asdict(self).items():
            if name == "max_neighbors":
                if not float(value).is_integer():
                    raise ValueError(f"max_neighbors must be an integer, got {value}")
                value = int(value)
            setattr(p, name, value)
        p.validate()
        return p


@dataclass(frozen=True)
class OrcaResult:
    """Outcome of one ORCA velocity query."""

    velocity: FloatArray  #: (2,) the collision-avoiding velocity [m/s]
    feasible: bool  #: every half-plane was satisfied (False: least violation, 3-D program)
    num_agent_lines: int  #: half-planes from neighbouring agents
    num_obstacle_lines: int  #: half-planes from obstacle edges


_PARAM_NAMES = (
    "radius",
    "time_horizon",
    "obstacle_time_horizon",
    "max_speed",
    "neighbor_dist",
    "max_neighbors",
)


class Crowd:
    """A crowd of ORCA agents among static obstacles, advanced in lock-step.

    Parameters
    ----------
    positions : (N, 2) float, metres, world frame
    velocities : (N, 2) float, m/s; default zero
    preferred_velocities : (N, 2) float, m/s; default zero
    params : AgentParams shared by every agent (default: a pedestrian)
    radius, time_horizon, obstacle_time_horizon, max_speed, neighbor_dist, max_neighbors :
        per-agent overrides of `params`, each a scalar or an (N,) array
    obstacles : ObstacleMap or None
    time_step : Δt [s], > 0
    precision : "double" (default) or "float": the same algorithm in single precision with
        positions rounded to float each step, which reproduces RVO2's own numbers

    Raises ValueError naming the argument for a wrong shape, a non-finite value or a parameter
    out of range; nothing is half-built.
    """

    def __init__(
        self,
        positions: Any,
        *,
        velocities: Any = None,
        preferred_velocities: Any = None,
        params: AgentParams | None = None,
        radius: Any = None,
        time_horizon: Any = None,
        obstacle_time_horizon: Any = None,
        max_speed: Any = None,
        neighbor_dist: Any = None,
        max_neighbors: Any = None,
        obstacles: ObstacleMap | None = None,
        time_step: float = 0.1,
        precision: str = "double",
    ) -> None:
        pos = as_points(positions, "positions")
        n = len(pos)
        vel = np.zeros((n, 2)) if velocities is None else as_points(velocities, "velocities", n)
        pref = (
            np.zeros((n, 2))
            if preferred_velocities is None
            else as_points(preferred_velocities, "preferred_velocities", n)
        )
        base = params if params is not None else AgentParams()
        overrides = {
            "radius": radius,
            "time_horizon": time_horizon,
            "obstacle_time_horizon": obstacle_time_horizon,
            "max_speed": max_speed,
            "neighbor_dist": neighbor_dist,
            "max_neighbors": max_neighbors,
        }
        arrays = {
            name: per_agent(getattr(base, name) if value is None else value, name, n)
            for name, value in overrides.items()
        }
        k = arrays["max_neighbors"]
        if not np.all(k == np.round(k)):
            i = int(np.flatnonzero(k != np.round(k))[0])
            raise ValueError(f"max_neighbors[{i}] must be an integer, got {k[i]}")
        if not (isinstance(time_step, (int, float)) and np.isfinite(time_step) and time_step > 0):
            raise ValueError(f"time_step must be finite and > 0, got {time_step}")
        if obstacles is not None and not isinstance(obstacles, ObstacleMap):
            raise ValueError(f"obstacles must be an ObstacleMap, got {type(obstacles).__name__}")
        self._obstacles = obstacles
        if precision not in ("double", "float"):
            raise ValueError(f"precision must be 'double' or 'float', got {precision!r}")
        self._impl = _core.Crowd(
            float(time_step), obstacles._impl if obstacles else None, precision
        )
        self._impl.add_agents(
            pos,
            vel,
            pref,
            arrays["radius"],
            arrays["time_horizon"],
            arrays["obstacle_time_horizon"],
            arrays["max_speed"],
            arrays["neighbor_dist"],
            k.astype(np.int64),
        )
        self._radius = arrays["radius"]

    # --- state --------------------------------------------------------------------------------
    def __len__(self) -> int:
        return int(self._impl.size)

    @property
    def time(self) -> float:
        """Simulated time [s] since construction."""
        return float(self._impl.time)

    @property
    def time_step(self) -> float:
        """Δt [s]."""
        return float(self._impl.time_step)

    @property
    def obstacles(self) -> ObstacleMap | None:
        return self._obstacles

    @property
    def radius(self) -> FloatArray:
        """(N,) radii [m]."""
        return self._radius.copy()

    @property
    def positions(self) -> FloatArray:
        """(N, 2) positions [m] (a copy)."""
        return np.asarray(self._impl.positions())

    @positions.setter
    def positions(self, value: Any) -> None:
        self._impl.set_positions(as_points(value, "positions", len(self)))

    @property
    def velocities(self) -> FloatArray:
        """(N, 2) velocities [m/s] (a copy)."""
        return np.asarray(self._impl.velocities())

    @velocities.setter
    def velocities(self, value: Any) -> None:
        self._impl.set_velocities(as_points(value, "velocities", len(self)))

    @property
    def preferred_velocities(self) -> FloatArray:
        """(N, 2) preferred velocities [m/s] (a copy)."""
        return np.asarray(self._impl.preferred_velocities())

    @preferred_velocities.setter
    def preferred_velocities(self, value: Any) -> None:
        self._impl.set_preferred_velocities(as_points(value, "preferred_velocities", len(self)))

    @property
    def feasible(self) -> np.ndarray:
        """(N,) bool: whether each agent's ORCA program was feasible in the last step."""
        return np.asarray(self._impl.feasible())

    def agent_params(self, index: int) -> AgentParams:
        """The parameters of agent `index`."""
        p = self._impl.agent_params(index)
        return AgentParams(**{name: getattr(p, name) for name in _PARAM_NAMES})

    # --- dynamics -----------------------------------------------------------------------------
    def steer_towards(self, goals: Any, speed: Any) -> None:
        """Sets each preferred velocity towards goals[i] at speed[i] [m/s], slowing so as not
        to overshoot the goal within one step. `speed` is a scalar or (N,)."""
        g = as_points(goals, "goals", len(self))
        s = per_agent(speed, "speed", len(self))
        if (s < 0).any():
            i = int(np.flatnonzero(s < 0)[0])
            raise ValueError(f"speed[{i}] must be >= 0, got {s[i]}")
        self.preferred_velocities = preferred_velocities_towards(
            self.positions, g, s, self.time_step
        )

    def step(self, steps: int = 1) -> None:
        """Advances the crowd by `steps` time steps (one C++ call; the GIL is released)."""
        if not isinstance(steps, (int, np.integer)) or steps < 0:
            raise ValueError(f"steps must be an integer >= 0, got {steps!r}")
        self._impl.step(int(steps))

    def simulate(
        self, steps: int, goals: Any, speed: Any, *, arrival_radius: float = 0.05
    ) -> FloatArray:
        """Walks every agent towards its goal for at most `steps` steps, re-steering each step;
        stops early once all are within `arrival_radius` [m]. Returns the positions over time,
        (T + 1, N, 2) with T ≤ steps, starting with the current positions."""
        g = as_points(goals, "goals", len(self))
        frames = [self.positions]
        for _ in range(steps):
            if np.all(np.linalg.norm(frames[-1] - g, axis=1) < arrival_radius):
                break
            self.steer_towards(g, speed)
            self.step()
            frames.append(self.positions)
        return np.stack(frames)

    def __repr__(self) -> str:
        return f"Crowd({len(self)} agents, t={self.time:.2f} s, dt={self.time_step} s)"


def preferred_velocities_towards(
    positions: FloatArray, goals: FloatArray, speed: FloatArray, time_step: float
) -> FloatArray:
    """(N, 2) velocities from positions towards goals at `speed`, capped at distance / Δt."""
    d: FloatArray = goals - positions
    dist: FloatArray = np.linalg.norm(d, axis=1)
    scale = np.zeros_like(dist)
    np.divide(np.minimum(speed, dist / time_step), dist, out=scale, where=dist > 1e-12)
    return d * scale[:, None]


def orca_velocity(
    position: Any,
    velocity: Any,
    preferred_velocity: Any,
    *,
    params: AgentParams | None = None,
    neighbor_positions: Any = None,
    neighbor_velocities: Any = None,
    neighbor_radii: Any = None,
    obstacles: ObstacleMap | None = None,
    time_step: float = 0.1,
) -> OrcaResult:
    """The velocity one agent takes among fixed neighbours (the EnKF's transition).

    position, velocity, preferred_velocity : (2,) float
    neighbor_positions, neighbor_velocities : (K, 2) float; neighbor_radii : (K,) float or scalar
    The neighbour selection of a crowd step applies (max_neighbors nearest within neighbor_dist).
    """
    npos = (
        np.zeros((0, 2))
        if neighbor_positions is None
        else as_points(neighbor_positions, "neighbor_positions")
    )
    k = len(npos)
    nvel = (
        np.zeros((k, 2))
        if neighbor_velocities is None
        else as_points(neighbor_velocities, "neighbor_velocities", k)
    )
    nrad = per_agent(
        (params or AgentParams()).radius if neighbor_radii is None else neighbor_radii,
        "neighbor_radii",
        k,
    )
    r = _core.orca_velocity(
        np.asarray(position, dtype=np.float64),
        np.asarray(velocity, dtype=np.float64),
        np.asarray(preferred_velocity, dtype=np.float64),
        (params or AgentParams()).to_core(),
        npos,
        nvel,
        nrad,
        obstacles._impl if obstacles else None,
        float(time_step),
    )
    return OrcaResult(
        velocity=np.asarray(r.velocity),
        feasible=bool(r.feasible),
        num_agent_lines=int(r.num_agent_lines),
        num_obstacle_lines=int(r.num_obstacle_lines),
    )
