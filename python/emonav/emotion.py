"""Emotion vectors and their fusion (paper §IV).

Every emotion vector E is a row (happy, angry, sad) of values in [0, 1]; arrays hold all the
pedestrians of a frame, (N, 3).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from emonav import _core
from emonav._validate import FloatArray, as_float_array, per_agent
from emonav.enkf import EnkfParams, Estimates, one_step_errors

# TEM, the label and the bounds live in emonav.tem; this module is the one place to import every
# emotion function from.
from emonav.tem import EMOTIONS, GAMMA, PAPER_MATRIX, TEM, THETA, bounds, clamp, label

__all__ = [
    "EMOTIONS",
    "GAMMA",
    "PAPER_MATRIX",
    "TEM",
    "THETA",
    "TrackEmotions",
    "bounds",
    "clamp",
    "fuse",
    "label",
    "whole_track_emotions",
]


def _unit_rows(value: Any, name: str, n: int | None, rows: NDArray[np.bool_] | None = None) -> Any:
    arr = as_float_array(value, name)
    if arr.ndim != 2 or arr.shape[1] != 3 or (n is not None and arr.shape[0] != n):
        raise ValueError(f"{name} must have shape ({'N' if n is None else n}, 3), got {arr.shape}")
    check = arr if rows is None else arr[rows]
    bad = ~(np.isfinite(check) & (check >= 0.0) & (check <= 1.0)).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0] if rows is None else np.flatnonzero(rows)[bad][0])
        raise ValueError(f"{name}[{i}] must be finite and in [0, 1], got {arr[i].tolist()}")
    return arr


def fuse(
    trajectory_emotion: Any,
    face_emotion: Any = None,
    *,
    confidence: Any,
    has_face: Any = None,
    face_weight: Any = None,
) -> NDArray[np.float64]:
    """Joint emotion of every pedestrian from gait and face (paper Eq. 3).

    E = (α·E_t + w_f·E_f) / (α + w_f), with w_f = ⌊max(E_f) + ½⌋ ∈ {0, 1}: a face counts only
    when its most probable emotion has probability ≥ 0.5. A pedestrian without a face, or with
    α + w_f = 0, keeps E = E_t. With `face_weight` c (the face's own confidence, e.g.
    `emonav.face.FaceSmoother`'s), w_f = c·⌊max(E_f) + ½⌋: the face still counts only when its
    top emotion is ≥ 0.5, by its confidence; c = 1 is Eq. 3 exactly.

    Parameters
    ----------
    trajectory_emotion : (N, 3) float in [0, 1], E_t from TEM, columns (happy, angry, sad)
    face_emotion : (N, 3) float in [0, 1], E_f from the face channel, same columns; None when no
        pedestrian has a face. Rows where `has_face` is False are not read (may be NaN).
    confidence : α ∈ [0, 1], the tracking confidence of each pedestrian: scalar or (N,)
    has_face : (N,) bool, which pedestrians have an associated face; default: all of them when
        `face_emotion` is given
    face_weight : c ∈ [0, 1], each face's confidence: scalar or (N,); default None: Eq. 3 (c = 1)

    Returns
    -------
    (N, 3) float64 in [0, 1], columns (happy, angry, sad).

    Raises ValueError naming the argument for a wrong shape, a value outside [0, 1] or NaN.
    """
    e_t = _unit_rows(trajectory_emotion, "trajectory_emotion", None)
    n = len(e_t)
    alpha = per_agent(confidence, "confidence", n)
    bad = (alpha < 0.0) | (alpha > 1.0)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(f"confidence[{i}] must be in [0, 1], got {alpha[i]}")
    if face_emotion is None:
        if has_face is not None and np.asarray(has_face).any():
            raise ValueError("has_face marks faces but face_emotion is None")
        return np.asarray(e_t, np.float64).copy()
    if has_face is None:
        mask = np.ones(n, dtype=bool)
    else:
        raw = np.asarray(has_face)
        if raw.shape != (n,) or raw.dtype != np.bool_:
            raise ValueError(f"has_face must be a ({n},) bool array, got {raw.dtype} {raw.shape}")
        mask = raw
    e_f = _unit_rows(face_emotion, "face_emotion", n, mask)
    c = np.ones(n) if face_weight is None else per_agent(face_weight, "face_weight", n)
    bad = (c < 0.0) | (c > 1.0)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(f"face_weight[{i}] must be in [0, 1], got {c[i]}")
    # Eq. (3) with w_f = c·⌊max(E_f) + 1/2⌋ (the face counts when its top emotion is ≥ 0.5):
    # emotion.hpp
    return np.asarray(_core.fuse_emotions(e_t, alpha, e_f, mask, c), np.float64)


@dataclass(frozen=True)
class TrackEmotions:
    """Each pedestrian's trajectory emotion from their whole recorded track (the replay
    benchmark's evaluation labels; `emonav estimate`)."""

    estimates: Estimates  #: final estimate of every pedestrian seen at least twice, by id
    emotion: FloatArray  #: (N, 3) E_t = TEM(P), (happy, angry, sad)
    labels: np.ndarray  #: (N,) labels of E_t
    enkf_errors: FloatArray  #: the same run's one-step-ahead position errors [m]
    cv_errors: FloatArray  #: constant velocity's on the same predictions [m]

    def by_id(self) -> dict[int, str]:
        """{pedestrian id: label}."""
        return {int(i): str(lab) for i, lab in zip(self.estimates.id, self.labels, strict=True)}


def whole_track_emotions(
    times: FloatArray,
    ids: np.ndarray,
    xy: FloatArray,
    params: EnkfParams | None = None,
    tem: TEM | None = None,
) -> TrackEmotions:
    """EnKF-EM over every frame of columnar tracks (times (R,) [s], ids (R,), xy (R, 2) [m],
    sorted by time; enkf.one_step_errors), then `tem` (default: the paper's) on each
    pedestrian's final P, and its label."""
    est, enkf_err, cv_err = one_step_errors(times, ids, xy, params)
    order = np.argsort(est.id, kind="stable")
    est = Estimates(**{k: v[order] for k, v in est.__dict__.items()})
    emotion = (tem or TEM())(est.P) if len(est) else np.zeros((0, 3))
    return TrackEmotions(est, emotion, label(emotion), enkf_err, cv_err)
