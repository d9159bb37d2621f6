"""Static obstacles: line segments and counter-clockwise polygons (C++ `obstacles.hpp`)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from emonav import _core
from emonav._validate import FloatArray, as_float_array, as_points


class ObstacleMap:
    """An immutable set of static obstacles with a spatial index.

    Parameters
    ----------
    segments : (K, 2, 2) float, metres, world frame
        Line segments ``[[x0, y0], [x1, y1]]``, each seen from both sides. Zero length is an error.
    polygons : sequence of (V, 2) float, metres
        Simple polygons with V ≥ 3 vertices listed counter-clockwise (seen from outside).
    """

    def __init__(self, *, segments: Any = None, polygons: Sequence[Any] | None = None) -> None:
        segs = np.zeros((0, 2, 2)) if segments is None else as_float_array(segments, "segments")
        if segs.size == 0:
            segs = segs.reshape(0, 2, 2)
        if segs.ndim != 3 or segs.shape[1:] != (2, 2):
            raise ValueError(f"segments must have shape (K, 2, 2), got {segs.shape}")
        polys = [as_points(p, f"polygons[{i}]") for i, p in enumerate(polygons or [])]
        self._impl = _core.ObstacleMap(np.ascontiguousarray(segs), polys)
        self._segments = segs.copy()
        self._polygons = [p.copy() for p in polys]

    @property
    def segments(self) -> FloatArray:
        """(K, 2, 2) the segments as given."""
        return self._segments.copy()

    @property
    def polygons(self) -> list[FloatArray]:
        """The polygons as given, each (V, 2)."""
        return [p.copy() for p in self._polygons]

    @property
    def num_edges(self) -> int:
        """Directed edges: two per segment, one per polygon vertex."""
        return int(self._impl.num_edges)

    def distance(self, points: Any) -> FloatArray:
        """(N,) distance [m] from each of the (N, 2) points to the nearest obstacle edge."""
        return np.asarray(self._impl.distance(as_points(points, "points")))

    def intersects(self, starts: Any, ends: Any) -> np.ndarray:
        """(N,) bool: whether each segment starts[i] → ends[i] touches an obstacle edge."""
        s = as_points(starts, "starts")
        return np.asarray(self._impl.intersects(s, as_points(ends, "ends", len(s))))

    def __repr__(self) -> str:
        return f"ObstacleMap({len(self._segments)} segments, {len(self._polygons)} polygons)"
