"""The tracker's view drawn over the video: boxes and ids, ground-plane trails, and (with the
estimator running) each person's emotion label and comfort disc projected into the image.
Written as mp4/avi (OpenCV) or GIF (Pillow), atomically: a failure leaves no file."""

from __future__ import annotations

import contextlib
from collections import deque
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from PIL import Image

from emonav import io
from emonav.enkf import EnkfEstimator, EnkfParams
from emonav.navigation import COMFORT_DISTANCE
from emonav.tem import TEM, label

#: BGR colours of the four labels (the Matplotlib colours of emonav.estimate), and of a person
#: whose estimate has not converged yet.
LABEL_BGR = {
    "happy": (5, 183, 242),
    "angry": (40, 39, 214),
    "sad": (180, 119, 31),
    "neutral": (128, 128, 128),
}
UNCONVERGED_BGR = (255, 255, 255)
TRAIL_SECONDS = 3.0
DISC_VERTICES = 36


def _id_colour(track_id: int) -> tuple[int, int, int]:
    hue = (track_id * 47) % 180  # spread neighbouring ids over the hue circle
    hsv = np.array([[[hue, 200, 255]]], dtype=np.uint8)
    b, g, r = np.asarray(cv2.cvtColor(hsv, cv2.COLOR_HSV2BGR))[0, 0]
    return int(b), int(g), int(r)


class EmotionEstimator:
    """EnKF-EM + TEM on the tracker's ground positions, frame by frame: each track's label
    (None until its estimate has converged)."""

    def __init__(self, params: EnkfParams | None = None) -> None:
        self._est = EnkfEstimator(params or EnkfParams(seed=0))
        self._tem = TEM()
        self.labels: dict[int, str | None] = {}

    def update(self, t: float, ids: np.ndarray, positions: np.ndarray) -> dict[int, str | None]:
        self._est.update(t, ids, positions)
        live = self._est.estimates()
        labs = label(self._tem(live.P)) if len(live) else np.array([], dtype=str)
        self.labels = {
            int(i): (str(lab) if ok else None)
            for i, lab, ok in zip(live.id, labs, live.converged, strict=True)
        }
        return self.labels


class Overlay:
    """Draws frames: call draw(image, t, frame) with the tracker's TrackFrame."""

    def __init__(self, homography: Any = None, *, emotions: bool = False) -> None:
        if emotions and homography is None:
            raise ValueError("emotion labels need ground positions: give a homography")
        self.homography = homography
        self.emotions = EmotionEstimator() if emotions else None
        self._trails: dict[int, deque[tuple[float, float, float]]] = {}

    def _disc(self, centre: np.ndarray, radius: float) -> np.ndarray:
        a = np.linspace(0, 2 * np.pi, DISC_VERTICES, endpoint=False)
        ring = centre + radius * np.stack([np.cos(a), np.sin(a)], axis=1)
        return np.asarray(self.homography.to_image(ring)).round().astype(np.int32)

    def draw(
        self, image: np.ndarray, t: float, frame: Any, labels: dict[int, str] | None = None
    ) -> np.ndarray:
        """`image` with `frame`'s tracks drawn (anything with ids (K,), boxes (K, 4) and
        positions (K, 2)); `labels` (id → label) replaces the running estimator's."""
        out = image.copy() if image.ndim == 3 else cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
        ids = np.asarray(frame.ids, dtype=np.int64)
        boxes = np.asarray(frame.boxes, dtype=float).reshape(-1, 4)
        ground = np.asarray(frame.positions, dtype=float).reshape(-1, 2)
        given = labels is not None
        shown: dict[int, str | None] = {}
        if labels is not None:
            shown = {int(i): labels.get(int(i), "neutral") for i in ids}
        elif self.emotions is not None and len(ids):
            shown = self.emotions.update(t, ids, ground)
        labels_now = shown
        coloured = self.emotions is not None or given
        layer = out.copy()
        for i, p in zip(ids, ground, strict=True):
            lab = labels_now.get(int(i))
            if lab is not None and self.homography is not None:
                cv2.fillPoly(layer, [self._disc(p, COMFORT_DISTANCE[lab])], LABEL_BGR[lab])
        cv2.addWeighted(layer, 0.3, out, 0.7, 0, dst=out)
        for i, box, p in zip(ids, boxes, ground, strict=True):
            lab = labels_now.get(int(i))
            colour = (LABEL_BGR[lab] if lab else UNCONVERGED_BGR) if coloured else _id_colour(i)
            x, y, w, h = box
            trail = self._trails.setdefault(int(i), deque())
            trail.append((t, x + w / 2, y + h))
            while trail and trail[0][0] < t - TRAIL_SECONDS:
                trail.popleft()
            pts = np.array([[u, v] for _, u, v in trail]).round().astype(np.int32)
            if len(pts) > 1:
                cv2.polylines(out, [pts], False, colour, 2, cv2.LINE_AA)
            if lab is not None and self.homography is not None:
                cv2.polylines(out, [self._disc(p, COMFORT_DISTANCE[lab])], True, colour, 1)
            p0, p1 = (int(x), int(y)), (int(x + w), int(y + h))
            cv2.rectangle(out, p0, p1, colour, 2)
            text = f"{i}" + (f" {lab}" if lab else "")
            cv2.putText(out, text, (p0[0], max(12, p0[1] - 4)), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                        colour, 1, cv2.LINE_AA)  # fmt: skip
        for gone in [k for k, tr in self._trails.items() if tr[-1][0] < t - TRAIL_SECONDS]:
            del self._trails[gone]
        self._corner(out, t, len(ids), coloured)
        return out

    def _corner(self, out: np.ndarray, t: float, people: int, legend: bool) -> None:
        cv2.rectangle(out, (0, 0), (330, 22 + (18 if legend else 0)), (0, 0, 0), -1)
        cv2.putText(out, f"t = {t:6.2f} s   {people} tracked", (6, 16), cv2.FONT_HERSHEY_SIMPLEX,
                    0.5, (255, 255, 255), 1, cv2.LINE_AA)  # fmt: skip
        if legend:
            x = 6
            extra = (("estimating", UNCONVERGED_BGR),) if self.emotions is not None else ()
            for name, colour in (*LABEL_BGR.items(), *extra):
                cv2.circle(out, (x + 5, 31), 5, colour, -1)
                cv2.putText(out, name, (x + 13, 35), cv2.FONT_HERSHEY_SIMPLEX, 0.4, colour, 1,
                            cv2.LINE_AA)  # fmt: skip
                x += 13 + 8 * len(name) + 6


class VideoOut:
    """Frames to an .mp4/.avi (OpenCV) or a .gif (Pillow; every `gif_stride`-th frame, at most
    `gif_width` pixels wide). Use as a context manager: the file appears only when every frame
    was written."""

    def __init__(self, path: str | Path, fps: float, *, gif_stride: int = 1, gif_width: int = 480):
        self.path = Path(path)
        suffix = self.path.suffix.lower()
        if suffix not in (".mp4", ".avi", ".gif"):
            raise ValueError(f"{self.path}: the overlay must be .mp4, .avi or .gif")
        if not fps > 0:
            raise ValueError(f"fps must be > 0, got {fps}")
        self.fps = fps
        self.gif_stride = gif_stride
        self.gif_width = gif_width
        self._frames: list[Image.Image] = []
        self._writer: Any = None
        self._tmp: Path | None = None
        self._count = 0

    @contextlib.contextmanager
    def open(self) -> Iterator[VideoOut]:
        self._frames, self._writer, self._count = [], None, 0
        with io.atomic_path(self.path) as tmp:
            self._tmp = tmp
            try:
                yield self
                self._finish()
            finally:
                if self._writer is not None:
                    self._writer.release()
                self._writer, self._tmp = None, None

    def write(self, image_bgr: np.ndarray) -> None:
        if self._tmp is None:
            raise RuntimeError("VideoOut.write outside `with video.open():`")
        self._count += 1
        if self.path.suffix.lower() == ".gif":
            if (self._count - 1) % self.gif_stride == 0:
                rgb = cv2.cvtColor(image_bgr, cv2.COLOR_BGR2RGB)
                img = Image.fromarray(rgb)
                if img.width > self.gif_width:
                    img = img.resize(
                        (self.gif_width, round(img.height * self.gif_width / img.width))
                    )
                self._frames.append(img.convert("P", palette=Image.Palette.ADAPTIVE))
            return
        if self._writer is None:
            h, w = image_bgr.shape[:2]
            fourcc = cv2.VideoWriter.fourcc(*("mp4v" if self.path.suffix == ".mp4" else "MJPG"))
            self._writer = cv2.VideoWriter(str(self._tmp), fourcc, self.fps, (w, h))
            if not self._writer.isOpened():
                raise ValueError(f"{self.path}: OpenCV cannot write this video format")
        self._writer.write(image_bgr)

    def _finish(self) -> None:
        if self._count == 0:
            raise ValueError(f"{self.path}: no frames to write")
        if self._frames and self._tmp is not None:
            ms = round(1000 * self.gif_stride / self.fps)
            self._frames[0].save(self._tmp, save_all=True, append_images=self._frames[1:],
                                 duration=ms, loop=0, format="GIF")  # fmt: skip
