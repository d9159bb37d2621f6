"""UCY ``annotation.vsp`` splines (Lerner, Chrysanthou, Lischinski, "Crowds by Example", 2007).

The file: a first line with the number of splines, then per spline a line ``N - Num of control
points`` and N lines ``x y frame gaze`` (a ``-`` token starts a comment to the end of the line).
``x, y`` are pixels with (0, 0) at the centre of the 720×576 image and y up, frames are video
frames at 25 fps from 0, ``gaze`` is the viewing direction [deg, 0 = up]. Spline k (from 0) is
pedestrian k + 1, as in ``obsmat.txt``.

Found in zara01: control points come at irregular frames (every 25–60 frames). Sampled by linear
interpolation on the frames that are multiples of 10 (the 0.4 s grid, as OpenTraj's loader does)
and mapped through ``H.txt`` as ``H · [288 − y, x + 360, 1]``, the splines give exactly the 5024
(pedestrian, frame) rows of ``obsmat.txt`` and its positions to within 5 µm (its printed
precision) — once obsmat's frame numbers are read as one more than the spline's: obsmat counts
frames from 1 (1, 11, 21, …), the splines from 0. Comparing equal frame numbers instead gives
differences of 4.4 cm on average and up to 10.6 cm.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from emonav._validate import FloatArray
from emonav.datasets._text import parse_number, read_lines, where
from emonav.datasets._tracks import IntArray
from emonav.datasets.homography import ROW_COL, apply_homography, as_homography
from emonav.datasets.opentraj import folder_extras, read_homography
from emonav.datasets.scene import Scene


@dataclass(frozen=True, eq=False)
class Spline:
    """One pedestrian's control points, as written in the file."""

    line: int  #: line of the spline's ``N - Num of control points`` header
    x: FloatArray  #: (M,) pixels right of the image centre
    y: FloatArray  #: (M,) pixels above the image centre
    frame: IntArray  #: (M,) video frames, increasing
    gaze: FloatArray  #: (M,) viewing direction [deg], 0 = up the image


def _numbers(path: Path) -> list[tuple[int, list[float]]]:
    """(line number, numbers before any comment) per line that has numbers."""
    out = []
    for number, text in enumerate(read_lines(path), start=1):
        values: list[float] = []
        for token in text.split():
            try:
                values.append(float(token))
            except ValueError:
                if token.startswith("-"):
                    break  # a comment: "- Num of control points", "- (2D point, m_id)"
                raise ValueError(f"{where(path, number)}: not a number: {token!r}") from None
            parse_number(token, path, number)  # rejects nan and inf with the line
        if values:
            out.append((number, values))
    return out


def _count(path: Path, line: int, values: list[float], what: str) -> int:
    if len(values) != 1 or not values[0].is_integer() or values[0] < 0:
        raise ValueError(f"{where(path, line)}: expected the number of {what}, got {values}")
    return int(values[0])


def read_vsp(path: str | Path) -> list[Spline]:
    """The splines of an ``annotation.vsp``. Errors name the file and line: a wrong count of
    numbers, frames that do not increase within a spline, fewer or more splines than the first
    line announces."""
    p = Path(path)
    lines = _numbers(p)
    if not lines:
        raise ValueError(f"{p}: empty (expected the number of splines on the first line)")
    expected = _count(p, *lines[0], "splines")
    splines: list[Spline] = []
    k = 1
    while len(splines) < expected:
        if k >= len(lines):
            raise ValueError(f"{p}: ends after {len(splines)} of the {expected} splines announced")
        header, values = lines[k]
        m = _count(p, header, values, "control points")
        points = lines[k + 1 : k + 1 + m]
        if len(points) < m:
            raise ValueError(f"{where(p, header)}: {m} control points announced, file ends first")
        for number, cp in points:
            if len(cp) != 4:
                raise ValueError(
                    f"{where(p, number)}: expected 4 numbers (x y frame gaze), got {len(cp)}"
                )
            if not cp[2].is_integer():
                raise ValueError(f"{where(p, number)}: frame must be a whole number, got {cp[2]}")
        table = np.array([cp for _, cp in points]).reshape(m, 4)
        back = np.flatnonzero(np.diff(table[:, 2]) <= 0)
        if back.size:
            number = points[int(back[0]) + 1][0]
            raise ValueError(
                f"{where(p, number)}: frame {table[back[0] + 1, 2]:g} does not come after frame "
                f"{table[back[0], 2]:g} (frames must increase within a spline)"
            )
        splines.append(
            Spline(header, table[:, 0], table[:, 1], table[:, 2].astype(np.int64), table[:, 3])
        )
        k += 1 + m
    if k < len(lines):
        raise ValueError(
            f"{where(p, lines[k][0])}: more data after the {expected} splines the first line "
            "announces"
        )
    return splines


def load_vsp(
    path: str | Path,
    *,
    homography: Any = None,
    fps: float = 25.0,
    time_step: float = 0.4,
    image_size: tuple[int, int] = (720, 576),
    name: str | None = None,
) -> Scene:
    """A scene from an ``annotation.vsp`` (or a folder holding one), resampled on a grid.

    Each spline is interpolated linearly at the frames that are multiples of ``time_step · fps``
    (10 by default) between its first and last control point, so a spline shorter than one step
    may give no row. Time is ``(frame − first sampled frame) / fps``. Pixels go to the world
    through `homography`, (3, 3) mapping (u, v) pixels (origin top left) to world metres; by
    default the folder's ``H.txt``, read as OpenTraj's (row, col) form: ``H · [h/2 − y,
    x + w/2, 1]`` with ``image_size = (w, h)``. The files beside it (``map.xml``, …) are read as
    by :func:`~emonav.datasets.load_opentraj`.
    """
    p = Path(path)
    vsp = p / "annotation.vsp" if p.is_dir() else p
    folder = vsp.parent
    if not vsp.is_file():
        raise FileNotFoundError(f"{vsp}: no such file")
    if not (np.isfinite(fps) and fps > 0 and np.isfinite(time_step) and time_step > 0):
        raise ValueError(f"fps and time_step must be finite and > 0, got {fps}, {time_step}")
    if homography is None:
        if not (folder / "H.txt").is_file():
            raise FileNotFoundError(
                f"{folder / 'H.txt'}: no homography beside {vsp.name}; pass homography="
            )
        h_uv = read_homography(folder / "H.txt") @ ROW_COL
    else:
        h_uv = as_homography(homography)
    step = time_step * fps
    frames, ids, pixels = [], [], []
    for k, s in enumerate(read_vsp(vsp)):
        grid = step * np.arange(np.ceil(s.frame[0] / step), np.floor(s.frame[-1] / step) + 1)
        u = np.interp(grid, s.frame, s.x) + image_size[0] / 2
        v = image_size[1] / 2 - np.interp(grid, s.frame, s.y)
        frames.append(grid)
        ids.append(np.full(len(grid), k + 1, dtype=np.int64))
        pixels.append(np.column_stack([u, v]))
    frame = np.concatenate(frames)
    if frame.size == 0:
        raise ValueError(f"{vsp}: no spline reaches a frame of the {time_step:g} s grid")
    ped_id = np.concatenate(ids)
    world = apply_homography(h_uv, np.concatenate(pixels), "spline pixels")
    extras = folder_extras(folder, ped_id)
    extras["homography"] = h_uv
    return Scene(
        name=name or folder.name,
        source=vsp,
        t=(frame - frame.min()) / fps,
        ped_id=ped_id,
        x=world[:, 0],
        y=world[:, 1],
        time_step=time_step,
        **extras,
    )
