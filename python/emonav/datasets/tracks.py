"""A tracker's output as a scene: the MOTChallenge file ``emonav track --out tracks.txt`` writes.

Lines are ``frame,id,bb_left,bb_top,bb_w,bb_h,conf,x_world,y_world,z``: one per confirmed track
per frame, frame 1-based, box in pixels, ``x_world, y_world`` the track's ground-plane position
in metres (``-1, -1`` when the tracker ran without a homography: such a file has no positions
to load), z = -1.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from emonav.datasets._text import read_lines, read_table, where
from emonav.datasets._tracks import make_rows, modal_frame_step
from emonav.datasets.homography import fit_homography
from emonav.datasets.mot import read_seqinfo
from emonav.datasets.scene import Scene


def load_tracks(path: str | Path, *, fps: float | None = None, name: str | None = None) -> Scene:
    """A scene from a tracker's MOTChallenge output, its world columns as positions.

    Time is ``(frame − 1) / fps``: frame 1 of the video is t = 0 whatever frame the first
    track starts at, the clock :func:`~emonav.datasets.load_mot` gives a ground truth that
    starts at frame 1, so tracks and ground truth line up. `fps` unless given is the
    ``frameRate`` of a ``seqinfo.ini`` in the file's folder. ``homography`` is the
    least-squares fit of the boxes' bottom centres to the world columns (None when they do not
    determine one) and ``reference_image`` that ``seqinfo.ini``'s image of the first frame
    tracked, when it exists.
    """
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"{p}: no such tracks file")
    seqinfo = p.parent / "seqinfo.ini"
    info = read_seqinfo(seqinfo) if seqinfo.is_file() else {}
    if fps is None:
        if "framerate" not in info:
            raise ValueError(
                f"{p}: no frame rate for these tracks: pass fps, or put a seqinfo.ini with "
                f"frameRate beside the file ({seqinfo} {'has none' if info else 'is missing'})"
            )
        fps = float(info["framerate"])
    if not (np.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be finite and > 0, got {fps}")
    first = next(((n, t) for n, t in enumerate(read_lines(p), start=1) if t.strip()), None)
    if first is None:
        raise ValueError(f"{p}: empty (no tracks)")
    if len(first[1].split(",")) == 7:
        raise ValueError(
            f"{where(p, first[0])}: 7 columns, no world positions: these tracks were made "
            "without a homography (run emonav track with --homography)"
        )
    table, lines = read_table(p, 10, sep=",")
    no_world = (table[:, 7] == -1) & (table[:, 8] == -1)
    if no_world.any():
        raise ValueError(
            f"{where(p, int(lines[int(np.flatnonzero(no_world)[0])]))}: world coordinates are "
            "-1, -1: these tracks were made without a homography (run emonav track with "
            "--homography)"
        )
    rows = make_rows(p, table[:, 0], table[:, 1], table[:, 7], table[:, 8], lines)
    if (rows.frame < 1).any():
        i = int(np.flatnonzero(rows.frame < 1)[0])
        raise ValueError(f"{where(p, int(lines[i]))}: frame must be ≥ 1, got {rows.frame[i]}")
    bottom = np.column_stack([table[:, 2] + table[:, 4] / 2, table[:, 3] + table[:, 5]])
    try:
        homography = fit_homography(bottom, table[:, 7:9])
    except ValueError:  # fewer than 4 rows, or boxes on one line: no homography to be had
        homography = None
    image = None
    if info:
        image = (
            p.parent
            / info.get("imdir", "img1")
            / f"{rows.frame.min():06d}{info.get('imext', '.jpg')}"
        )
    step = modal_frame_step(rows)
    return Scene(
        name=name or info.get("name", p.stem),
        source=p,
        t=(rows.frame - 1) / fps,
        ped_id=rows.ped_id,
        x=rows.x,
        y=rows.y,
        time_step=(1 if step is None else step) / fps,
        reference_image=image if image is not None and image.is_file() else None,
        homography=homography,
    )
