"""Argument checks shared by the Python API: each error names the argument and the problem."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def as_float_array(value: Any, name: str) -> FloatArray:
    """`value` as a float64 array, or ValueError naming `name` when it is not numeric."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numeric, got {type(value).__name__}: {exc}") from None
    return arr


def as_points(value: Any, name: str, n: int | None = None) -> FloatArray:
    """(N, 2) float64 array of finite values; `n` fixes N."""
    arr = as_float_array(value, name)
    if arr.ndim != 2 or arr.shape[1] != 2 or (n is not None and arr.shape[0] != n):
        want = f"({'N' if n is None else n}, 2)"
        raise ValueError(f"{name} must have shape {want}, got {arr.shape}")
    bad = ~np.isfinite(arr).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(f"{name}[{i}] is not finite: {arr[i].tolist()}")
    return np.ascontiguousarray(arr)


def per_agent(value: Any, name: str, n: int) -> FloatArray:
    """A scalar broadcast to (n,), or an (n,) array; finite."""
    arr = as_float_array(value, name)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ValueError(f"{name} must be a scalar or have shape ({n},), got {arr.shape}")
    bad = ~np.isfinite(arr)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(f"{name}[{i}] is not finite: {arr[i]}")
    return arr
