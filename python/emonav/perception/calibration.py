"""Camera calibration: the image → ground-plane homography (C++ `camera.hpp`).

Pixels are ``(u, v)``: u the column (to the right), v the row (down), origin the top-left corner
of the image. Ground points are ``(x, y)`` in metres in the calibration's world frame.

Three sources, each giving a :class:`Calibration` (the homography with its reprojection
errors): point pairs (:func:`calibrate_from_points`, ``cv::findHomography`` then a
double-precision refinement of the ground-plane error), a MOTChallenge ground truth with world
columns (:func:`calibrate_from_mot`: each box's bottom centre against its columns 8–9), or a file
(:func:`load`: the JSON that :func:`save` writes, or a plain ``H.txt`` of 9 numbers).

The JSON file (``save``/``load``)::

    {"format": "emonav-calibration-1",
     "image_to_ground": [[h00, h01, h02], [h10, h11, h12], [h20, h21, h22]],
     "rms_error_m": …, "median_error_m": …, "max_error_m": …, "rms_error_px": …,
     "points": N, "inliers": K}

``image_to_ground`` maps ``[u, v, 1]`` to homogeneous ground coordinates; unknown errors are
``null``. Only ``image_to_ground`` is required on reading.

ETH's ``H.txt`` (OpenTraj) maps pixel **(row, col)**, not ``(u, v)``, to the world: load it with
``pixel_order="row_col"``. UCY's zara ``H.txt`` expects pixels in its own shifted frame; convert
the points before use (see the data folder's README).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from emonav import _core
from emonav._validate import FloatArray, as_points
from emonav.datasets.mot import gt_ground_pairs

__all__ = ["Calibration", "calibrate_from_mot", "calibrate_from_points", "load", "save"]

Method = Literal["least_squares", "ransac"]
PixelOrder = Literal["uv", "row_col"]


@dataclass(frozen=True)
class Calibration:
    """An image → ground homography with its reprojection errors.

    homography : (3, 3) float64, pixels (u, v) → metres; rms_error_m, median_error_m,
    max_error_m : ground-plane distances between each pixel mapped to the ground and its ground
    point [m], over the inliers (NaN when unknown, e.g. loaded from an ``H.txt``); rms_error_px :
    RMS image distance between each ground point mapped to the image and its pixel [px];
    points : point pairs given; inliers : pairs kept (all, unless RANSAC).
    """

    homography: FloatArray
    rms_error_m: float
    median_error_m: float
    max_error_m: float
    rms_error_px: float
    points: int
    inliers: int

    @classmethod
    def _from_core(cls, r: _core.CalibrationResult) -> Calibration:
        return cls(
            homography=np.asarray(r.homography.matrix),
            rms_error_m=r.rms_error_m,
            median_error_m=r.median_error_m,
            max_error_m=r.max_error_m,
            rms_error_px=r.rms_error_px,
            points=r.points,
            inliers=r.inliers,
        )

    def _to_core(self) -> _core.CalibrationResult:
        r = _core.CalibrationResult()
        r.homography = self.to_core_homography()
        r.rms_error_m = self.rms_error_m
        r.median_error_m = self.median_error_m
        r.max_error_m = self.max_error_m
        r.rms_error_px = self.rms_error_px
        r.points = self.points
        r.inliers = self.inliers
        return r

    def to_core_homography(self) -> _core.Homography:
        """The C++ Homography that the tracker and `emonav.perception.track` take."""
        return _core.Homography(self.homography)

    def to_ground(self, pixels: Any) -> FloatArray:
        """(N, 2) pixels (u, v) → (N, 2) ground points [m]."""
        out: FloatArray = self.to_core_homography().to_ground(as_points(pixels, "pixels"))
        return out

    def to_image(self, ground: Any) -> FloatArray:
        """(N, 2) ground points [m] → (N, 2) pixels (u, v)."""
        out: FloatArray = self.to_core_homography().to_image(as_points(ground, "ground"))
        return out


def calibrate_from_points(
    image_px: Any,
    ground_m: Any,
    *,
    method: Method = "least_squares",
    ransac_threshold_m: float = 0.3,
) -> Calibration:
    """The homography of N ≥ 4 point pairs: `image_px` (N, 2) pixels (u, v) and `ground_m`
    (N, 2) metres.

    method : ``"least_squares"`` (every pair) or ``"ransac"`` (pairs farther than
    `ransac_threshold_m` [m] on the ground from the consensus are left out, then the rest are
    refitted). Errors are over the pairs kept. A ValueError says what is wrong: sizes that
    differ, fewer than 4 pairs, non-finite values, all points on one line.
    """
    if method not in ("least_squares", "ransac"):
        raise ValueError(f"method must be 'least_squares' or 'ransac', got {method!r}")
    px = as_points(image_px, "image_px")
    g = as_points(ground_m, "ground_m", len(px))
    p = _core.CalibrationParams()
    p.method = getattr(_core.CalibrationMethod, method)
    p.ransac_threshold_m = float(ransac_threshold_m)
    return Calibration._from_core(_core.calibrate(px, g, p))


def calibrate_from_mot(
    gt_path: str | Path,
    *,
    keep_ignored: bool = True,
    method: Method = "least_squares",
    ransac_threshold_m: float = 0.3,
) -> Calibration:
    """The homography of a MOTChallenge 2015 ground truth with world columns (a sequence folder
    or its ``gt/gt.txt``): each box's bottom centre ``(bb_left + bb_w / 2, bb_top + bb_h)``
    against its ``(x_world, y_world)`` (columns 8–9), every row.

    keep_ignored : keep the rows of flag 0 (their world positions are as good as the others');
    method, ransac_threshold_m : as :func:`calibrate_from_points`. On PETS09-S2L1 the median
    error is about 2.5 cm. Errors name the file and line (missing file, world columns of -1).
    """
    bottom, world = gt_ground_pairs(gt_path, keep_ignored=keep_ignored)
    return calibrate_from_points(
        bottom, world, method=method, ransac_threshold_m=ransac_threshold_m
    )


def load(path: str | Path, *, pixel_order: PixelOrder = "uv") -> Calibration:
    """A calibration from `path`: the JSON of :func:`save`, or a plain ``H.txt`` (9
    whitespace-separated numbers, row-major, image → ground). pixel_order : ``"uv"`` (the
    default: ``H · [u, v, 1]``) or ``"row_col"`` for an ``H.txt`` that maps ``[row, col, 1]``
    (ETH's). A ValueError names the file and the problem."""
    if pixel_order not in ("uv", "row_col"):
        raise ValueError(f"pixel_order must be 'uv' or 'row_col', got {pixel_order!r}")
    order = getattr(_core.PixelOrder, pixel_order)
    return Calibration._from_core(_core.load_calibration(str(path), order))


def save(path: str | Path, calibration: Calibration) -> None:
    """Writes `calibration` as JSON to `path` (the schema above), atomically: a reader sees the
    old file or the new one, never half of one."""
    _core.save_calibration(str(path), calibration._to_core())
