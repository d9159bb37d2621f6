"""Checks on annotation rows read from a file (frame, pedestrian id, x, y, line number)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from emonav.datasets._text import where

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


@dataclass(frozen=True)
class Rows:
    """Annotation rows in file order: (R,) each; `line` is the 1-based line number in `path`."""

    path: Path
    frame: IntArray
    ped_id: IntArray
    x: FloatArray
    y: FloatArray
    line: IntArray


def integer_column(path: Path, values: FloatArray, lines: IntArray, what: str) -> IntArray:
    """`values` as int64; a value with a fractional part, or beyond ±2**53 (where a number read
    as a float no longer names one integer), is an error naming its line."""
    bad = values != np.round(values)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(
            f"{where(path, int(lines[i]))}: {what} must be a whole number, got {values[i]}"
        )
    huge = np.abs(values) > MAX_EXACT_INTEGER
    if huge.any():
        i = int(np.flatnonzero(huge)[0])
        raise ValueError(
            f"{where(path, int(lines[i]))}: {what} {values[i]:g} is beyond ±2**53, "
            "where it no longer names one integer"
        )
    return values.astype(np.int64)


#: The largest whole number a float64 still names exactly.
MAX_EXACT_INTEGER = 2.0**53
#: The largest coordinate a scene may hold [m] (the C++ core's limits::kMaxCoordinate).
MAX_COORDINATE = 1e6


def check_coordinates(path: Path, x: FloatArray, y: FloatArray, lines: IntArray) -> None:
    """Every |x|, |y| within MAX_COORDINATE metres, or ValueError naming the first bad line."""
    bad = (np.abs(x) > MAX_COORDINATE) | (np.abs(y) > MAX_COORDINATE)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(
            f"{where(path, int(lines[i]))}: position ({x[i]:g}, {y[i]:g}) is outside "
            f"±{MAX_COORDINATE:g} m"
        )


def make_rows(
    path: Path, frame: FloatArray, ped_id: FloatArray, x: FloatArray, y: FloatArray, line: IntArray
) -> Rows:
    """Rows with integer frames and ids, checked by :func:`check_tracks`."""
    if len(line) == 0:
        raise ValueError(f"{path}: no annotation rows")
    check_coordinates(path, np.asarray(x), np.asarray(y), line)
    rows = Rows(
        path,
        integer_column(path, frame, line, "frame"),
        integer_column(path, ped_id, line, "pedestrian id"),
        np.ascontiguousarray(x, dtype=np.float64),
        np.ascontiguousarray(y, dtype=np.float64),
        line,
    )
    check_tracks(rows)
    return rows


def check_tracks(rows: Rows) -> None:
    """No pedestrian twice in one frame; each pedestrian's frames increase in file order."""
    n = len(rows.line)
    by_frame = np.lexsort((rows.frame, rows.ped_id))
    dup = (np.diff(rows.ped_id[by_frame]) == 0) & (np.diff(rows.frame[by_frame]) == 0)
    if dup.any():
        k = int(np.flatnonzero(dup)[0])
        a, b = sorted((int(by_frame[k]), int(by_frame[k + 1])))
        raise ValueError(
            f"{rows.path} lines {rows.line[a]} and {rows.line[b]}: pedestrian "
            f"{rows.ped_id[a]} appears twice in frame {rows.frame[a]}"
        )
    in_file = np.lexsort((np.arange(n), rows.ped_id))  # each track in file order
    back = (np.diff(rows.ped_id[in_file]) == 0) & (np.diff(rows.frame[in_file]) < 0)
    if back.any():
        k = int(np.flatnonzero(back)[0])
        a, b = int(in_file[k]), int(in_file[k + 1])
        raise ValueError(
            f"{where(rows.path, int(rows.line[b]))}: pedestrian {rows.ped_id[b]} is at frame "
            f"{rows.frame[b]} after frame {rows.frame[a]} on line {rows.line[a]} "
            "(each track's frames must increase)"
        )


def modal_frame_step(rows: Rows) -> int | None:
    """The most common frame difference between consecutive rows of one track (ties: the
    smallest); None when no pedestrian has two rows."""
    order = np.lexsort((rows.frame, rows.ped_id))
    same = np.diff(rows.ped_id[order]) == 0
    steps = np.diff(rows.frame[order])[same]
    if steps.size == 0:
        return None
    values, counts = np.unique(steps, return_counts=True)
    return int(values[int(np.argmax(counts))])
