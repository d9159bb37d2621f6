"""Face detection behind one small interface, and the detect → crop → classify pipeline.

`FaceDetector` is the interface: `detect(image) -> (K, 4) int64 boxes (x, y, w, h)`, and
`detect_scored(image)` with a confidence per box. Two are registered (`DETECTORS`):
"haar", OpenCV's Haar cascade (`HaarFaceDetector`, the default), found in the
`opencv-python-headless<5` wheel (`cv2.data.haarcascades`) or in Debian's `opencv-data`; and
"blazeface", MediaPipe's BlazeFace run with ai-edge-litert (`BlazeFaceDetector`, its models
fetched into the user cache by `emonav face weights fetch blazeface`; see emonav.face.blazeface).
Another detector is a subclass registered by name with `register_detector`, then chosen by
`make_detector`.
"""

from __future__ import annotations

import abc
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from emonav.face.classes import EMOTION_ORDER, FOUR_CLASSES
from emonav.face.classifier import FaceClassifier, FaceEmotions, FaceEnsemble
from emonav.face.preprocess import as_image, crop_face, to_gray

__all__ = [
    "DETECTORS",
    "BlazeFaceDetector",
    "FaceDetection",
    "FaceDetector",
    "HaarFaceDetector",
    "annotate",
    "detect_emotions",
    "haar_cascade_path",
    "make_detector",
    "register_detector",
]

Boxes = NDArray[np.int64]

#: Where Debian (opencv-data) and other distributions put the cascades.
_SYSTEM_CASCADE_DIRS = (
    "/usr/share/opencv4/haarcascades",
    "/usr/share/opencv/haarcascades",
    "/usr/local/share/opencv4/haarcascades",
)


class FaceDetector(abc.ABC):
    """Finds faces in an image."""

    name: str = "detector"

    @abc.abstractmethod
    def detect(self, image: Any) -> Boxes:
        """Face boxes in `image` ((H, W[, C]) uint8 or float in [0, 1], RGB).

        Returns
        -------
        (K, 4) int64 boxes (x, y, w, h) in pixels, K ≥ 0, w, h > 0, sorted left to right.
        """

    def detect_scored(self, image: Any) -> tuple[Boxes, NDArray[np.float64]]:
        """(boxes, scores): every candidate the detector can rank, each with a confidence
        (higher: surer), for precision–recall curves; `detect` keeps those its settings accept.
        The default scores every box of `detect` 1."""
        boxes = self.detect(image)
        return boxes, np.ones(len(boxes))


def haar_cascade_path(name: str = "haarcascade_frontalface_default.xml") -> Path:
    """The cascade file from OpenCV's wheel, else from the system (Debian's opencv-data)."""
    dirs: list[str] = []
    data = getattr(cv2, "data", None)
    if data is not None and getattr(data, "haarcascades", None):
        dirs.append(str(data.haarcascades))
    dirs += list(_SYSTEM_CASCADE_DIRS)
    for d in dirs:
        path = Path(d) / name
        if path.is_file():
            return path
    raise FileNotFoundError(
        f"OpenCV's Haar cascade {name} was not found in {dirs}: install "
        "'opencv-python-headless<5' (5.x ships no cascades) or Debian's opencv-data"
    )


class HaarFaceDetector(FaceDetector):
    """OpenCV's Viola–Jones frontal-face cascade.

    Parameters
    ----------
    cascade : cascade XML file (default: `haar_cascade_path()`)
    scale_factor : image pyramid step, > 1
    min_neighbors : overlapping detections needed to keep a face, ≥ 0 (higher: fewer false faces)
    min_size : smallest face side [px], ≥ 1
    equalize : equalise the histogram before detecting (helps in poor light)
    """

    name = "haar"

    def __init__(
        self,
        *,
        cascade: str | os.PathLike[str] | None = None,
        scale_factor: float = 1.1,
        min_neighbors: int = 5,
        min_size: int = 30,
        equalize: bool = False,
    ) -> None:
        if not scale_factor > 1.0:
            raise ValueError(f"scale_factor must be > 1, got {scale_factor}")
        if min_neighbors < 0:
            raise ValueError(f"min_neighbors must be ≥ 0, got {min_neighbors}")
        if min_size < 1:
            raise ValueError(f"min_size must be ≥ 1, got {min_size}")
        path = Path(cascade) if cascade is not None else haar_cascade_path()
        self._cascade = cv2.CascadeClassifier(str(path))
        if self._cascade.empty():
            raise ValueError(f"{path} is not an OpenCV cascade file")
        self.path = path
        self.scale_factor = scale_factor
        self.min_neighbors = min_neighbors
        self.min_size = min_size
        self.equalize = equalize

    def detect(self, image: Any) -> Boxes:
        gray = to_gray(image)
        if self.equalize:
            gray = np.asarray(cv2.equalizeHist(gray), dtype=np.uint8)
        found = self._cascade.detectMultiScale(
            gray,
            scaleFactor=self.scale_factor,
            minNeighbors=self.min_neighbors,
            minSize=(self.min_size, self.min_size),
        )
        boxes = np.asarray(found, dtype=np.int64).reshape(-1, 4)
        return boxes[np.argsort(boxes[:, 0], kind="stable")]

    def detect_scored(self, image: Any) -> tuple[Boxes, NDArray[np.float64]]:
        """Candidates grouped from at least one raw window, scored by how many raw windows each
        groups (OpenCV's numDetections: the quantity `min_neighbors` thresholds)."""
        gray = to_gray(image)
        if self.equalize:
            gray = np.asarray(cv2.equalizeHist(gray), dtype=np.uint8)
        found, counts = self._cascade.detectMultiScale2(
            gray,
            scaleFactor=self.scale_factor,
            minNeighbors=1,
            minSize=(self.min_size, self.min_size),
        )
        boxes = np.asarray(found, dtype=np.int64).reshape(-1, 4)
        scores = np.asarray(counts, dtype=np.float64).reshape(-1)
        order = np.argsort(boxes[:, 0], kind="stable")
        return boxes[order], scores[order]


class BlazeFaceDetector(FaceDetector):
    """MediaPipe's BlazeFace (emonav.face.blazeface), run with ai-edge-litert on one thread.

    Parameters
    ----------
    model : "short" (128 px input, faces large in the image) or "full" (192 px, farther faces)
    min_score : keep faces scoring at least this, in (0, 1) (default: MediaPipe's, 0.5 short,
        0.6 full)
    tile : besides the whole image, run on square windows of this side [px] (≥ 16) overlapping
        by a quarter, so small faces reach the model larger; None (default): the whole image
    min_size : smallest face side kept [px], ≥ 1
    path : the .tflite file (default: the cached model, `blazeface_paths()[model]`)
    threads : TFLite threads, ≥ 1
    """

    name = "blazeface"

    def __init__(
        self,
        *,
        model: str = "short",
        min_score: float | None = None,
        tile: int | None = None,
        min_size: int = 1,
        path: str | os.PathLike[str] | None = None,
        threads: int = 1,
    ) -> None:
        from emonav.face.blazeface import BlazeFaceRunner

        self._runner = BlazeFaceRunner(
            model, path=Path(path) if path is not None else None, threads=threads
        )
        self.model = model
        score = self._runner.spec.min_score if min_score is None else float(min_score)
        if not 0.0 < score < 1.0:
            raise ValueError(f"min_score must be in (0, 1), got {min_score}")
        if tile is not None and tile < 16:
            raise ValueError(f"tile must be ≥ 16 px, got {tile}")
        if min_size < 1:
            raise ValueError(f"min_size must be ≥ 1, got {min_size}")
        self.min_score = score
        self.tile = tile
        self.min_size = min_size
        self.path = self._runner.path

    def detect_scored(self, image: Any) -> tuple[Boxes, NDArray[np.float64]]:
        """Faces scoring ≥ 0.1 (well under any useful threshold), merged over the windows by
        weighted non-maximum suppression, with their scores."""
        return self._detect(image, 0.1)

    def detect(self, image: Any) -> Boxes:
        return self._detect(image, self.min_score)[0]

    def _detect(self, image: Any, threshold: float) -> tuple[Boxes, NDArray[np.float64]]:
        from emonav.face.blazeface import tile_squares, weighted_nms

        img = as_image(image)
        rgb = (
            img if img.ndim == 3 and img.shape[2] == 3 else np.repeat(to_gray(img)[..., None], 3, 2)
        )
        h, w = rgb.shape[:2]
        boxes, scores = [], []
        for tx, ty, side in tile_squares(w, h, self.tile):
            square = np.zeros((side, side, 3), np.uint8)
            part = rgb[ty : ty + side, tx : tx + side]
            square[: part.shape[0], : part.shape[1]] = part
            b, sc = self._runner.run(square)
            keep = sc >= threshold
            boxes.append(b[keep] * side + np.array([tx, ty, tx, ty], np.float64))
            scores.append(sc[keep])
        merged, merged_scores = weighted_nms(np.concatenate(boxes), np.concatenate(scores))
        x0 = np.clip(np.round(merged[:, 0]), 0, w)
        y0 = np.clip(np.round(merged[:, 1]), 0, h)
        x1 = np.clip(np.round(merged[:, 2]), 0, w)
        y1 = np.clip(np.round(merged[:, 3]), 0, h)
        out = np.stack([x0, y0, x1 - x0, y1 - y0], axis=1).astype(np.int64)
        keep = (out[:, 2] >= self.min_size) & (out[:, 3] >= self.min_size)
        out, merged_scores = out[keep], merged_scores[keep]
        order = np.argsort(out[:, 0], kind="stable")
        return out[order], merged_scores[order]


#: Detector factories by name; `make_detector(name, **kwargs)` builds one.
DETECTORS: dict[str, Callable[..., FaceDetector]] = {
    "haar": HaarFaceDetector,
    "blazeface": BlazeFaceDetector,
}


def register_detector(name: str, factory: Callable[..., FaceDetector]) -> None:
    """Makes `factory(**kwargs)` available as `make_detector(name, **kwargs)`."""
    if not name or not name.isidentifier():
        raise ValueError(f"detector name must be an identifier, got {name!r}")
    DETECTORS[name] = factory


def make_detector(name: str = "haar", **kwargs: Any) -> FaceDetector:
    """The detector registered as `name` (see `DETECTORS`)."""
    if name not in DETECTORS:
        raise ValueError(f"unknown face detector {name!r}; known: {sorted(DETECTORS)}")
    return DETECTORS[name](**kwargs)


@dataclass(frozen=True)
class FaceDetection:
    """Faces found in one image and their expressions.

    Attributes
    ----------
    boxes : (K, 4) int64 (x, y, w, h) pixels
    emotions : FaceEmotions for the K faces (probabilities, 4-class probabilities, E_f, labels)
    image_size : (width, height) of the image [px]
    """

    boxes: Boxes
    emotions: FaceEmotions
    image_size: tuple[int, int]

    def __len__(self) -> int:
        return len(self.boxes)

    def as_records(self) -> list[dict[str, Any]]:
        """One JSON-ready dict per face: box, label, 4-class probabilities, E_f, all classes."""
        e = self.emotions
        return [
            {
                "box": [int(v) for v in self.boxes[i]],
                "label": e.labels[i],
                "probabilities4": {
                    c: float(e.probabilities4[i, j]) for j, c in enumerate(FOUR_CLASSES)
                },
                "e_f": {c: float(e.e_f[i, j]) for j, c in enumerate(EMOTION_ORDER)},
                "probabilities": {c: float(e.probabilities[i, j]) for j, c in enumerate(e.classes)},
            }
            for i in range(len(self.boxes))
        ]


def detect_emotions(
    image: Any,
    *,
    detector: FaceDetector | None = None,
    classifier: FaceClassifier | FaceEnsemble | None = None,
    margin: float = 0.1,
) -> FaceDetection:
    """Detects the faces in `image` and classifies their expressions in one batch.

    Parameters
    ----------
    image : (H, W[, C]) RGB or grayscale, uint8 or float in [0, 1]
    detector : default `HaarFaceDetector()`
    classifier : default `FaceClassifier.load("emonav")` (the shipped weights)
    margin : crop margin around each box, fraction of its side (see `crop_face`)
    """
    img = as_image(image)
    det = detector or HaarFaceDetector()
    clf = classifier or FaceClassifier.load("emonav")
    boxes = det.detect(img)
    gray = to_gray(img)
    crops = [crop_face(gray, b, margin=margin) for b in boxes]
    return FaceDetection(boxes, clf.classify(crops), (int(img.shape[1]), int(img.shape[0])))


_COLOURS = {  # RGB per label
    "happy": (40, 180, 60),
    "angry": (220, 40, 40),
    "sad": (50, 110, 230),
    "neutral": (200, 200, 200),
}


def annotate(image: Any, detection: FaceDetection) -> NDArray[np.uint8]:
    """An RGB copy of `image` with each face's box and "label p" drawn on it."""
    img = as_image(image)
    rgb = img if img.ndim == 3 and img.shape[2] == 3 else None
    if rgb is None:
        g = to_gray(img)
        rgb = np.repeat(g[:, :, None], 3, axis=2)
    out = np.ascontiguousarray(rgb.copy())
    thick = max(2, round(max(out.shape[:2]) / 300))
    scale = max(0.5, max(out.shape[:2]) / 900)
    e = detection.emotions
    for i, (x, y, w, h) in enumerate(detection.boxes.tolist()):
        label = e.labels[i]
        colour = _COLOURS.get(label, (255, 255, 0))
        cv2.rectangle(out, (x, y), (x + w, y + h), colour, thick)
        text = f"{label} {e.probabilities4[i, FOUR_CLASSES.index(label)]:.2f}"
        (tw, th), base = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, scale, thick)
        ty = y - base - 2 if y - th - base - 2 >= 0 else y + h + th + 2
        cv2.rectangle(out, (x, ty - th - 2), (x + tw + 2, ty + base), colour, -1)
        cv2.putText(out, text, (x + 1, ty), cv2.FONT_HERSHEY_SIMPLEX, scale, (0, 0, 0), thick)
    return out
