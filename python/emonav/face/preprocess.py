"""From an image to the CNN's input: read, grayscale, crop a face box, resize to 64×64, scale.

Images are NumPy arrays, (H, W) grayscale or (H, W, 3) RGB or (H, W, 4) RGBA, either uint8
(0–255) or floating point in [0, 1]. Face boxes are (x, y, w, h) in pixels, x to the right and y
down from the top-left corner, as OpenCV's detectors return them. Every function raises
ValueError that says what is wrong with the input (empty, wrong dtype, wrong shape, a box
outside the image, a file that is not an image).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from emonav.face.model import INPUT_SIZE

__all__ = [
    "as_image",
    "crop_face",
    "preprocess",
    "read_image",
    "to_gray",
]

U8 = NDArray[np.uint8]


#: The largest image the face channel takes [pixels]: 40 megapixels (a 8000 × 5000 photo);
#: beyond, detection takes minutes and gigabytes (the camera gives 0.3 to 2 megapixels).
MAX_IMAGE_PIXELS = 40_000_000


def check_image_size(width: int, height: int, name: str = "image") -> None:
    """ValueError naming `name` when width × height exceeds MAX_IMAGE_PIXELS."""
    if width * height > MAX_IMAGE_PIXELS:
        raise ValueError(
            f"{name} is {width} x {height} = {width * height / 1e6:.0f} megapixels, more than "
            f"{MAX_IMAGE_PIXELS / 1e6:.0f}: downscale it first"
        )


def _check_file_size(p: Path) -> None:
    """The image's size from its header (nothing decoded yet), checked; undecodable headers
    are left to OpenCV's own error."""
    try:
        from PIL import Image
    except ImportError:  # pragma: no cover - Pillow comes with matplotlib
        return
    try:
        with Image.open(p) as im:
            width, height = im.size
    except Image.DecompressionBombError as exc:  # beyond twice Pillow's own limit
        raise ValueError(f"{p}: {exc}") from None
    except Exception:  # not an image Pillow knows: OpenCV decides below
        return
    check_image_size(width, height, str(p))


def as_image(image: Any, name: str = "image") -> U8:
    """`image` checked and converted to uint8: (H, W), (H, W, 3) RGB or (H, W, 4) RGBA.

    Accepts uint8, or floating point in [0, 1] (scaled by 255 and rounded). Anything else (bool,
    other integer types, NaN, an empty array, a wrong shape) raises ValueError naming `name`.
    """
    if isinstance(image, (str, os.PathLike)):
        raise ValueError(f"{name} must be an array; to read a file use read_image({str(image)!r})")
    arr = np.asarray(image)
    if arr.dtype == object:
        raise ValueError(f"{name} must be a numeric array, got {type(image).__name__}")
    if arr.size == 0:
        raise ValueError(f"{name} is empty: shape {arr.shape}")
    if not (arr.ndim == 2 or (arr.ndim == 3 and arr.shape[2] in (1, 3, 4))):
        raise ValueError(f"{name} must have shape (H, W), (H, W, 3) or (H, W, 4), got {arr.shape}")
    check_image_size(arr.shape[1], arr.shape[0], name)
    if arr.dtype == np.uint8:
        return arr
    if np.issubdtype(arr.dtype, np.floating):
        if not np.isfinite(arr).all():
            raise ValueError(f"{name} has NaN or infinite pixels")
        lo, hi = float(arr.min()), float(arr.max())
        if lo < 0.0 or hi > 1.0:
            raise ValueError(f"a floating-point {name} must lie in [0, 1], got [{lo:g}, {hi:g}]")
        return np.rint(arr * 255.0).astype(np.uint8)
    raise ValueError(f"{name} must be uint8 (0–255) or floating point in [0, 1], got {arr.dtype}")


def to_gray(image: Any) -> U8:
    """(H, W) uint8 grayscale; colour is converted with ITU-R BT.601 weights (OpenCV's)."""
    img = as_image(image)
    if img.ndim == 2:
        return img
    if img.shape[2] == 1:
        return np.ascontiguousarray(img[:, :, 0])
    code = cv2.COLOR_RGB2GRAY if img.shape[2] == 3 else cv2.COLOR_RGBA2GRAY
    return np.asarray(cv2.cvtColor(np.ascontiguousarray(img), code), dtype=np.uint8)


def read_image(path: str | os.PathLike[str]) -> U8:
    """Reads an image file as (H, W, 3) RGB uint8 (grayscale files are expanded to RGB).

    Raises FileNotFoundError for a missing file and ValueError for one OpenCV cannot decode.
    """
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"image file not found: {p}")
    _check_file_size(p)
    data = np.fromfile(p, dtype=np.uint8)
    bgr = cv2.imdecode(data, cv2.IMREAD_COLOR) if data.size else None
    if bgr is None:
        raise ValueError(f"{p} is not an image that OpenCV can read (PNG, JPEG, BMP, TIFF, …)")
    return np.asarray(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), dtype=np.uint8)


def read_gray(path: str | os.PathLike[str]) -> U8:
    """Reads an image file as (H, W) grayscale uint8; errors as `read_image`."""
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"image file not found: {p}")
    _check_file_size(p)
    data = np.fromfile(p, dtype=np.uint8)
    gray = cv2.imdecode(data, cv2.IMREAD_GRAYSCALE) if data.size else None
    if gray is None:
        raise ValueError(f"{p} is not an image that OpenCV can read (PNG, JPEG, BMP, TIFF, …)")
    return np.asarray(gray, dtype=np.uint8)


def _as_box(box: Any, name: str) -> tuple[int, int, int, int]:
    try:
        b = np.asarray(box, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be (x, y, w, h) numbers, got {box!r}") from None
    if b.shape != (4,) or not np.isfinite(b).all():
        raise ValueError(f"{name} must be 4 finite numbers (x, y, w, h), got {np.asarray(box)}")
    x, y, w, h = (round(float(v)) for v in b)
    return x, y, w, h


def crop_face(image: Any, box: Any, *, margin: float = 0.1) -> U8:
    """The grayscale face crop for a box: squared, enlarged, padded where it leaves the image.

    Parameters
    ----------
    image : (H, W[, C]) image (see `as_image`); converted to grayscale
    box : (x, y, w, h) pixels, w and h > 0
    margin : fraction of the box side added on every side, ≥ 0 (0.1: a 100-px box becomes a
        120-px crop, about the framing of FER-2013's faces)

    Returns
    -------
    (S, S) uint8, S = round(max(w, h) · (1 + 2·margin)); pixels outside the image repeat the
    nearest edge pixel. A box with no pixels, or one that misses the image, raises ValueError.
    """
    gray = to_gray(image)
    if not (np.isfinite(margin) and margin >= 0):
        raise ValueError(f"margin must be finite and ≥ 0, got {margin}")
    x, y, w, h = _as_box(box, "box")
    if w <= 0 or h <= 0:
        raise ValueError(f"face box {(x, y, w, h)} has no pixels (w and h must be > 0)")
    height, width = gray.shape
    if x >= width or y >= height or x + w <= 0 or y + h <= 0:
        raise ValueError(f"face box {(x, y, w, h)} lies outside the {width}×{height} image")
    side = max(1, round(max(w, h) * (1.0 + 2.0 * margin)))
    x0 = round(x + w / 2 - side / 2)
    y0 = round(y + h / 2 - side / 2)
    x1, y1 = x0 + side, y0 + side
    pad = max(0, -x0, -y0, x1 - width, y1 - height)
    if pad:
        border = cv2.copyMakeBorder(gray, pad, pad, pad, pad, cv2.BORDER_REPLICATE)
        gray = np.asarray(border, dtype=np.uint8)
        x0, y0, x1, y1 = x0 + pad, y0 + pad, x1 + pad, y1 + pad
    return np.ascontiguousarray(gray[y0:y1, x0:x1])


def resize_face(face: U8, size: int = INPUT_SIZE) -> U8:
    """(size, size) uint8: area averaging when shrinking, bilinear when enlarging."""
    h, w = face.shape
    interp = cv2.INTER_AREA if min(h, w) > size else cv2.INTER_LINEAR
    return np.asarray(cv2.resize(face, (size, size), interpolation=interp), dtype=np.uint8)


def preprocess(faces: Any) -> NDArray[np.float32]:
    """The network input for a batch of face crops.

    Parameters
    ----------
    faces : a sequence of N face crops, each (h, w) grayscale or colour (any size, see
        `as_image`), or an (N, h, w) uint8 array

    Returns
    -------
    (N, 1, 64, 64) float32 in [−1, 1]: grayscale, resized to 64×64, x / 127.5 − 1.
    An empty batch gives (0, 1, 64, 64); a crop with no pixels raises ValueError naming it.
    """
    if isinstance(faces, np.ndarray) and faces.ndim == 3 and faces.dtype == np.uint8:
        items: Sequence[Any] = list(faces)
    elif isinstance(faces, np.ndarray) and faces.ndim == 2:
        raise ValueError(
            f"faces must be a batch: a sequence of crops or (N, h, w), got one {faces.shape} "
            "image (wrap it in a list)"
        )
    else:
        items = list(faces)
    out = np.empty((len(items), 1, INPUT_SIZE, INPUT_SIZE), dtype=np.float32)
    for i, face in enumerate(items):
        arr = np.asarray(face)
        if arr.size == 0:
            raise ValueError(f"face crop {i} has no pixels: shape {arr.shape}")
        gray = to_gray(as_image(arr, f"face crop {i}"))
        out[i, 0] = resize_face(gray)
    out *= np.float32(1.0 / 127.5)
    out -= np.float32(1.0)
    return out
