"""Video → ground-plane tracks: one C++ call per frame (`_core.Perception`: detector, tracker,
homography), the tracks gathered as MOTChallenge rows, optionally drawn as an overlay."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from emonav import _core, io
from emonav.perception import mot_io
from emonav.perception.source import SourceSpec, resolve_source

FloatArray = np.ndarray[Any, np.dtype[np.float64]]
IntArray = np.ndarray[Any, np.dtype[np.int64]]


@dataclass(frozen=True)
class Tracks:
    """A tracker's output, one row per confirmed track per frame it was detected in.

    frame (R,) 1-based video frame; t (R,) [s] = (frame − 1) / fps; ped_id (R,); boxes (R, 4)
    [x, y, w, h] pixels; score (R,) in [0, 1]; position, velocity (R, 2) ground plane [m], [m/s]
    (NaN without a homography).
    """

    name: str
    fps: float
    frames: int  # frames processed
    frame: IntArray
    t: FloatArray
    ped_id: IntArray
    boxes: FloatArray
    score: FloatArray
    position: FloatArray
    velocity: FloatArray
    has_ground: bool
    ms_per_frame: float  # detection + tracking + projection, mean over the frames
    image_size: tuple[int, int] = (0, 0)  # (width, height) [px]

    @property
    def num_tracks(self) -> int:
        return int(np.unique(self.ped_id).size)

    def ground_text(self) -> str:
        """CSV of the ground-plane tracks: ``t,id,x,y,vx,vy`` (s, m, m/s), with a header."""
        if not self.has_ground:
            raise ValueError("these tracks have no ground-plane positions (no homography)")
        rows = [
            f"{t:.4f},{i},{p[0]:.4f},{p[1]:.4f},{v[0]:.4f},{v[1]:.4f}"
            for t, i, p, v in zip(self.t, self.ped_id, self.position, self.velocity, strict=True)
        ]
        return "t,id,x,y,vx,vy\n" + "".join(r + "\n" for r in rows)


def _perception(detector: str, homography: Any, params: Any) -> Any:
    p = params if params is not None else _core.PerceptionParams()
    name, _, model = detector.partition(":")
    if name == "onnx":
        if not model:
            raise ValueError("the onnx detector needs a model file: --detector onnx:FILE")
        p.detection.onnx.model = model
    elif model:
        raise ValueError(f"detector {name!r} takes no argument, got {detector!r}")
    known = list(_core.detector_names())
    if name not in known:
        raise ValueError(f"unknown detector {name!r}: known detectors are {', '.join(known)}")
    p.detector = name
    return _core.Perception(p, homography)


FrameHook = Callable[[int, float, np.ndarray, Any], None]


_COLUMNS = ("frame", "t", "id", "box", "score", "p", "v")


def _append_frame(cols: dict[str, list[Any]], index: int, t: float, out: Any) -> None:
    """One frame's tracks (a TrackFrame) appended column by column."""
    k = len(out.ids)
    cols["frame"].append(np.full(k, index + 1, dtype=np.int64))
    cols["t"].append(np.full(k, t))
    cols["id"].append(np.asarray(out.ids, dtype=np.int64))
    cols["box"].append(np.asarray(out.boxes, dtype=float).reshape(k, 4))
    cols["score"].append(np.asarray(out.scores, dtype=float))
    cols["p"].append(np.asarray(out.positions, dtype=float).reshape(k, 2))
    cols["v"].append(np.asarray(out.velocities, dtype=float).reshape(k, 2))


def _tracks_of(
    cols: dict[str, list[Any]], spec: SourceSpec, info: Any, n: int, spent: float, ground: bool
) -> Tracks:
    """The collected columns as Tracks (positions and velocities NaN without ground)."""

    def cat(key: str, shape: tuple[int, ...], dtype: Any = float) -> Any:
        parts = cols[key]
        return np.concatenate(parts) if parts else np.zeros(shape, dtype=dtype)

    position, velocity = cat("p", (0, 2)), cat("v", (0, 2))
    if not ground:
        position = np.full_like(position, np.nan)
        velocity = np.full_like(velocity, np.nan)
    return Tracks(
        name=spec.name,
        fps=float(info.fps),
        frames=n,
        frame=cat("frame", (0,), np.int64),
        t=cat("t", (0,)),
        ped_id=cat("id", (0,), np.int64),
        boxes=cat("box", (0, 4)),
        score=cat("score", (0,)),
        position=position,
        velocity=velocity,
        has_ground=ground,
        ms_per_frame=1000.0 * spent / n,
        image_size=(int(info.width), int(info.height)),
    )


def track(
    source: str | Path | SourceSpec,
    *,
    homography: Any = None,
    detector: str = "fused",
    params: Any = None,
    fps: float | None = None,
    max_frames: int | None = None,
    progress: bool = True,
    on_frame: FrameHook | None = None,
    threads: int | None = 1,
) -> Tracks:
    """Detects and tracks every frame of `source` (see resolve_source).

    threads: OpenCV threads for the run (restored afterwards). 1, the default, makes the output
    the same run to run: with more, OpenCV's parallel HOG now and then scores a window a little
    differently (docs/experiments/tracking.md, "Determinism"); None: OpenCV's setting as it is.

    homography: an `_core.Homography` (image → ground) or None (no ground positions);
    detector: a registry name, or ``onnx:FILE``; params: `_core.PerceptionParams`;
    on_frame(index, time, image, frame): called after each frame with the tracker's
    `TrackFrame` (for overlays). Raises ValueError naming the source and frame on an
    unreadable frame or a frame of another size; nothing is written here.
    """
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int)
                                or threads < 1):  # fmt: skip
        raise ValueError(f"threads must be an integer >= 1 or None, got {threads!r}")
    spec = source if isinstance(source, SourceSpec) else resolve_source(source, fps=fps)
    perception = _perception(detector, homography, params)
    previous = _core.opencv_threads()
    if threads is not None:
        _core.set_opencv_threads(threads)
    try:
        return _run(spec, perception, homography, max_frames, progress, on_frame)
    finally:
        if threads is not None:
            _core.set_opencv_threads(previous)


def _run(
    spec: SourceSpec,
    perception: Any,
    homography: Any,
    max_frames: int | None,
    progress: bool,
    on_frame: FrameHook | None,
) -> Tracks:
    """track()'s loop over the frames."""
    frames = _core.FrameSource(spec.path, spec.fps or 0.0)
    info = frames.info
    total = info.frames if info.frames > 0 else None
    if max_frames is not None:
        total = min(total, max_frames) if total is not None else max_frames
    cols: dict[str, list[Any]] = {k: [] for k in _COLUMNS}
    spent = 0.0
    n = 0
    bar = tqdm(total=total, desc=f"track {spec.name}", unit="frame", disable=not progress,
               file=sys.stderr)  # fmt: skip
    try:
        while max_frames is None or n < max_frames:
            try:
                got = frames.read()
            except RuntimeError as exc:  # a corrupt frame, or one of another size
                raise ValueError(str(exc)) from None
            if got is None:
                break
            index, t, image = got
            t0 = time.perf_counter()
            out = perception.process(image, t)
            spent += time.perf_counter() - t0
            n += 1
            _append_frame(cols, index, t, out)
            if on_frame is not None:
                on_frame(index, t, image, out)
            bar.update(1)
    finally:
        bar.close()
    if n == 0:
        raise ValueError(f"{spec.path}: no frames")
    return _tracks_of(cols, spec, info, n, spent, homography is not None)


def write_tracks(path: str | Path, tracks: Tracks) -> Path:
    """The MOTChallenge file (mot_io.write_tracks), atomically."""
    return mot_io.write_tracks(path, tracks)


def write_ground(path: str | Path, tracks: Tracks) -> Path:
    """The ground-plane CSV (``t,id,x,y,vx,vy``), atomically."""
    return io.write_text(path, tracks.ground_text())
