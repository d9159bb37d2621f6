"""GLMP-style path prediction (C++ `prediction.hpp`), on whole frames.

Every pedestrian is rolled forward together with ORCA, each with its own motion parameters
(τ, r) and preferred velocity, which a heading field learnt online from the tracks seen so far
(`Predictor.observe`) steers; each predicted position comes with a 1-σ spread. The model, the
pattern learning and the spread are documented in the C++ header.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from emonav import _core
from emonav._validate import FloatArray, as_float_array, as_ids, as_points, per_agent
from emonav.obstacles import ObstacleMap

PredictionParams = _core.PredictionParams
"""Predictor parameters: the C++ struct (prediction.hpp), its fields made from its parameter
table (``PredictionParams.fields()``; docs/parameters.md). ``PredictionParams(horizon=8.0)``,
``p.replace(use_patterns=False)``; a bad value raises ValueError naming the field."""


@dataclass(frozen=True)
class Prediction:
    """Predicted positions of N agents at t₀ + k·dt, k = 1 … steps.

    ids : (N,) int, in the order of the input; positions : (N, steps, 2) float64, metres, world
    frame; sigma : (N, steps) 1-σ spread per axis [m]; dt : step [s].
    """

    ids: np.ndarray
    positions: FloatArray
    sigma: FloatArray
    dt: float
    start: FloatArray | None = None
    """(N, 2) positions at t₀ [m] (what samples() turns the forecasts about)."""

    @property
    def steps(self) -> int:
        """Predicted positions per agent."""
        return int(self.positions.shape[1])

    @property
    def times(self) -> FloatArray:
        """(steps,) times after t₀ [s]."""
        return np.asarray(self.dt * np.arange(1, self.steps + 1), dtype=np.float64)

    def samples(
        self, k: int, *, heading_sigma: float, speed_sigma: float, seed: int = 0
    ) -> FloatArray:
        """K forecasts per agent, (k, N, steps, 2) [m]: sample 0 is the forecast itself; sample j
        turns each agent's displacement from its start by a heading θ_j ~ N(0, heading_sigma²)
        [rad] and scales it by exp(ε_j), ε_j ~ N(0, speed_sigma²) (one draw per agent and
        sample, held over the horizon: a walker who takes another way, or walks faster)."""
        if self.start is None:
            raise ValueError("samples() needs the start positions (a Prediction from predict())")
        if k < 1:
            raise ValueError(f"k must be >= 1, got {k}")
        for name, v in (("heading_sigma", heading_sigma), ("speed_sigma", speed_sigma)):
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be finite and >= 0, got {v}")
        n = len(self.ids)
        rng = np.random.default_rng(seed)
        theta = rng.normal(0.0, heading_sigma, (k, n))
        scale = np.exp(rng.normal(0.0, speed_sigma, (k, n)))
        theta[0], scale[0] = 0.0, 1.0
        d = self.positions - self.start[:, None, :]  # (N, steps, 2)
        c, s = np.cos(theta) * scale, np.sin(theta) * scale  # (k, N)
        x = c[:, :, None] * d[None, :, :, 0] - s[:, :, None] * d[None, :, :, 1]
        y = s[:, :, None] * d[None, :, :, 0] + c[:, :, None] * d[None, :, :, 1]
        return np.asarray(np.stack([x, y], axis=-1) + self.start[None, :, None, :])


#: The forecast components the online adaptation blends (forecast_adapter.hpp), in order.
COMPONENTS = ("rollout", "free_rollout", "velocity", "last_step", "stationary")


class Predictor:
    """The predictor of one scene: observe() every frame as it comes (past only, in time
    order), predict() whenever needed. Bad input raises ValueError naming the argument."""

    def __init__(
        self, params: PredictionParams | None = None, *, obstacles: ObstacleMap | None = None
    ) -> None:
        self.params = params if params is not None else PredictionParams()
        self._impl = _core.Predictor(self.params, obstacles._impl if obstacles else None)

    def observe(self, time: float, ids: Any, positions: Any) -> None:
        """One frame: ids (N,) int and positions (N, 2) [m] of everyone seen at `time` [s]."""
        id_arr = _ids(ids)
        pos = as_float_array(positions, "positions")
        if pos.shape != (len(id_arr), 2):
            raise ValueError(f"positions must have shape ({len(id_arr)}, 2), got {pos.shape}")
        self._impl.observe(float(time), id_arr, np.ascontiguousarray(pos))

    def predict(
        self,
        ids: Any,
        positions: Any,
        velocities: Any,
        *,
        pref_velocities: Any = None,
        tau: Any = 2.0,
        radius: Any = 0.3,
        position_sigma: Any = 0.0,
        horizon: float | None = None,
        dt: float | None = None,
    ) -> Prediction:
        """Rolls every agent forward together.

        ids : (N,) int, unique; positions (N, 2) [m], velocities (N, 2) [m/s]; pref_velocities
        (N, 2) [m/s] (default: the velocities); tau [s], radius [m], position_sigma [m]: scalars
        or (N,); horizon, dt [s] default to the params'."""
        id_arr = _ids(ids)
        n = len(id_arr)
        pos = as_points(positions, "positions", n)
        vel = as_points(velocities, "velocities", n)
        pref = vel if pref_velocities is None else as_points(pref_velocities, "pref_velocities", n)
        out = self._impl.predict(
            id_arr,
            pos,
            vel,
            pref,
            per_agent(tau, "tau", n),
            per_agent(radius, "radius", n),
            per_agent(position_sigma, "position_sigma", n),
            float(self.params.horizon if horizon is None else horizon),
            float(self.params.dt if dt is None else dt),
        )
        return Prediction(
            ids=np.asarray(out["ids"]),
            positions=np.asarray(out["positions"]).reshape(n, -1, 2),
            sigma=np.asarray(out["sigma"]).reshape(n, -1),
            dt=float(out["dt"]),
            start=pos.copy(),
        )

    def reset(self) -> None:
        """Forgets the learnt patterns and the online adaptation."""
        self._impl.reset()

    def blend_weights(self, lead: float) -> FloatArray:
        """(5,) the online blend's weights at lead time `lead` [s], in the order of COMPONENTS
        (sum 1; the roll-out alone until enough of the scene's past has been scored)."""
        return np.asarray(self._impl.blend_weights(float(lead)))

    def spread_scale(self, lead: float) -> float:
        """The online calibration's factor on σ at lead time `lead` [s] (1 before any data)."""
        return float(self._impl.spread_scale(float(lead)))

    def scored_samples(self, lead: float) -> float:
        """Effective number of past positions scored at lead time `lead` [s] (decayed)."""
        return float(self._impl.scored_samples(float(lead)))

    @property
    def pattern_samples(self) -> int:
        """Heading samples learnt so far."""
        return int(self._impl.pattern_samples())

    def exit_regions(self) -> tuple[FloatArray, np.ndarray]:
        """The learnt exit regions: (K, 2) centres [m] and (K,) exit counts."""
        centres, counts = self._impl.exit_regions()
        return np.asarray(centres).reshape(-1, 2), np.asarray(counts)

    def pattern_heading(self, positions: Any, headings: Any) -> FloatArray:
        """(N, 2) learnt unit headings at the (N, 2) positions for agents heading along the
        (N, 2) headings; NaN rows where no direction bin qualifies."""
        pos = as_points(positions, "positions")
        return np.asarray(
            self._impl.pattern_heading(pos, as_points(headings, "headings", len(pos)))
        )


def _ids(ids: Any) -> np.ndarray:
    return as_ids(ids, "ids", unique=False)  # the core names a duplicate
