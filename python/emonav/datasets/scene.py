"""A recorded crowd: every pedestrian's annotated ground-plane positions, plus the scene's map."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from emonav._validate import FloatArray, as_float_array, as_points
from emonav.datasets._tracks import IntArray
from emonav.datasets.homography import apply_homography, as_homography
from emonav.obstacles import ObstacleMap


def _frozen(a: np.ndarray) -> Any:
    a = np.array(a)  # a private copy, so that nobody else can write to it
    a.setflags(write=False)
    return a


def _sorted_rows(t: Any, ped_id: Any, x: Any, y: Any) -> tuple[FloatArray, IntArray, FloatArray]:
    """(N,) t, (N,) ids, (N, 2) positions, checked and sorted by time, then id."""
    t = as_float_array(t, "t")
    if t.ndim != 1 or t.size == 0:
        raise ValueError(f"t must have shape (N,) with N ≥ 1, got {t.shape}")
    if not np.isfinite(t).all():
        raise ValueError(f"t[{int(np.flatnonzero(~np.isfinite(t))[0])}] is not finite")
    x, y, ids = as_float_array(x, "x"), as_float_array(y, "y"), as_float_array(ped_id, "ped_id")
    if not x.shape == y.shape == ids.shape == t.shape:
        raise ValueError(
            f"t, ped_id, x, y must have one shape (N,), got {t.shape}, {ids.shape}, {x.shape}, "
            f"{y.shape}"
        )
    xy = as_points(np.column_stack([x, y]), "(x, y)")
    whole = np.isfinite(ids) & (ids == np.round(ids))
    if not whole.all():
        i = int(np.flatnonzero(~whole)[0])
        raise ValueError(f"ped_id[{i}] must be a whole number, got {ids[i]}")
    order = np.lexsort((ids, t))
    t, ids_int, xy = t[order], ids[order].astype(np.int64), xy[order]
    dup = (np.diff(t) == 0) & (np.diff(ids_int) == 0)
    if dup.any():
        i = int(np.flatnonzero(dup)[0])
        raise ValueError(f"pedestrian {ids_int[i]} appears twice at t = {t[i]} s")
    return t, ids_int, xy


@dataclass(frozen=True, eq=False)
class SceneObstacles:
    """Static obstacles of a scene, in metres in the world frame.

    Attributes
    ----------
    segments : (K, 2, 2) float64
        Line segments ``[[x0, y0], [x1, y1]]`` (walls, seen from both sides), length > 0.
    circles : (C, 3) float64
        Discs ``[x, y, radius]`` (pillars, trees), radius > 0.
    """

    segments: FloatArray = field(default_factory=lambda: np.zeros((0, 2, 2)))
    circles: FloatArray = field(default_factory=lambda: np.zeros((0, 3)))

    def __post_init__(self) -> None:
        segs = as_float_array(self.segments, "segments")
        segs = segs.reshape(0, 2, 2) if segs.size == 0 else segs
        if segs.ndim != 3 or segs.shape[1:] != (2, 2):
            raise ValueError(f"segments must have shape (K, 2, 2), got {segs.shape}")
        circ = as_float_array(self.circles, "circles")
        circ = circ.reshape(0, 3) if circ.size == 0 else circ
        if circ.ndim != 2 or circ.shape[1] != 3:
            raise ValueError(f"circles must have shape (C, 3), got {circ.shape}")
        for name, arr in (("segments", segs), ("circles", circ)):
            bad = ~np.isfinite(arr).all(axis=tuple(range(1, arr.ndim)))
            if bad.any():
                i = int(np.flatnonzero(bad)[0])
                raise ValueError(f"{name}[{i}] is not finite: {arr[i].tolist()}")
        short = np.hypot(*(segs[:, 1] - segs[:, 0]).T) == 0.0
        if short.any():
            i = int(np.flatnonzero(short)[0])
            raise ValueError(f"segments[{i}] has zero length: {segs[i].tolist()}")
        if (circ[:, 2] <= 0).any():
            i = int(np.flatnonzero(circ[:, 2] <= 0)[0])
            raise ValueError(f"circles[{i}] radius must be > 0, got {circ[i, 2]}")
        object.__setattr__(self, "segments", _frozen(segs))
        object.__setattr__(self, "circles", _frozen(circ))

    @property
    def is_empty(self) -> bool:
        """No segments and no circles."""
        return len(self.segments) == 0 and len(self.circles) == 0

    def circle_polygons(self, *, vertices: int = 16) -> list[FloatArray]:
        """Each circle as a regular polygon of `vertices` corners, counter-clockwise, whose edges
        touch the circle from outside (circumscribed), so the polygon covers the whole disc and
        exceeds it by at most ``r (1/cos(π/vertices) − 1)`` (1.9 % of r for 16 vertices)."""
        if isinstance(vertices, bool) or not isinstance(vertices, int) or vertices < 3:
            raise ValueError(f"vertices must be an integer ≥ 3, got {vertices!r}")
        angle = 2.0 * np.pi * np.arange(vertices) / vertices
        unit = np.column_stack([np.cos(angle), np.sin(angle)]) / np.cos(np.pi / vertices)
        return [c[:2] + c[2] * unit for c in self.circles]

    def to_obstacle_map(self, *, circle_vertices: int = 16) -> ObstacleMap:
        """An :class:`emonav.ObstacleMap` of the segments and of each circle as a polygon."""
        return ObstacleMap(
            segments=self.segments, polygons=self.circle_polygons(vertices=circle_vertices)
        )


@dataclass(frozen=True, eq=False, kw_only=True)
class Scene:
    """A recorded crowd: one row per pedestrian per annotated instant, in columns.

    Rows are sorted by time, then pedestrian id, on construction. Arrays are read-only.

    Attributes
    ----------
    name : str
        Short name (``"eth"``, or the file's or folder's name).
    source : Path
        The file or folder the scene was read from.
    t : (N,) float64, seconds
        Time of each row since the scene's first annotated frame.
    ped_id : (N,) int64
        Pedestrian id of each row, as numbered in the source.
    x, y : (N,) float64, metres, world frame
        Ground-plane position of each row.
    time_step : float, seconds
        The annotation interval (each loader says how it is found).
    obstacles : SceneObstacles
        The static map (may be empty).
    destinations : (D, 2) float64, metres
        The annotators' assumed goals (may be empty).
    groups : tuple of (G_k,) int64
        Ids of pedestrians who walk together, one array per group; every id is in ``ped_id``.
    reference_image : Path or None
        The image of the scene that `homography` refers to.
    homography : (3, 3) float64 or None
        Maps image pixels ``(u, v, 1)`` (u column, v row, origin at the top-left pixel of
        `reference_image`) to world ``(x, y, 1)`` up to scale.
    """

    name: str
    source: Path
    t: FloatArray
    ped_id: IntArray
    x: FloatArray
    y: FloatArray
    time_step: float
    obstacles: SceneObstacles = field(default_factory=SceneObstacles)
    destinations: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    groups: tuple[IntArray, ...] = ()
    reference_image: Path | None = None
    homography: FloatArray | None = None

    def __post_init__(self) -> None:
        t, ids, xy = _sorted_rows(self.t, self.ped_id, self.x, self.y)
        if not (np.isfinite(self.time_step) and self.time_step > 0):
            raise ValueError(f"time_step must be finite and > 0, got {self.time_step}")
        dest = np.zeros((0, 2)) if len(self.destinations) == 0 else self.destinations
        known = set(np.unique(ids).tolist())
        groups = tuple(np.asarray(g, dtype=np.int64).reshape(-1) for g in self.groups)
        for k, g in enumerate(groups):
            missing = [int(i) for i in g if int(i) not in known]
            if missing:
                raise ValueError(f"groups[{k}] names pedestrians not in the scene: {missing}")
        h = None if self.homography is None else as_homography(self.homography)
        for name, value in (("t", t), ("ped_id", ids), ("x", xy[:, 0]), ("y", xy[:, 1])):
            object.__setattr__(self, name, _frozen(value))
        object.__setattr__(self, "time_step", float(self.time_step))
        object.__setattr__(self, "destinations", _frozen(as_points(dest, "destinations")))
        object.__setattr__(self, "groups", tuple(_frozen(g) for g in groups))
        object.__setattr__(self, "homography", None if h is None else _frozen(h))
        object.__setattr__(self, "source", Path(self.source))

    # --- who and when ---------------------------------------------------------------------

    def ids(self) -> IntArray:
        """(P,) the pedestrian ids, ascending."""
        return np.unique(self.ped_id)

    @property
    def num_pedestrians(self) -> int:
        """Distinct pedestrians."""
        return len(self.ids())

    @property
    def num_rows(self) -> int:
        """Annotated (pedestrian, instant) rows, N."""
        return len(self.t)

    def times(self) -> FloatArray:
        """(F,) the distinct annotated instants [s], ascending."""
        return np.unique(self.t)

    @property
    def span(self) -> tuple[float, float]:
        """(first, last) annotated instant [s]."""
        return float(self.t[0]), float(self.t[-1])

    @property
    def duration(self) -> float:
        """Last minus first annotated instant [s]."""
        return float(self.t[-1] - self.t[0])

    @property
    def max_at_once(self) -> int:
        """The most pedestrians annotated at one instant."""
        return int(np.unique(self.t, return_counts=True)[1].max())

    @property
    def positions(self) -> FloatArray:
        """(N, 2) ``[x, y]`` of every row [m]."""
        return np.column_stack([self.x, self.y])

    def track(self, ped_id: int) -> tuple[FloatArray, FloatArray]:
        """One pedestrian's (T,) times [s] and (T, 2) positions [m], in time order."""
        rows = self.ped_id == ped_id
        if not rows.any():
            lo, hi = int(self.ped_id.min()), int(self.ped_id.max())
            raise ValueError(f"pedestrian {ped_id!r} is not in scene {self.name!r} (ids {lo}–{hi})")
        return self.t[rows].copy(), np.column_stack([self.x[rows], self.y[rows]])

    def frame(self, t: float, *, tol: float = 1e-6) -> tuple[IntArray, FloatArray]:
        """The (n,) ids and (n, 2) positions [m] annotated at time `t` [s] (within `tol` s);
        empty when nobody is annotated then (between annotations, or outside the span)."""
        lo = int(np.searchsorted(self.t, t - tol, side="left"))
        hi = int(np.searchsorted(self.t, t + tol, side="right"))
        return self.ped_id[lo:hi].copy(), np.column_stack([self.x[lo:hi], self.y[lo:hi]])

    # --- maps -----------------------------------------------------------------------------

    def until(self, t_end: float) -> Scene:
        """The rows up to `t_end` [s], everything else kept (groups keep the ids still present);
        ValueError when none is left."""
        keep = self.t <= t_end + 1e-9
        if not keep.any():
            raise ValueError(f"{self.name}: no rows before t = {t_end:.3f} s")
        present = set(np.unique(self.ped_id[keep]).tolist())
        groups = tuple(g[np.isin(g, list(present))] for g in self.groups)
        return replace(
            self,
            t=self.t[keep],
            ped_id=self.ped_id[keep],
            x=self.x[keep],
            y=self.y[keep],
            groups=tuple(g for g in groups if len(g)),
        )

    def obstacle_map(self, *, circle_vertices: int = 16) -> ObstacleMap:
        """The static obstacles as an :class:`emonav.ObstacleMap` (circles as polygons, see
        :meth:`SceneObstacles.circle_polygons`)."""
        return self.obstacles.to_obstacle_map(circle_vertices=circle_vertices)

    def world_to_pixel(self, points: Any) -> FloatArray:
        """(N, 2) pixels ``(u, v)`` in `reference_image` of the (N, 2) world points [m]."""
        world_to_image = np.linalg.inv(self._homography()).astype(np.float64)
        return apply_homography(world_to_image, points)

    def pixel_to_world(self, pixels: Any) -> FloatArray:
        """(N, 2) world points [m] of the (N, 2) pixels ``(u, v)`` of `reference_image`."""
        return apply_homography(self._homography(), pixels, "pixels")

    def _homography(self) -> FloatArray:
        if self.homography is None:
            raise ValueError(f"scene {self.name!r} has no homography (none in {self.source})")
        return self.homography

    def __repr__(self) -> str:
        lo, hi = self.span
        return (
            f"Scene({self.name!r}: {self.num_pedestrians} pedestrians, {self.num_rows} rows, "
            f"t {lo:g}–{hi:g} s every {self.time_step:g} s, {len(self.obstacles.segments)} "
            f"segments, {len(self.obstacles.circles)} circles, source {str(self.source)!r})"
        )
