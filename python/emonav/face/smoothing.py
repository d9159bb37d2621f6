"""A person's face emotion smoothed over time, per track.

The robot sees the same face over many frames; one frame's top class should not flip the label.
:class:`FaceSmoother` keeps, for each track, an exponentially weighted mean of its E_f with a
half-life in seconds (frames arrive irregularly, so the weights follow time, not frame counts)
and a confidence that grows with the evidence seen recently and decays while the face is not
seen (docs/model/face.md, "Smoothing over time").

For track i with decayed evidence W_i and mean Ē_i, an update at time t, Δt after the last:

    d = 2^(−Δt / h)                       every remembered track's evidence decays
    W_i ← d·W_i + 1,  Ē_i ← (d·W_i·Ē_i + E_f) / (d·W_i + 1)      for a face seen at t
    W_i ← d·W_i                           for one not seen
    c_i = W_i / (W_i + 1)                 confidence in [0, 1): ½ for one fresh frame

A track whose face was last seen more than ``forget_after`` seconds ago is dropped. With
h = 0 smoothing is off: the faces of an update are returned unchanged, with confidence 1.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from numbers import Integral
from typing import Any

import numpy as np

from emonav._validate import FloatArray, IntArray, as_float_array

HALF_LIFE = 1.0
"""Default half-life [s]: a sustained change of expression takes over the mean after about one
half-life, while a single contrary frame at the camera's 10 fps weighs 1/15 of it (the
rationale: docs/model/face.md, "Smoothing over time"). A design choice, not a fitted figure."""

FORGET_AFTER = 5.0
"""Default time [s] after which a track whose face is not seen again is dropped (5 half-lives:
its evidence has fallen to 1/32)."""

MIN_CONFIDENCE = 0.5
"""Default confidence from which a smoothed face is passed to the Navigator: c ≥ ½ ⇔ W ≥ 1, at
least one fresh frame's worth of decayed evidence."""


@dataclass(frozen=True)
class SmoothedFaces:
    """Every remembered track after an update at time ``t`` [s], sorted by id.

    id : (K,) int64 track ids; e_f : (K, 3) float64 smoothed E_f = (happy, angry, sad) in [0, 1];
    confidence : (K,) float64 in [0, 1]; seen : (K,) bool, the face was observed at ``t``;
    evidence : (K,) float64, the decayed count of observations W ≥ 0.
    """

    t: float
    id: IntArray
    e_f: FloatArray
    confidence: FloatArray
    seen: np.ndarray
    evidence: FloatArray

    def __len__(self) -> int:
        return len(self.id)


class _Track:
    __slots__ = ("evidence", "last_seen", "mean")

    def __init__(self, mean: list[float], t: float) -> None:
        self.mean = mean
        self.evidence = 1.0
        self.last_seen = t


def _finite(value: Any, name: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {v}")
    return v


def _face(key: Any, value: Any) -> tuple[int, list[float]]:
    """(track id, E_f as 3 floats) checked, or ValueError naming faces[key]."""
    if isinstance(key, bool) or not isinstance(key, Integral):
        raise ValueError(f"faces keys must be track ids (int), got {key!r}")
    e = as_float_array(value, f"faces[{key}]")
    if e.shape != (3,) or not (np.isfinite(e).all() and (e >= 0.0).all() and (e <= 1.0).all()):
        raise ValueError(
            f"faces[{key}] must be (happy, angry, sad), finite and in [0, 1], got {e.tolist()}"
        )
    return int(key), [float(x) for x in e]


class FaceSmoother:
    """Per-track exponential smoothing of the face channel's E_f over time.

    Parameters (keyword-only)
    -------------------------
    half_life : h [s], ≥ 0; the weight of an observation halves every h seconds; 0: off (the
        faces of each update pass through unchanged, confidence 1, nothing remembered)
    forget_after : [s], > 0; a track whose face was last seen longer ago than this is dropped
    min_confidence : [0, 1]; :meth:`faces` gives the tracks whose confidence is at least this

    ``update(t, faces)`` once per frame (t [s] increasing, faces {track id: E_f}) →
    :class:`SmoothedFaces`; ``faces(ids)`` → {track id: smoothed E_f} for ``Navigator.step``.
    O(tracks) per update (and the snapshot's sort by id).

    >>> s = FaceSmoother(half_life=1.0)
    >>> _ = s.update(0.0, {7: (0.8, 0.1, 0.1)})
    >>> _ = s.update(1.0, {7: (0.2, 0.1, 0.7)})    # one contrary frame, a half-life later
    >>> [round(x, 4) for x in s.faces()[7]]        # (0.5·E₁ + E₂) / 1.5
    [0.4, 0.1, 0.5]
    """

    def __init__(
        self,
        *,
        half_life: float = HALF_LIFE,
        forget_after: float = FORGET_AFTER,
        min_confidence: float = MIN_CONFIDENCE,
    ) -> None:
        h = _finite(half_life, "half_life")
        if h < 0:
            raise ValueError(f"half_life must be ≥ 0 s (0: off), got {h}")
        forget = _finite(forget_after, "forget_after")
        if forget <= 0:
            raise ValueError(f"forget_after must be > 0 s, got {forget}")
        c = _finite(min_confidence, "min_confidence")
        if not 0.0 <= c <= 1.0:
            raise ValueError(f"min_confidence must be in [0, 1], got {c}")
        self.half_life = h
        self.forget_after = forget
        self.min_confidence = c
        self._tracks: dict[int, _Track] = {}
        self._t: float | None = None
        self._last = self._snapshot(math.nan, set())

    @property
    def enabled(self) -> bool:
        """False when half_life is 0 (smoothing off)."""
        return self.half_life > 0

    @property
    def last(self) -> SmoothedFaces:
        """The last update's result (empty before the first)."""
        return self._last

    def reset(self) -> None:
        """Forget every track and the last time (a new run starts afresh)."""
        self._tracks.clear()
        self._t = None
        self._last = self._snapshot(math.nan, set())

    def update(self, t: float, faces: Mapping[int, Any] | None) -> SmoothedFaces:
        """Folds the faces seen at time `t` [s] into every track's mean and confidence.

        t : finite, later than the previous update's; faces : {track id (int): E_f =
        (happy, angry, sad), each finite in [0, 1]}, None or {} when no face was seen.
        ValueError naming the argument otherwise (nothing is changed then).
        """
        t = _finite(t, "t")
        if self._t is not None and not t > self._t:
            raise ValueError(f"t must be later than the previous update's {self._t}, got {t}")
        seen = dict(_face(k, v) for k, v in (faces or {}).items())
        if not self.enabled:
            self._tracks = {k: _Track(e, t) for k, e in seen.items()}
        else:
            self._fold(t, 0.0 if self._t is None else t - self._t, seen)
        self._t = t
        self._last = self._snapshot(t, set(seen))
        return self._last

    def _fold(self, t: float, dt: float, seen: dict[int, list[float]]) -> None:
        decay = 2.0 ** (-dt / self.half_life)  # underflows to 0.0, never NaN
        for key in [k for k, tr in self._tracks.items() if t - tr.last_seen > self.forget_after]:
            del self._tracks[key]  # seen again now, it starts afresh below
        for key, track in self._tracks.items():
            track.evidence *= decay
            e = seen.get(key)
            if e is not None:
                w = track.evidence  # the decayed evidence; the new frame weighs 1
                # a convex combination; clipped so that rounding never leaves [0, 1]
                track.mean = [
                    min(1.0, max(0.0, (w * m + x) / (w + 1.0)))
                    for m, x in zip(track.mean, e, strict=True)
                ]
                track.evidence = w + 1.0
                track.last_seen = t
        for key, e in seen.items():
            if key not in self._tracks:
                self._tracks[key] = _Track(list(e), t)

    def _snapshot(self, t: float, seen: set[int]) -> SmoothedFaces:
        keys = sorted(self._tracks)
        tracks = [self._tracks[k] for k in keys]
        w = np.array([tr.evidence for tr in tracks], dtype=np.float64)
        conf = np.ones(len(w)) if not self.enabled else w / (w + 1.0)
        return SmoothedFaces(
            t=t,
            id=np.array(keys, dtype=np.int64),
            e_f=np.array([tr.mean for tr in tracks], dtype=np.float64).reshape(-1, 3),
            confidence=conf,
            seen=np.array([k in seen for k in keys], dtype=bool),
            evidence=w,
        )

    def faces(self, ids: Iterable[int] | None = None) -> dict[int, tuple[float, float, float]]:
        """{track id: smoothed E_f} of the last update for the tracks whose confidence is at
        least ``min_confidence`` (and, given `ids`, among them): the ``faces`` of
        ``Navigator.step``. With smoothing off, exactly the last update's faces."""
        keep = None if ids is None else {int(i) for i in ids}
        last = self._last
        out: dict[int, tuple[float, float, float]] = {}
        for k, e, c in zip(last.id.tolist(), last.e_f.tolist(), last.confidence, strict=True):
            if c >= self.min_confidence and (keep is None or k in keep):
                out[k] = (e[0], e[1], e[2])
        return out

    def __len__(self) -> int:
        return len(self._tracks)


__all__ = ["FORGET_AFTER", "HALF_LIFE", "MIN_CONFIDENCE", "FaceSmoother", "SmoothedFaces"]
