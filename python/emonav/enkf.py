"""EnKF-EM motion-parameter estimation (C++ `enkf.hpp`), on whole frames.

One ensemble Kalman filter per tracked pedestrian infers P = (τ, r, s) — planning horizon [s],
effective radius [m], preferred speed [m/s] — from the positions a tracker reports; every
pedestrian of a frame is updated in one C++ call. The model, the EM re-estimation of the process
noise, the bounds, the convergence rule and the confidence α are documented in the C++ header.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from emonav import _core
from emonav._validate import FloatArray, as_float_array, as_ids, as_points
from emonav.obstacles import ObstacleMap

EnkfParams = _core.EnkfParams
"""Estimator parameters: the C++ struct (enkf.hpp), its fields made from its parameter table
(``EnkfParams.fields()``; docs/parameters.md). ``EnkfParams(members=32)``,
``p.replace(seed=1)``; a bad value raises ValueError naming the field."""


@dataclass(frozen=True)
class Estimates:
    """Per-pedestrian estimates, one row per pedestrian (sorted by id for live tracks).

    id : (N,) int; tau, radius, speed : (N,) mean P [s, m, m/s]; covariance : (N, 3, 3) ensemble
    covariance of (τ, r, s); alpha : (N,) tracking confidence in [0, 1]; position, velocity,
    pref_velocity, predicted_position : (N, 2) [m, m/s] (predicted: one more frame ahead);
    updates : (N,) int; converged : (N,) bool; last_time : (N,) time of the last observation [s].
    """

    id: np.ndarray
    tau: FloatArray
    radius: FloatArray
    speed: FloatArray
    covariance: FloatArray
    alpha: FloatArray
    position: FloatArray
    velocity: FloatArray
    pref_velocity: FloatArray
    predicted_position: FloatArray
    updates: np.ndarray
    converged: np.ndarray
    last_time: FloatArray

    def __len__(self) -> int:
        return len(self.id)

    @property
    def P(self) -> FloatArray:
        """(N, 3) motion parameters (τ, r, s)."""
        return np.stack([self.tau, self.radius, self.speed], axis=1)

    @property
    def spread(self) -> FloatArray:
        """(N, 3) standard deviations of (τ, r, s)."""
        return np.sqrt(np.clip(np.diagonal(self.covariance, axis1=1, axis2=2), 0, None))

    @classmethod
    def _from_core(cls, d: dict[str, Any]) -> Estimates:
        return cls(**{f.name: np.asarray(d[f.name]) for f in fields(cls)})

    @classmethod
    def concatenate(cls, parts: list[Estimates]) -> Estimates:
        """Rows of several Estimates, in order."""
        return cls(
            **{f.name: np.concatenate([getattr(p, f.name) for p in parts]) for f in fields(cls)}
        )


class EnkfEstimator:
    """EnKF-EM over a scene: call update() once per frame, in time order.

    Tracks appear with an id's second observation and end when the id is absent from a frame
    (its last estimate moves to finished()). Bad frames raise ValueError naming the id and value,
    and change nothing.
    """

    def __init__(
        self, params: EnkfParams | None = None, *, obstacles: ObstacleMap | None = None
    ) -> None:
        self.params = params if params is not None else EnkfParams()
        self._impl = _core.EnkfEstimator(self.params, obstacles._impl if obstacles else None)

    def update(self, time: float, ids: Any, positions: Any) -> None:
        """One frame: ids (N,) int64 and positions (N, 2) [m] of everyone seen at `time` [s].

        A track whose state would become non-finite is dropped (see dropped()); a bad frame
        raises ValueError and changes nothing."""
        id_arr = as_ids(ids, "ids", unique=False)  # the core names a duplicate and its time
        pos = as_float_array(positions, "positions")
        if pos.shape != (len(id_arr), 2):
            raise ValueError(f"positions must have shape ({len(id_arr)}, 2), got {pos.shape}")
        self._impl.update(float(time), id_arr, np.ascontiguousarray(pos))

    def dropped(self) -> list[int]:
        """The ids the last update() dropped because their state became non-finite."""
        return list(self._impl.dropped())

    def clear_finished(self) -> None:
        """Forgets the finished tracks (a long-running loop that never reads finished())."""
        self._impl.clear_finished()

    def estimates(self) -> Estimates:
        """The pedestrians being tracked."""
        return Estimates._from_core(self._impl.estimates())

    def finished(self) -> Estimates:
        """Last estimates of the tracks that ended, in the order they ended."""
        return Estimates._from_core(self._impl.finished())

    def finish_all(self) -> None:
        """Ends every track now."""
        self._impl.finish_all()

    def members(self, track_id: int) -> FloatArray:
        """(M, 8) ensemble [px, py, vx, vy, vpx, vpy, τ, r] of a live track."""
        return np.asarray(self._impl.members(int(track_id)))

    @property
    def bounds(self) -> dict[str, tuple[float, float]]:
        """The bounds in use (after the margin): {"tau", "radius", "speed"} → (low, high)."""
        b = self._impl.bounds()
        return {"tau": (b[0], b[1]), "radius": (b[2], b[3]), "speed": (b[4], b[5])}


def one_step_errors(
    times: FloatArray, ids: np.ndarray, xy: FloatArray, params: EnkfParams | None = None
) -> tuple[Estimates, FloatArray, FloatArray]:
    """Runs the estimator over columnar tracks (times (R,), ids (R,), xy (R, 2), sorted by time)
    and returns (final estimates of every pedestrian, EnKF one-step errors [m], constant-velocity
    one-step errors [m]): at each frame, for every pedestrian seen in the previous two frames, the
    distance from each method's prediction of its next position to where it was observed."""
    xy = as_points(xy, "xy")
    est = EnkfEstimator(params)
    enkf_err: list[float] = []
    cv_err: list[float] = []
    prev: dict[int, FloatArray] = {}
    prev2: dict[int, FloatArray] = {}
    predicted: dict[int, FloatArray] = {}
    frame_times, starts = np.unique(times, return_index=True)
    bounds = [*starts[1:], len(times)]
    for t, a, b in zip(frame_times, starts, bounds, strict=True):
        fid = ids[a:b].astype(np.int64)
        fxy = xy[a:b]
        for i, z in zip(fid, fxy, strict=True):
            k = int(i)
            if k in predicted and k in prev and k in prev2:
                enkf_err.append(float(np.linalg.norm(predicted[k] - z)))
                cv_err.append(float(np.linalg.norm(2 * prev[k] - prev2[k] - z)))
        est.update(float(t), fid, fxy)
        prev2 = {k: prev[k] for k in (int(i) for i in fid) if k in prev}
        prev = {int(i): z for i, z in zip(fid, fxy, strict=True)}
        live = est.estimates()
        predicted = {int(i): p for i, p in zip(live.id, live.predicted_position, strict=True)}
    est.finish_all()
    return est.finished(), np.array(enkf_err), np.array(cv_err)
