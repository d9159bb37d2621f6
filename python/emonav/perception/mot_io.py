"""MOTChallenge box files: ground truth (``gt/gt.txt``) and a tracker's output (``tracks.txt``).

Lines are comma-separated, frames 1-based, boxes in image pixels (left, top, width, height):

- tracker output (what ``emonav track --out`` writes, 10 columns):
  ``frame,id,bb_left,bb_top,bb_w,bb_h,conf,x_world,y_world,z`` — world in metres on the ground
  plane, ``-1,-1`` when the tracks were made without a homography, z = -1. Files of 7 columns
  (no world) are read too.
- ground truth, MOT15 style (10 columns): ``frame,id,bb_left,bb_top,bb_w,bb_h,flag,x,y,z`` —
  flag 0 marks a box not to evaluate (PETS09-S2L1: far pedestrians at the top of the image).
- ground truth, MOT16/17/20 style (9 columns): ``frame,id,bb_left,bb_top,bb_w,bb_h,flag,class,
  visibility`` — a box is evaluated only if its flag is 1 and its class is 1 (pedestrian).

A box that is not evaluated is *ignored*: it is no miss, and a tracker box matched to it is no
false positive (see :mod:`emonav.perception.evaluate`).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from emonav.datasets._text import numbered_rows, parse_number, read_lines, where
from emonav.datasets._tracks import integer_column
from emonav.io import atomic_path

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

#: The MOT16+ class of the boxes that are evaluated (the other classes are ignored).
PEDESTRIAN_CLASS = 1


def _column(values: Any, name: str, n: int, dtype: Any) -> Any:
    a = np.array(values, dtype=dtype)
    if a.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), got {a.shape}")
    return a


def _table(values: Any, name: str, n: int, width: int) -> FloatArray:
    a = np.array(values, dtype=float)
    a = a.reshape(0, width) if n == 0 and a.size == 0 else a
    if a.shape != (n, width):
        raise ValueError(f"{name} must have shape ({n}, {width}), got {a.shape}")
    return a


@dataclass(frozen=True, eq=False)
class MotBoxes:
    """The boxes of one MOTChallenge file, sorted by frame, then id (arrays read-only).

    Build from arrays with :meth:`from_arrays` (which fills the optional columns), or read a
    file with :func:`read_gt` / :func:`read_tracks`.

    Attributes
    ----------
    frame : (N,) int64
        Frame number, 1-based.
    ids : (N,) int64
        Track (or ground-truth pedestrian) id; at most once per frame.
    boxes : (N, 4) float64, pixels
        ``[left, top, width, height]`` in the image (x right, y down, origin top-left).
    conf : (N,) float64
        Column 7: the tracker's confidence; for ground truth its flag (1 evaluate, 0 ignore).
    world : (N, 2) float64, metres, ground plane
        ``(x, y)`` of columns 8–9; NaN where the file has ``-1, -1`` or no such columns.
    ignore : (N,) bool
        Ground-truth boxes that are not evaluated (flag 0, or a MOT16+ class other than 1).
    line : (N,) int64
        The line of each row in `path` (0 for boxes built in memory).
    classes, visibility : (N,) int64 / float64, or None
        The MOT16+ ground truth's class and visibility columns (None for other files).
    path : Path or None
        The file read (None for boxes built in memory).
    """

    frame: IntArray
    ids: IntArray
    boxes: FloatArray
    conf: FloatArray
    world: FloatArray
    ignore: BoolArray
    line: IntArray = field(repr=False)
    classes: IntArray | None = None
    visibility: FloatArray | None = None
    path: Path | None = None

    @classmethod
    def from_arrays(
        cls,
        frame: Any,
        ids: Any,
        boxes: Any,
        *,
        conf: Any = None,
        world: Any = None,
        ignore: Any = None,
        line: Any = None,
        classes: Any = None,
        visibility: Any = None,
        path: Path | None = None,
    ) -> MotBoxes:
        """Boxes from (N,) frames, (N,) ids and (N, 4) boxes; `conf` defaults to 1, `world` to
        NaN (none), `ignore` to False, `line` to 0."""
        n = len(np.asarray(frame).reshape(-1))
        return cls(
            frame=frame,
            ids=ids,
            boxes=boxes,
            conf=np.ones(n) if conf is None else conf,
            world=np.full((n, 2), np.nan) if world is None else world,
            ignore=np.zeros(n, dtype=bool) if ignore is None else ignore,
            line=np.zeros(n, dtype=np.int64) if line is None else line,
            classes=classes,
            visibility=visibility,
            path=path,
        )

    def __post_init__(self) -> None:
        frame = np.asarray(self.frame)
        if frame.ndim != 1:
            raise ValueError(f"frame must have shape (N,), got {frame.shape}")
        n = frame.shape[0]
        cols: dict[str, Any] = {
            "frame": _column(frame, "frame", n, np.int64),
            "ids": _column(self.ids, "ids", n, np.int64),
            "boxes": _table(self.boxes, "boxes", n, 4),
            "conf": _column(self.conf, "conf", n, float),
            "world": _table(self.world, "world", n, 2),
            "ignore": _column(self.ignore, "ignore", n, bool),
            "line": _column(self.line, "line", n, np.int64),
        }
        if (self.classes is None) != (self.visibility is None):
            raise ValueError("classes and visibility are given together or not at all")
        if self.classes is not None:
            cols["classes"] = _column(self.classes, "classes", n, np.int64)
            cols["visibility"] = _column(self.visibility, "visibility", n, float)
        boxes = cols["boxes"]
        bad = ~np.isfinite(boxes).all(axis=1) | (boxes[:, 2] < 0) | (boxes[:, 3] < 0)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise ValueError(
                f"{self._where(cols['line'][i], i)}: box must be finite with width, height ≥ 0, "
                f"got {boxes[i].tolist()}"
            )
        order = np.lexsort((cols["ids"], cols["frame"]))
        dup = (np.diff(cols["frame"][order]) == 0) & (np.diff(cols["ids"][order]) == 0)
        if dup.any():
            a, b = sorted(int(k) for k in order[int(np.flatnonzero(dup)[0]) :][:2])
            raise ValueError(
                f"{self._where(cols['line'][b], b)}: id {cols['ids'][a]} appears twice in frame "
                f"{cols['frame'][a]} (also {self._where(cols['line'][a], a, short=True)})"
            )
        for name, value in cols.items():
            value = value[order]
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    def _where(self, line: int, row: int, *, short: bool = False) -> str:
        if self.path is not None and line > 0:
            return f"line {line}" if short else where(self.path, line)
        return f"row {row}"

    def __len__(self) -> int:
        return len(self.frame)

    def bottom_centres(self) -> FloatArray:
        """(N, 2) float64, pixels: the middle of each box's lower edge (where the feet are)."""
        b = self.boxes
        return np.column_stack([b[:, 0] + b[:, 2] / 2, b[:, 1] + b[:, 3]])

    def select(self, mask: Any) -> MotBoxes:
        """The rows where the (N,) boolean `mask` holds (or the rows of an index array)."""

        return MotBoxes(
            frame=self.frame[mask],
            ids=self.ids[mask],
            boxes=self.boxes[mask],
            conf=self.conf[mask],
            world=self.world[mask],
            ignore=self.ignore[mask],
            line=self.line[mask],
            classes=None if self.classes is None else self.classes[mask],
            visibility=None if self.visibility is None else self.visibility[mask],
            path=self.path,
        )

    def in_frames(self, first: int, last: int) -> MotBoxes:
        """The rows of frames `first` to `last` (both included)."""
        return self.select((self.frame >= first) & (self.frame <= last))

    def frame_slices(self) -> dict[int, slice]:
        """Frame number → the slice of its rows (rows are sorted by frame)."""
        if len(self) == 0:
            return {}
        frames, starts = np.unique(self.frame, return_index=True)
        ends = np.append(starts[1:], len(self))
        return {int(f): slice(int(s), int(e)) for f, s, e in zip(frames, starts, ends, strict=True)}


class TrackerOutput(Protocol):
    """What is read from a tracker's in-memory output (e.g.
    :class:`emonav.perception.pipeline.Tracks`): (R,) frame (1-based), (R,) ped_id, (R, 4) boxes
    [left, top, width, height] px, (R,) score, (R, 2) position [m] (NaN where none)."""

    @property
    def frame(self) -> Any: ...
    @property
    def ped_id(self) -> Any: ...
    @property
    def boxes(self) -> Any: ...
    @property
    def score(self) -> Any: ...
    @property
    def position(self) -> Any: ...


def as_boxes(tracks: MotBoxes | TrackerOutput | str | Path) -> MotBoxes:
    """Tracks as :class:`MotBoxes`: read from a file, or taken from a tracker's output."""
    if isinstance(tracks, MotBoxes):
        return tracks
    if isinstance(tracks, (str, Path)):
        return read_tracks(tracks)
    return MotBoxes.from_arrays(
        tracks.frame, tracks.ped_id, tracks.boxes, conf=tracks.score, world=tracks.position
    )


def _read(
    path: Path, allowed: tuple[int, ...], what: str, *, empty_ok: bool
) -> tuple[FloatArray, IntArray]:
    """(R, C) values and (R,) line numbers; C is fixed by the first line, one of `allowed`."""
    first = next(((n, t) for n, t in enumerate(read_lines(path), start=1) if t.strip()), None)
    if first is None:
        if not empty_ok:
            raise ValueError(f"{path}: empty (no {what} lines)")
        return np.zeros((0, allowed[0])), np.zeros(0, dtype=np.int64)
    ncols = len(first[1].split(","))
    if ncols not in allowed:
        raise ValueError(
            f"{where(path, first[0])}: {ncols} comma-separated fields; a MOTChallenge {what} "
            f"line has {' or '.join(str(a) for a in allowed)}"
        )
    values: list[list[float]] = []
    lines: list[int] = []
    for number, fields in numbered_rows(path, ncols, sep=",", what="comma-separated fields"):
        values.append([parse_number(f, path, number) for f in fields])
        lines.append(number)
    return np.array(values, dtype=float).reshape(-1, ncols), np.array(lines, dtype=np.int64)


def _world(table: FloatArray) -> FloatArray:
    xy = table[:, 7:9].copy()
    xy[(xy == -1).all(axis=1)] = np.nan
    return xy


def read_gt(path: str | Path) -> MotBoxes:
    """Ground truth: a ``gt.txt`` (or a sequence folder holding ``gt/gt.txt``).

    10 columns (MOT15, with world columns) or 9 (MOT16+, with class and visibility); a bad
    line is a ValueError naming the file and the line.
    """
    p = Path(path)
    p = p / "gt" / "gt.txt" if p.is_dir() else p
    if not p.is_file():
        raise FileNotFoundError(f"{p}: no such ground-truth file")
    table, lines = _read(p, (10, 9), "ground-truth", empty_ok=False)
    flag = table[:, 6]
    bad = (flag != 0) & (flag != 1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(
            f"{where(p, int(lines[i]))}: flag (column 7) must be 0 or 1, got {flag[i]:g}"
        )
    frame = integer_column(p, table[:, 0], lines, "frame")
    ids = integer_column(p, table[:, 1], lines, "id")
    if table.shape[1] == 9:
        classes = integer_column(p, table[:, 7], lines, "class")
        return MotBoxes.from_arrays(
            frame,
            ids,
            table[:, 2:6],
            conf=flag,
            ignore=(flag == 0) | (classes != PEDESTRIAN_CLASS),
            classes=classes,
            visibility=table[:, 8],
            path=p,
            line=lines,
        )
    return MotBoxes.from_arrays(
        frame,
        ids,
        table[:, 2:6],
        conf=flag,
        world=_world(table),
        ignore=flag == 0,
        path=p,
        line=lines,
    )


def read_tracks(path: str | Path) -> MotBoxes:
    """A tracker's output: 10 columns (world in columns 8–9, ``-1, -1`` for none) or 7; an
    empty file is a tracker that reported nobody (no rows)."""
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"{p}: no such tracks file")
    table, lines = _read(p, (10, 7), "tracks", empty_ok=True)
    return MotBoxes.from_arrays(
        integer_column(p, table[:, 0], lines, "frame"),
        integer_column(p, table[:, 1], lines, "id"),
        table[:, 2:6],
        conf=table[:, 6],
        world=_world(table) if table.shape[1] == 10 else None,
        path=p,
        line=lines,
    )


def _number(v: float) -> str:
    return f"{v:.10g}"


def _format_row(boxes: MotBoxes, i: int, *, gt: bool) -> str:
    """One line of `boxes` (row `i`), without the newline."""
    head = [str(boxes.frame[i]), str(boxes.ids[i]), *(_number(v) for v in boxes.boxes[i])]
    if gt and boxes.classes is not None and boxes.visibility is not None:
        flag = "0" if boxes.ignore[i] else "1"
        tail = [flag, str(boxes.classes[i]), _number(boxes.visibility[i])]
    else:
        conf = ("0" if boxes.ignore[i] else "1") if gt else _number(boxes.conf[i])
        x, y = boxes.world[i]
        world = ["-1", "-1"] if np.isnan(x) or np.isnan(y) else [_number(x), _number(y)]
        tail = [conf, *world, "0" if gt and world[0] != "-1" else "-1"]
    return ",".join(head + tail)


def _write(path: str | Path, boxes: MotBoxes, *, gt: bool) -> Path:
    with atomic_path(path) as tmp, tmp.open("w", encoding="utf-8") as out:
        for line in _lines(boxes, gt=gt):
            out.write(line)
    return Path(path)


def _lines(boxes: MotBoxes, *, gt: bool) -> Iterator[str]:
    for i in range(len(boxes)):
        yield _format_row(boxes, i, gt=gt) + "\n"


def write_tracks(path: str | Path, tracks: MotBoxes | TrackerOutput) -> Path:
    """Writes `tracks` as a tracker's output (10 columns, world ``-1, -1`` where NaN, z -1),
    atomically: a failure leaves no file (and an older `path` as it was). Returns the path."""
    return _write(path, as_boxes(tracks), gt=False)


def write_gt(path: str | Path, boxes: MotBoxes) -> Path:
    """Writes `boxes` as ground truth, atomically: MOT16+ style (9 columns) when they have
    classes, else MOT15 style (10 columns, flag 0 for ignored rows). Returns the path."""
    return _write(path, boxes, gt=True)
