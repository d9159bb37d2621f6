"""The Social-GAN text files (Gupta et al., CVPR 2018): ``frame ped_id x y`` per line, metres.

These are the files trajectory-prediction papers report ADE/FDE on (``biwi_eth.txt``,
``biwi_hotel.txt``, ``crowds_zara01.txt``, …): tab-separated, one row every 10 video frames.
Every paper treats a row step as 0.4 s. That holds for the 25 fps videos (hotel, the UCY
scenes), but ``biwi_eth`` was resampled every 10 frames of a 15 fps video, so its rows are
0.667 s apart. The loader uses the real interval, ``10 / fps`` with the video's frame rate:
speeds, the EnKF's Δt and the replay clock need physical time; pass ``fps=25`` to get the
papers' 0.4 s convention.

Found in the published files, against OpenTraj's ``obsmat.txt`` of the same scenes:

- ``biwi_eth.txt`` is obsmat's seq_eth linearly interpolated at the frames that are multiples
  of 10 (780, 790, …; same ids, same time origin) and rounded to 1 cm; 358 of its rows are
  extrapolated up to 5 frames (0.33 s) past a track's first or last annotation.
  ``ETH/seq_eth/biwi_eth_10fps.txt`` holds the same data.
- ``biwi_hotel.txt`` numbers frames one less than obsmat (0, 10, … against 1, 11, …: the same
  instants) and lacks pedestrian 314, obsmat's only one-row track; its positions differ from
  obsmat's by 5.1 cm in the median and up to 10.4 cm.
- ``crowds_zara01.txt`` is **not in obsmat's world frame**: it is an affine image of it with the
  axes swapped and unequal scales (``x_sgan ≈ 0.971 y − 0.041 x − 5.09``,
  ``y_sgan ≈ 0.919 x + 6.54``, exact to 0.1 mm), so its "metres" are 3–8 % shorter than
  obsmat's. Its 129 rows beyond obsmat's are each one step (0.4 s) past a spline's end.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from emonav.datasets._text import read_table
from emonav.datasets._tracks import make_rows, modal_frame_step
from emonav.datasets.scene import Scene

#: Video frame rates of the files' source videos, by the start of the file name. 25 fps for any
#: other name (the rate of every UCY video and of seq_hotel).
VIDEO_FPS = {"biwi_eth": 15.0, "biwi_hotel": 25.0, "crowds_": 25.0, "students": 25.0}


def video_fps(path: Path) -> float:
    """The frame rate of the video behind a Social-GAN file, from its name (see VIDEO_FPS)."""
    for prefix, fps in VIDEO_FPS.items():
        if path.stem.startswith(prefix):
            return fps
    return 25.0


def load_sgan(path: str | Path, *, fps: float | None = None, name: str | None = None) -> Scene:
    """A scene from a Social-GAN ``.txt`` file (tab- or space-separated ``frame ped_id x y``).

    Time is ``(frame − first frame) / fps``; `fps` defaults to the source video's rate from the
    file name (15 for ``biwi_eth*``, else 25), ``time_step`` is the most common frame step
    between a track's rows divided by it: 10 / 15 = 0.667 s for biwi_eth, 0.4 s for the others.
    There are no obstacles, goals or homography: the zara01 file is not in the frame of OpenTraj's
    zara01 map (see the module notes).
    """
    p = Path(path)
    rate = video_fps(p) if fps is None else fps
    if not (np.isfinite(rate) and rate > 0):
        raise ValueError(f"fps must be finite and > 0, got {rate}")
    table, lines = read_table(p, 4)
    rows = make_rows(p, table[:, 0], table[:, 1], table[:, 2], table[:, 3], lines)
    step = modal_frame_step(rows)
    return Scene(
        name=name or p.stem,
        source=p,
        t=(rows.frame - rows.frame.min()) / rate,
        ped_id=rows.ped_id,
        x=rows.x,
        y=rows.y,
        time_step=(10 if step is None else step) / rate,
    )
