"""MOTChallenge 2015 ground truth with world coordinates (``gt/gt.txt`` + ``seqinfo.ini``).

``gt.txt`` lines are ``frame,id,bb_left,bb_top,bb_w,bb_h,flag,x_world,y_world,z`` (pixels,
then metres on the ground plane); ``seqinfo.ini`` gives ``frameRate`` and the image folder.

Found in PETS09-S2L1: 4650 rows, 19 pedestrians, frames 1–795 at 7 fps (only frames 1–400 have
images here), no gaps within a track, ``z`` always 0. 174 rows have ``flag`` 0 (pedestrians 11,
12 and 16 while far away at the top of the image, ignored by MOT evaluation); their world
positions are as good as the others' and are kept unless ``keep_ignored=False``. The world
columns agree with the bottom centre of each box through one homography to 2.6 cm in the median
(7.5 cm at the 95th percentile, 24 cm at most): the loader fits it (normalised DLT over every
row) so that ``Scene.world_to_pixel`` works.
"""

from __future__ import annotations

import configparser
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from emonav.datasets._text import read_table, where
from emonav.datasets._tracks import make_rows, modal_frame_step
from emonav.datasets.homography import fit_homography
from emonav.datasets.scene import Scene


def read_seqinfo(path: str | Path) -> dict[str, str]:
    """The ``[Sequence]`` section of a MOTChallenge ``seqinfo.ini``."""
    p = Path(path)
    ini = configparser.ConfigParser()
    try:
        ini.read_string(p.read_text(encoding="utf-8"), source=str(p))
    except configparser.Error as exc:
        raise ValueError(f"{p}: not a valid seqinfo.ini ({exc})") from None
    if not ini.has_section("Sequence"):
        raise ValueError(f"{p}: has no [Sequence] section")
    return dict(ini["Sequence"])


def read_gt_table(
    gt: Path, *, keep_ignored: bool = True
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """The (R, 10) rows of a MOT15 ``gt.txt`` with world columns, and the line of each row.

    A row whose world columns are all -1 is a ValueError naming its line; rows with ``flag`` 0
    (ignore regions) are dropped unless `keep_ignored`."""
    table, lines = read_table(gt, 10, sep=",")
    no_world = (table[:, 7:10] == -1).all(axis=1)
    if no_world.any():
        raise ValueError(
            f"{where(gt, int(lines[int(np.flatnonzero(no_world)[0])]))}: world coordinates are "
            "-1 (this ground truth has no ground-plane positions)"
        )
    if not keep_ignored:
        table, lines = table[table[:, 6] != 0], lines[table[:, 6] != 0]
    return table, lines


def gt_ground_pairs(
    path: str | Path, *, keep_ignored: bool = True
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Bottom-centre pixels (R, 2) of the boxes of a MOT15 ground truth (a sequence folder or
    its ``gt/gt.txt``) and their world positions (R, 2) [m], columns 8–9: the point pairs that
    fit the camera's image → ground homography."""
    p = Path(path)
    gt = p / "gt" / "gt.txt" if p.is_dir() else p
    if not gt.is_file():
        raise FileNotFoundError(f"{gt}: no such file (a MOT sequence folder holds gt/gt.txt)")
    table, _ = read_gt_table(gt, keep_ignored=keep_ignored)
    bottom = np.column_stack([table[:, 2] + table[:, 4] / 2, table[:, 3] + table[:, 5]])
    return bottom, np.ascontiguousarray(table[:, 7:9])


def load_mot(
    path: str | Path,
    *,
    fps: float | None = None,
    keep_ignored: bool = True,
    name: str | None = None,
) -> Scene:
    """A scene from a MOTChallenge sequence folder (or its ``gt/gt.txt``), world columns.

    Time is ``(frame − first frame) / fps`` with `fps` from ``seqinfo.ini``'s ``frameRate``
    unless given; ``time_step`` is the most common frame step of a track / fps (1/7 s for
    PETS09-S2L1). ``reference_image`` is the image of the first annotated frame when present,
    ``homography`` the least-squares fit of box bottom centres to world positions (None when
    the boxes do not determine one: fewer than 4, or all on one line).
    """
    p = Path(path)
    gt = p / "gt" / "gt.txt" if p.is_dir() else p
    folder = gt.parent.parent if gt.parent.name == "gt" else gt.parent
    if not gt.is_file():
        raise FileNotFoundError(f"{gt}: no such file (a MOT sequence folder holds gt/gt.txt)")
    info = read_seqinfo(folder / "seqinfo.ini") if (folder / "seqinfo.ini").is_file() else {}
    if fps is None:
        if "framerate" not in info:
            raise ValueError(f"{folder / 'seqinfo.ini'}: no frameRate (and no fps= given)")
        fps = float(info["framerate"])
    if not (np.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be finite and > 0, got {fps}")
    table, lines = read_gt_table(gt, keep_ignored=keep_ignored)
    rows = make_rows(gt, table[:, 0], table[:, 1], table[:, 7], table[:, 8], lines)
    bottom = np.column_stack([table[:, 2] + table[:, 4] / 2, table[:, 3] + table[:, 5]])
    image = (
        folder / info.get("imdir", "img1") / f"{rows.frame.min():06d}{info.get('imext', '.jpg')}"
    )
    step = modal_frame_step(rows)
    try:
        homography = fit_homography(bottom, table[:, 7:9])
    except ValueError:  # fewer than 4 rows, or boxes on one line: no homography to be had
        homography = None
    return Scene(
        name=name or info.get("name", folder.name),
        source=folder,
        t=(rows.frame - rows.frame.min()) / fps,
        ped_id=rows.ped_id,
        x=rows.x,
        y=rows.y,
        time_step=(1 if step is None else step) / fps,
        reference_image=image if image.is_file() else None,
        homography=homography,
    )
