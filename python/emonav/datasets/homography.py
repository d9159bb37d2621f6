"""Plane homographies between image pixels and the world ground plane.

Pixels are ``(u, v)``: u the column (to the right), v the row (down), origin at the top-left
pixel of the reference image. World points are ``(x, y)`` in metres.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from emonav._validate import FloatArray, as_float_array, as_points

#: Swaps the first two homogeneous coordinates: ``[row, col, 1] = ROW_COL @ [u, v, 1]``.
#: OpenTraj's ETH and UCY ``H.txt`` map (row, col) to world, so ``H_uv = H_rc @ ROW_COL``.
ROW_COL: FloatArray = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])


def as_homography(value: Any, name: str = "homography") -> FloatArray:
    """`value` as a finite, invertible (3, 3) float64 matrix; ValueError naming `name` if not."""
    h = as_float_array(value, name)
    if h.shape != (3, 3):
        raise ValueError(f"{name} must have shape (3, 3), got {h.shape}")
    if not np.isfinite(h).all():
        raise ValueError(f"{name} is not finite: {h.tolist()}")
    if np.linalg.cond(h) > 1e15:
        raise ValueError(f"{name} is singular: {h.tolist()}")
    return np.array(h, dtype=np.float64)


def apply_homography(h: FloatArray, points: Any, name: str = "points") -> FloatArray:
    """(N, 2) images of the (N, 2) `points` under the homography `h` (3, 3).

    A point that maps to infinity (on the horizon line of `h`) is a ValueError."""
    p = as_points(points, name)
    q = np.column_stack([p, np.ones(len(p))]) @ h.T
    w = q[:, 2]
    bad = np.abs(w) <= 1e-12 * np.abs(q[:, :2]).max(axis=1, initial=1.0)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(f"{name}[{i}] = {p[i].tolist()} maps to infinity (on the horizon)")
    return q[:, :2] / w[:, None]


def fit_homography(src: Any, dst: Any) -> FloatArray:
    """The homography mapping (N, 2) `src` to (N, 2) `dst`, N ≥ 4, by the normalised direct
    linear transform (Hartley & Zisserman, Alg. 4.2): least squares in the algebraic error,
    with both point sets first moved to their centroid and scaled to mean distance √2."""
    s = as_points(src, "src")
    d = as_points(dst, "dst", len(s))
    if len(s) < 4:
        raise ValueError(f"fit_homography needs at least 4 point pairs, got {len(s)}")
    ts, td = _normaliser(s, "src"), _normaliser(d, "dst")
    a = np.column_stack([s, np.ones(len(s))]) @ ts.T
    b = np.column_stack([d, np.ones(len(d))]) @ td.T
    zeros = np.zeros_like(a)
    rows_x = np.hstack([a, zeros, -b[:, :1] * a])
    rows_y = np.hstack([zeros, a, -b[:, 1:2] * a])
    _, sv, vt = np.linalg.svd(np.vstack([rows_x, rows_y]), full_matrices=False)
    if sv[-2] <= 1e-12 * sv[0]:
        raise ValueError("fit_homography: the points are degenerate (collinear or repeated)")
    h: FloatArray = np.linalg.inv(td) @ vt[-1].reshape(3, 3) @ ts
    return h / float(h[2, 2])


def _normaliser(p: FloatArray, name: str) -> FloatArray:
    centre = p.mean(axis=0)
    spread = float(np.mean(np.hypot(*(p - centre).T)))
    if spread == 0.0:
        raise ValueError(f"fit_homography: all {name} points coincide")
    k = np.sqrt(2.0) / spread
    return np.array([[k, 0.0, -k * centre[0]], [0.0, k, -k * centre[1]], [0.0, 0.0, 1.0]])
