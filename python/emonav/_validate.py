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


IntArray = NDArray[np.int64]

_INT64_MIN, _INT64_MAX = -(2**63), 2**63 - 1
_FLOAT_EXACT = 2.0**53  # floats beyond ±2**53 no longer hold every whole number


def as_ids(value: Any, name: str = "ids", n: int | None = None, *, unique: bool = True) -> IntArray:
    """(N,) int64 ids, exactly: integer input passes unchanged (2**63 − 1 included); whole floats
    are accepted only within ±2**53, where a float still names one integer; bools, fractions,
    NaN and anything beyond int64 are refused naming the entry. `unique` refuses duplicates."""
    if isinstance(value, np.ndarray):
        arr = value
    else:
        items = list(value) if isinstance(value, list | tuple) else value
        try:
            arr = np.asarray(items)
        except (TypeError, ValueError, OverflowError) as exc:
            raise ValueError(
                f"{name} must be whole numbers, got {type(value).__name__}: {exc}"
            ) from None
    if arr.size == 0:
        arr = arr.reshape(0).astype(np.int64)
    want = f"({'N' if n is None else n},)"
    if arr.ndim != 1 or (n is not None and arr.shape[0] != n):
        raise ValueError(f"{name} must have shape {want}, got {arr.shape}")
    if arr.dtype == object:  # Python ints beyond int64, or mixed types
        out = np.empty(len(arr), dtype=np.int64)
        for i, v in enumerate(arr.tolist()):
            if isinstance(v, bool) or not isinstance(v, int | np.integer | float | np.floating):
                raise ValueError(f"{name}[{i}] must be a whole number, got {v!r}")
            out[i] = _one_id(float(v) if isinstance(v, float | np.floating) else int(v), name, i)
        arr = out
    elif arr.dtype.kind == "b":
        raise ValueError(f"{name} must be whole numbers, got booleans")
    elif arr.dtype.kind == "u":
        big = arr > _INT64_MAX
        if big.any():
            i = int(np.flatnonzero(big)[0])
            raise ValueError(f"{name}[{i}] = {int(arr[i])} does not fit in int64")
        arr = arr.astype(np.int64)
    elif arr.dtype.kind == "i":
        arr = arr.astype(np.int64)
    elif arr.dtype.kind == "f":
        exact = np.isfinite(arr) & (arr == np.round(arr)) & (np.abs(arr) <= _FLOAT_EXACT)
        if not exact.all():
            i = int(np.flatnonzero(~exact)[0])
            _one_id(float(arr[i]), name, i)  # raises with the reason
        arr = arr.astype(np.int64)
    else:
        raise ValueError(f"{name} must be whole numbers, got dtype {arr.dtype}")
    if unique and len(arr) > 1:
        uniq, counts = np.unique(arr, return_counts=True)
        if (counts > 1).any():
            raise ValueError(f"{name} has a duplicate: {int(uniq[counts > 1][0])}")
    return np.ascontiguousarray(arr, dtype=np.int64)


def _one_id(v: float | int, name: str, i: int) -> int:
    """One id as a Python int, or ValueError saying why not."""
    if isinstance(v, float | np.floating):
        if not np.isfinite(v) or v != round(v):
            raise ValueError(f"{name}[{i}] must be a whole number, got {v}")
        if abs(v) > _FLOAT_EXACT:
            raise ValueError(
                f"{name}[{i}] = {v:g} is a float beyond ±2**53, which cannot name one integer "
                "id: pass ids as integers"
            )
        v = int(v)
    if not _INT64_MIN <= int(v) <= _INT64_MAX:
        raise ValueError(f"{name}[{i}] = {int(v)} does not fit in int64")
    return int(v)
