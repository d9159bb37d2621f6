"""OpenTraj's ETH and UCY scene folders: ``obsmat.txt`` and the files beside it.

A folder (``ETH/seq_eth``, ``ETH/seq_hotel``, ``UCY/zara01``) holds

- ``obsmat.txt``: ``frame ped_id pos_x pos_z pos_y v_x v_z v_y`` per line, metres and m/s on the
  world ground plane (``pos_z``, ``v_z`` are 0 and are not read, nor are the velocities);
- ``H.txt``: the 3×3 homography image → world. As published for ETH and UCY it maps pixel
  **(row, col)**, not (u, v): ``H · [row, col, 1]``. :class:`~emonav.datasets.Scene` stores
  ``H @ ROW_COL``, which maps (u, v);
- ``map.xml``: static obstacles in world metres (``<Line x1 y1 x2 y2 thickness>`` and
  ``<Circle x y radius>``; ``thickness`` is not read);
- ``destinations.txt`` (one ``x y`` per line), ``groups.txt`` (ids that walk together, one group
  per line), ``info.txt`` (notes) and ``reference.png``.

Checked in the published files: no NaN, no pedestrian twice in a frame, no gap inside a track
(every track steps by exactly one annotation), every seq_eth and seq_hotel position maps
through ``inv(H)`` to a whole pixel (u, v) to within 3e-5 px — the annotations were clicked
pixels, and the (row, col) reading of ``H.txt`` is the right one. Ids are not contiguous
(seq_eth skips 7 of 1–367, seq_hotel 30 of 1–420); seq_hotel pedestrian 314 has a single row.

Quirks, as found (the loaders accept them):

- seq_eth ``groups.txt`` has four whitespace-only lines (skipped), one group with an id written
  twice (line 37 ``241 242 238 238``: kept once) and ids in two groups (238, 241, 242, 320–323:
  groups overlap, each line stays one group).
- seq_hotel ``destinations.txt`` starts with ``(0, -271090)`` and ``(0, 152397)``: goals "far
  along −y / +y" rather than places. They are returned as written.
- zara01 ``obsmat.txt`` is ordered by pedestrian, not by frame (the others are by frame), and
  its frames count from 1 where ``annotation.vsp``'s count from 0 (see :mod:`.ucy`).
- zara01 ``map.xml``: its last three segments outline the car parked at the bottom left of the
  image and line up with the trajectories. Its first four lie at y ∈ [−10, 2] m, outside the
  image and at least 3.3 m from every annotated position: they are displaced by −15.6 m in y,
  one image width (720 px × 0.02166 m/px). Moved by +15.6 m in y they trace the shop front
  (from the image's left edge) and the car by the shop door; that match is by eye on the
  image, not fitted. The file is returned as written: add ``(0, 15.6)`` to
  ``obstacles.segments[:4]`` to use them.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import TypedDict
from xml.parsers import expat

import numpy as np

from emonav._validate import FloatArray
from emonav.datasets._text import (
    parse_integer,
    parse_number,
    read_lines,
    read_table,
    where,
)
from emonav.datasets._tracks import IntArray, Rows, make_rows, modal_frame_step
from emonav.datasets.homography import ROW_COL, as_homography
from emonav.datasets.scene import Scene, SceneObstacles

#: The annotation interval when ``info.txt`` does not state one: 0.4 s (2.5 Hz), as stated by
#: ETH's ``info.txt`` files and OpenTraj's UCY notes.
ANNOTATION_INTERVAL = 0.4

_MAP_CONTAINERS = {"Trial", "obstacles", "obstacle", "TrialObstacle", "Lines", "Circles", "Points"}


def read_obsmat(path: str | Path) -> Rows:
    """The rows of an ``obsmat.txt``: frame, id, ``pos_x`` and ``pos_y`` (columns 1, 2, 3, 5).

    Every line must hold 8 finite numbers, frames and ids whole; no pedestrian twice in a frame;
    each pedestrian's frames increasing down the file. Errors name the file and line."""
    p = Path(path)
    table, lines = read_table(p, 8)
    return make_rows(p, table[:, 0], table[:, 1], table[:, 2], table[:, 4], lines)


def read_homography(path: str | Path) -> FloatArray:
    """The 3×3 matrix of an ``H.txt`` (three lines of three numbers), exactly as written."""
    p = Path(path)
    table, _ = read_table(p, 3)
    if len(table) != 3:
        raise ValueError(f"{p}: expected 3 lines of 3 numbers, got {len(table)} lines")
    return as_homography(table, str(p))


def read_destinations(path: str | Path) -> FloatArray:
    """(D, 2) the ``x y`` lines of a ``destinations.txt`` [m]."""
    return read_table(Path(path), 2)[0]


def read_groups(path: str | Path) -> list[tuple[int, IntArray]]:
    """(line number, ids) per group of a ``groups.txt``: blank lines skipped, an id written
    twice on one line kept once (first occurrence), order kept."""
    p = Path(path)
    groups = []
    for number, text in enumerate(read_lines(p), start=1):
        ids = [parse_integer(tok, p, number, "pedestrian id") for tok in text.split()]
        if ids:
            groups.append((number, np.array(list(dict.fromkeys(ids)), dtype=np.int64)))
    return groups


def read_map_xml(path: str | Path) -> SceneObstacles:
    """The line segments and circles of an OpenTraj ``map.xml`` (world metres)."""
    p = Path(path)
    segments: list[list[float]] = []
    circles: list[list[float]] = []
    parser = expat.ParserCreate(namespace_separator="|")

    def start(tag: str, attrs: dict[str, str]) -> None:
        local, line = tag.rsplit("|", 1)[-1], parser.CurrentLineNumber
        if local == "Line":
            x1, y1, x2, y2 = _attributes(p, line, attrs, "Line", ("x1", "y1", "x2", "y2"))
            if (x1, y1) == (x2, y2):
                raise ValueError(f"{where(p, line)}: <Line> has zero length at ({x1}, {y1})")
            segments.append([x1, y1, x2, y2])
        elif local == "Circle":
            circle = _attributes(p, line, attrs, "Circle", ("x", "y", "radius"))
            if circle[2] <= 0:
                raise ValueError(f"{where(p, line)}: <Circle> radius must be > 0, got {circle[2]}")
            circles.append(circle)
        elif local not in _MAP_CONTAINERS:
            raise ValueError(f"{where(p, line)}: unsupported element <{local}> in the map")

    parser.StartElementHandler = start
    try:
        parser.Parse(p.read_bytes(), True)
    except expat.ExpatError as exc:
        msg = expat.ErrorString(exc.code)
        raise ValueError(f"{where(p, exc.lineno)}: not well-formed XML ({msg})") from None
    return SceneObstacles(
        segments=np.array(segments).reshape(-1, 2, 2), circles=np.array(circles).reshape(-1, 3)
    )


def _attributes(
    path: Path, line: int, attrs: dict[str, str], tag: str, names: tuple[str, ...]
) -> list[float]:
    missing = [n for n in names if n not in attrs]
    if missing:
        raise ValueError(f"{where(path, line)}: <{tag}> lacks attribute(s) {', '.join(missing)}")
    return [parse_number(attrs[n], path, line) for n in names]


def read_info(path: str | Path) -> tuple[float | None, float | None]:
    """(annotation interval [s], video frame rate [fps]) as stated in an ETH ``info.txt``
    ("a timestep of 0.4 seconds", "shot at 25 fps"); None for what it does not state."""
    text = " ".join(read_lines(Path(path)))
    step = re.search(r"timestep of\s+([0-9.]+)\s*s", text)
    fps = re.search(r"shot at\s+([0-9.]+)\s*fps", text)
    return (float(step.group(1)) if step else None, float(fps.group(1)) if fps else None)


def frame_rate(rows: Rows, folder: Path, fps: float | None) -> tuple[float, float]:
    """(video fps, annotation interval [s]) of an obsmat's rows; see :func:`load_opentraj`."""
    interval, stated_fps = ANNOTATION_INTERVAL, None
    if (folder / "info.txt").is_file():
        stated_interval, stated_fps = read_info(folder / "info.txt")
        interval = stated_interval or interval
    step = modal_frame_step(rows)
    if fps is not None:
        if not (np.isfinite(fps) and fps > 0):
            raise ValueError(f"fps must be finite and > 0, got {fps}")
        return float(fps), (interval if step is None else step / fps)
    if step is None:
        raise ValueError(
            f"{rows.path}: no pedestrian has two rows, so the frame rate is unknown: pass fps="
        )
    derived = round(step / interval, 9)
    if stated_fps is not None and abs(stated_fps - derived) > 1e-6:
        raise ValueError(
            f"{folder / 'info.txt'} says the video is {stated_fps:g} fps, but {rows.path} steps "
            f"{step} frames every {interval:g} s, i.e. {derived:g} fps: pass fps="
        )
    return derived, step / derived


class Extras(TypedDict, total=False):
    """The optional :class:`Scene` fields that come from files beside the annotations."""

    obstacles: SceneObstacles
    destinations: FloatArray
    groups: tuple[IntArray, ...]
    homography: FloatArray
    reference_image: Path


def folder_extras(folder: Path, ids: IntArray) -> Extras:
    """Scene fields from the files beside the annotations (each optional): ``obstacles``,
    ``destinations``, ``groups``, ``homography`` (converted to (u, v)), ``reference_image``.
    A group naming a pedestrian not in `ids` is an error naming the line."""
    extras: Extras = {}
    if (folder / "map.xml").is_file():
        extras["obstacles"] = read_map_xml(folder / "map.xml")
    if (folder / "destinations.txt").is_file():
        extras["destinations"] = read_destinations(folder / "destinations.txt")
    if (folder / "groups.txt").is_file():
        known = set(ids.tolist())
        groups = read_groups(folder / "groups.txt")
        for number, g in groups:
            missing = [int(i) for i in g if int(i) not in known]
            if missing:
                raise ValueError(
                    f"{where(folder / 'groups.txt', number)}: pedestrian(s) {missing} are not "
                    "in the annotations"
                )
        extras["groups"] = tuple(g for _, g in groups)
    if (folder / "H.txt").is_file():
        extras["homography"] = read_homography(folder / "H.txt") @ ROW_COL
    if (folder / "reference.png").is_file():
        extras["reference_image"] = folder / "reference.png"
    return extras


def load_opentraj(
    folder: str | Path, *, fps: float | None = None, name: str | None = None
) -> Scene:
    """The scene of an OpenTraj ETH/UCY folder (or of its ``obsmat.txt``).

    Time is ``(frame − first frame) / fps``. The video frame rate `fps`, unless given, is the
    most common frame step between consecutive rows of a track divided by the annotation
    interval: 0.4 s, or what ``info.txt`` states. This gives 6 / 0.4 s = 15 fps for seq_eth and
    10 / 0.4 s = 25 fps for seq_hotel and zara01, the published rates; where ``info.txt`` states
    the video rate (seq_hotel: 25 fps) it must agree. ``time_step`` is that frame step / fps,
    0.4 s for all three. Positions are ``pos_x``, ``pos_y`` [m] as written.
    """
    path = Path(folder)
    folder_path = path.parent if path.is_file() else path
    obsmat = path if path.is_file() else path / "obsmat.txt"
    if not obsmat.is_file():
        raise FileNotFoundError(f"{obsmat}: no such file (an OpenTraj folder holds obsmat.txt)")
    rows = read_obsmat(obsmat)
    video_fps, time_step = frame_rate(rows, folder_path, fps)
    return Scene(
        name=name or folder_path.name,
        source=folder_path,
        t=(rows.frame - rows.frame.min()) / video_fps,
        ped_id=rows.ped_id,
        x=rows.x,
        y=rows.y,
        time_step=time_step,
        **folder_extras(folder_path, rows.ped_id),
    )
