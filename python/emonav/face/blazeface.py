"""BlazeFace (Bazarevsky et al. 2019, MediaPipe's face detector), run with ai-edge-litert.

The two TFLite models come from the `mediapipe` 0.10.21 wheel (Apache-2.0), downloaded once with
pip ``--no-deps`` (mediapipe itself is never installed: it pins numpy<2, jax and protobuf<5) and
kept in the user cache by `fetch_blazeface` (`emonav face weights fetch blazeface`):

- ``short``: ``face_detection_short_range.tflite``, 128×128 input, 896 anchors (faces within ~2 m
  of a phone camera, i.e. large in the picture);
- ``full``: ``face_detection_full_range_sparse.tflite``, 192×192 input, 2304 anchors (faces up
  to ~5 m).

The anchors and the decoding are MediaPipe's (`SsdAnchorsCalculator` with fixed anchor sizes,
`TensorsToDetectionsCalculator`, weighted non-maximum suppression), written here from their
options: the image is letterboxed to a square, scaled to [−1, 1]; each anchor regresses
(Δx, Δy, w, h) in input pixels around its centre plus six key points, and a logit whose sigmoid
is the face score. Long images can be cut into overlapping square tiles (`tiles`), so a face a few
per cent of a wide frame is seen at a larger scale.
"""

from __future__ import annotations

import hashlib
import math
import shutil
import tempfile
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from emonav import io

__all__ = [
    "BLAZEFACE_MODELS",
    "MEDIAPIPE_VERSION",
    "BlazeFaceModel",
    "blazeface_paths",
    "decode_boxes",
    "fetch_blazeface",
    "ssd_anchor_centres",
    "weighted_nms",
]

MEDIAPIPE_VERSION = "0.10.21"  #: the mediapipe release whose models `fetch_blazeface` takes
#: The wheel pip is asked for (the models are the same in every platform's wheel).
_WHEEL_PLATFORM = ("--python-version", "3.11", "--platform", "manylinux_2_28_x86_64")


@dataclass(frozen=True)
class BlazeFaceModel:
    """One BlazeFace model: its file in the wheel, its SHA-256 and MediaPipe's options for it."""

    member: str  #: path inside the mediapipe wheel
    sha256: str
    input_size: int  #: square input side [px]
    strides: tuple[int, ...]  #: SsdAnchorsCalculator's strides, one per layer
    interpolated_anchor: bool  #: a second anchor per layer (interpolated_scale_aspect_ratio 1)
    min_score: float  #: MediaPipe's min_score_thresh


#: MediaPipe 0.10.21's face_detection_short_range.pbtxt and face_detection_full_range.pbtxt.
BLAZEFACE_MODELS: dict[str, BlazeFaceModel] = {
    "short": BlazeFaceModel(
        "mediapipe/modules/face_detection/face_detection_short_range.tflite",
        "bbff11cebd1eb27a1e004cae0b0e63ec8c551cbf34a4451148b4908b8db3eca8",
        128,
        (8, 16, 16, 16),
        True,
        0.5,
    ),
    "full": BlazeFaceModel(
        "mediapipe/modules/face_detection/face_detection_full_range_sparse.tflite",
        "2c3728e6da56f21e21a320433396fb06d40d9088f2247c05e5635a688d45dfe1",
        192,
        (4,),
        False,
        0.6,
    ),
}
_NMS_IOU = 0.3  # MediaPipe's min_suppression_threshold for faces
_KEYPOINTS = 6


def blazeface_paths(cache: Path | None = None) -> dict[str, Path]:
    """Where `fetch_blazeface` keeps the models: keys "short", "full", "license"."""
    from emonav.face.weights import cache_dir

    root = (cache or cache_dir()) / "blazeface"
    return {
        "short": root / "face_detection_short_range.tflite",
        "full": root / "face_detection_full_range_sparse.tflite",
        "license": root / "LICENSE",
    }


def fetch_blazeface(
    *,
    cache: Path | None = None,
    wheel: Path | None = None,
    log: Callable[[str], None] | None = None,
) -> dict[str, Path]:
    """Downloads the mediapipe 0.10.21 wheel with pip (``--no-deps``) and extracts the two
    BlazeFace models (their SHA-256 checked) and mediapipe's licence into the cache.

    Parameters
    ----------
    cache : cache folder (default `cache_dir()`); the files go to ``cache/blazeface/``
    wheel : a mediapipe wheel already on disk, used instead of downloading
    log : called with one line per step

    Returns the paths of `blazeface_paths`. RuntimeError when pip cannot download the wheel,
    ValueError when the file is not a wheel, lacks a model or a hash does not match.
    """
    from emonav.face.weights import pip_download_wheel

    say = log or (lambda _msg: None)
    paths = blazeface_paths(cache)
    with tempfile.TemporaryDirectory(prefix="emonav-blazeface-") as tmp:
        if wheel is None:
            wheel = pip_download_wheel(
                f"mediapipe=={MEDIAPIPE_VERSION}",
                "mediapipe-*.whl",
                Path(tmp),
                extra=_WHEEL_PLATFORM,
                log=say,
            )
        say(f"extracting from {Path(wheel).name}")
        if not zipfile.is_zipfile(wheel):
            raise ValueError(f"{wheel} is not a wheel (zip) file")
        staged: dict[str, bytes] = {}
        with zipfile.ZipFile(wheel) as zf:
            names = set(zf.namelist())
            for key, model in BLAZEFACE_MODELS.items():
                if model.member not in names:
                    raise ValueError(f"{wheel} lacks {model.member}: not a mediapipe wheel")
                target = Path(tmp) / f"{key}.tflite"
                with zf.open(model.member) as src, target.open("wb") as dst:
                    shutil.copyfileobj(src, dst)
                data = target.read_bytes()
                if hashlib.sha256(data).hexdigest() != model.sha256:
                    raise ValueError(
                        f"{model.member} in {wheel} does not have the SHA-256 of mediapipe "
                        f"{MEDIAPIPE_VERSION}'s"
                    )
                staged[key] = data
            lic = next((n for n in names if n.endswith(".dist-info/LICENSE")), None)
            license_text = zf.read(lic).decode("utf-8") if lic else "Apache-2.0 (mediapipe)\n"
        for key, data in staged.items():
            with io.atomic_path(paths[key]) as out:
                out.write_bytes(data)
            say(f"wrote {paths[key]}")
        io.write_text(paths["license"], license_text)
    return paths


def ssd_anchor_centres(input_size: int, strides: tuple[int, ...], interpolated: bool) -> Any:
    """(A, 2) anchor centres (x, y) in [0, 1] of MediaPipe's SsdAnchorsCalculator with
    fixed_anchor_size (every anchor 1 × 1, so only centres matter), anchor offset 0.5, one aspect
    ratio (1) and, with `interpolated`, a second anchor per layer. Consecutive layers of the same
    stride share one feature map: its cells each hold all their anchors in a row."""
    centres: list[tuple[float, float]] = []
    layer = 0
    while layer < len(strides):
        same = layer
        per_cell = 0
        while same < len(strides) and strides[same] == strides[layer]:
            per_cell += 2 if interpolated else 1
            same += 1
        side = math.ceil(input_size / strides[layer])
        for y in range(side):
            for x in range(side):
                centres += [((x + 0.5) / side, (y + 0.5) / side)] * per_cell
        layer = same
    return np.asarray(centres, np.float64)


def decode_boxes(raw: Any, anchors: Any, input_size: int) -> NDArray[np.float64]:
    """(A, 4) boxes (x_min, y_min, x_max, y_max) in [0, 1] of the square input from the model's
    (A, ≥ 4) regressors: centre = anchor + (Δx, Δy) / input_size, size = (w, h) / input_size
    (MediaPipe's TensorsToDetectionsCalculator with reverse_output_order and unit anchors)."""
    r = np.asarray(raw, np.float64)
    a = np.asarray(anchors, np.float64)
    cx = a[:, 0] + r[:, 0] / input_size
    cy = a[:, 1] + r[:, 1] / input_size
    w = r[:, 2] / input_size
    h = r[:, 3] / input_size
    return np.stack([cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2], axis=1)


def _iou(box: NDArray[np.float64], boxes: NDArray[np.float64]) -> NDArray[np.float64]:
    x0 = np.maximum(box[0], boxes[:, 0])
    y0 = np.maximum(box[1], boxes[:, 1])
    x1 = np.minimum(box[2], boxes[:, 2])
    y1 = np.minimum(box[3], boxes[:, 3])
    inter = np.clip(x1 - x0, 0, None) * np.clip(y1 - y0, 0, None)
    area = (box[2] - box[0]) * (box[3] - box[1])
    areas = (boxes[:, 2] - boxes[:, 0]) * (boxes[:, 3] - boxes[:, 1])
    union = area + areas - inter
    return np.where(union > 0, inter / np.where(union > 0, union, 1), 0.0)


def weighted_nms(
    boxes: Any, scores: Any, iou: float = _NMS_IOU
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """MediaPipe's weighted non-maximum suppression: the best remaining box takes every box that
    overlaps it by more than `iou` and becomes their score-weighted mean, with the best score.
    Returns (K, 4) boxes and (K,) scores, best first."""
    b = np.asarray(boxes, np.float64).reshape(-1, 4)
    s = np.asarray(scores, np.float64).reshape(-1)
    order = np.argsort(-s, kind="stable")
    b, s = b[order], s[order]
    out_b: list[NDArray[np.float64]] = []
    out_s: list[float] = []
    alive = np.ones(len(s), bool)
    for i in range(len(s)):
        if not alive[i]:
            continue
        group = alive & (_iou(b[i], b) > iou)
        group[i] = True
        w = s[group]
        out_b.append((b[group] * w[:, None]).sum(axis=0) / w.sum())
        out_s.append(float(s[i]))
        alive &= ~group
    return np.asarray(out_b, np.float64).reshape(-1, 4), np.asarray(out_s, np.float64)


def _interpreter(path: Path, threads: int) -> Any:
    try:
        from ai_edge_litert.interpreter import Interpreter  # type: ignore[import-untyped]
    except ImportError as exc:
        raise ImportError(
            f"the blazeface detector needs ai-edge-litert: pip install ai-edge-litert ({exc})"
        ) from None
    if not path.is_file():
        raise FileNotFoundError(
            f"BlazeFace model not found: {path}; run `emonav face weights fetch blazeface`"
        )
    try:
        interp = Interpreter(model_path=str(path), num_threads=threads)
        interp.allocate_tensors()
    except (ValueError, RuntimeError) as exc:
        raise ValueError(f"{path} is not a TFLite model: {exc}") from None
    return interp


class BlazeFaceRunner:
    """One BlazeFace model on one square input: `scores_boxes(rgb_square)`."""

    def __init__(self, model: str = "short", *, path: Path | None = None, threads: int = 1):
        if model not in BLAZEFACE_MODELS:
            raise ValueError(f"model must be one of {sorted(BLAZEFACE_MODELS)}, got {model!r}")
        if threads < 1:
            raise ValueError(f"threads must be ≥ 1, got {threads}")
        self.spec = BLAZEFACE_MODELS[model]
        self.path = path or blazeface_paths()[model]
        self._interp = _interpreter(self.path, threads)
        self._input = self._interp.get_input_details()[0]["index"]
        outs = self._interp.get_output_details()
        self._boxes = next(o["index"] for o in outs if o["shape"][-1] == 4 + 2 * _KEYPOINTS)
        self._scores = next(o["index"] for o in outs if o["shape"][-1] == 1)
        self.anchors = ssd_anchor_centres(
            self.spec.input_size, self.spec.strides, self.spec.interpolated_anchor
        )

    def run(self, square: NDArray[np.uint8]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(A, 4) boxes in [0, 1] of `square` ((S, S, 3) uint8 RGB, any S) and (A,) scores."""
        n = self.spec.input_size
        img = cv2.resize(square, (n, n), interpolation=cv2.INTER_AREA)
        x = (img.astype(np.float32) / 127.5 - 1.0)[None]
        self._interp.set_tensor(self._input, x)
        self._interp.invoke()
        raw = self._interp.get_tensor(self._boxes)[0]
        logits = self._interp.get_tensor(self._scores)[0, :, 0].astype(np.float64)
        scores = 1.0 / (1.0 + np.exp(-np.clip(logits, -100.0, 100.0)))
        return decode_boxes(raw, self.anchors, n), scores


def tile_squares(width: int, height: int, tile: int | None) -> list[tuple[int, int, int]]:
    """Square windows (x, y, side) of a width × height image: the whole image letterboxed
    ((0, 0, longer edge)), then, with `tile`, windows of that side on a grid overlapping by at
    least a quarter side, the last of each row and column flush with the image's edge."""
    windows = [(0, 0, max(width, height))]
    if tile is None or tile >= max(width, height):
        return windows
    if tile < 16:
        raise ValueError(f"tile must be ≥ 16 px, got {tile}")

    def starts(extent: int) -> list[int]:
        if extent <= tile:
            return [0]
        count = math.ceil((extent - tile) / (0.75 * tile)) + 1
        return [round(k * (extent - tile) / (count - 1)) for k in range(count)]

    return windows + [(x, y, tile) for y in starts(height) for x in starts(width)]
