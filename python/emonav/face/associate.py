"""Which tracked pedestrian a face belongs to: camera geometry on the ground plane.

A face box seen by the robot's camera gives a bearing (from the box centre's column and the
camera's intrinsics) and a range (from the box width and a typical face width). With the robot's
pose X_WR = (x, y, θ) in the world frame and the camera's mount on the robot, that places the
face on the ground plane; it is matched one to one with the nearest pedestrian track whose
bearing and range agree within tolerances.

Frames: world W and robot R are planar (x forward, y left for R, angles counter-clockwise).
The camera looks along its mount yaw with a horizontal optical axis; image u grows to the right,
so a face right of the image centre has a negative (clockwise) bearing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from emonav._validate import FloatArray, as_float_array, as_points

__all__ = [
    "CameraIntrinsics",
    "CameraMount",
    "FaceTrackAssociation",
    "associate_faces",
    "faces_per_track",
]

#: Typical width of a face box from a frontal-face detector [m] (Haar boxes span about the
#: cheekbones to the ears; adult bizygomatic breadth is 0.13–0.15 m).
FACE_WIDTH_M = 0.15


def _positive(value: float, name: str) -> float:
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{name} must be finite and > 0, got {value}")
    return v


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics [px]: focal lengths fx, fy > 0, principal point (cx, cy)."""

    fx: float
    fy: float
    cx: float
    cy: float

    def __post_init__(self) -> None:
        _positive(self.fx, "fx")
        _positive(self.fy, "fy")
        for name in ("cx", "cy"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"{name} must be finite, got {getattr(self, name)}")

    @classmethod
    def from_fov(cls, width: int, height: int, horizontal_fov: float) -> CameraIntrinsics:
        """Square pixels, centred principal point, horizontal field of view [rad] in (0, π)."""
        _positive(width, "width")
        _positive(height, "height")
        if not 0 < horizontal_fov < math.pi:
            raise ValueError(f"horizontal_fov must be in (0, π) rad, got {horizontal_fov}")
        f = (width / 2) / math.tan(horizontal_fov / 2)
        return cls(fx=f, fy=f, cx=width / 2, cy=height / 2)


@dataclass(frozen=True)
class CameraMount:
    """The camera on the robot: position (x, y) [m] in the robot frame, optical-axis yaw [rad]."""

    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0

    def __post_init__(self) -> None:
        for name in ("x", "y", "yaw"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"camera mount {name} must be finite, got {getattr(self, name)}")


@dataclass(frozen=True)
class FaceTrackAssociation:
    """Faces placed on the ground and matched to tracks.

    Attributes
    ----------
    track : (K,) int64, the track index of each face, −1 where none is within tolerance
    bearing_W : (K,) float64, direction from the camera to each face, world frame [rad]
    range_m : (K,) float64, distance camera → face from the face's size [m]
    position_W : (K, 2) float64, the face's ground-plane position, world frame [m]
    bearing_error : (K,) float64, |bearing of the matched track − face bearing| [rad] (NaN if none)
    range_error : (K,) float64, matched track's range − face range [m] (NaN if none)
    """

    track: NDArray[np.int64]
    bearing_W: FloatArray
    range_m: FloatArray
    position_W: FloatArray
    bearing_error: FloatArray
    range_error: FloatArray


def _wrap(a: FloatArray) -> FloatArray:
    """Angles into (−π, π]."""
    out: FloatArray = np.pi - np.mod(np.pi - a, 2 * np.pi)
    return out


def associate_faces(
    boxes: Any,
    tracks_W: Any,
    *,
    intrinsics: CameraIntrinsics,
    robot_pose_W: Any,
    mount: CameraMount = CameraMount(),
    face_width: float = FACE_WIDTH_M,
    bearing_tolerance: float = math.radians(6.0),
    range_tolerance: float = 0.35,
    use_range: bool = True,
) -> FaceTrackAssociation:
    """Matches face boxes to ground-plane pedestrian tracks.

    Parameters
    ----------
    boxes : (K, 4) face boxes (x, y, w, h) [px], w, h > 0
    tracks_W : (N, 2) pedestrian positions, world frame [m]
    intrinsics : the camera's pinhole intrinsics
    robot_pose_W : (x [m], y [m], θ [rad]) of the robot in the world frame
    mount : where the camera sits on the robot
    face_width : real width of a face box [m], > 0 (range = fx · face_width / w_px)
    bearing_tolerance : largest bearing difference for a match [rad], > 0 (default 6°)
    range_tolerance : largest range difference for a match, as a fraction of the face's
        range, > 0 (default 0.35: size-based range is rough)
    use_range : also match on range (False: bearing only, the nearer of two tracks in the same
        direction wins, as it hides the farther one)

    Returns
    -------
    FaceTrackAssociation. Matching is one to one and greedy on the normalised error
    (Δbearing / bearing_tolerance)² + (Δrange / (range_tolerance · range))² — with a handful of
    faces per frame this equals the optimal assignment except in contrived ties.
    """
    b, t, pose = _checked_inputs(boxes, tracks_W, robot_pose_W)
    _positive(face_width, "face_width")
    _positive(bearing_tolerance, "bearing_tolerance")
    _positive(range_tolerance, "range_tolerance")

    x_r, y_r, theta = pose
    c, s = math.cos(theta), math.sin(theta)
    cam_W = np.array([x_r + c * mount.x - s * mount.y, y_r + s * mount.x + c * mount.y])
    u = b[:, 0] + b[:, 2] / 2.0
    lateral = (u - intrinsics.cx) / intrinsics.fx  # tan of the angle right of the optical axis
    bearing_C = -np.arctan(lateral)
    depth = intrinsics.fx * face_width / b[:, 2]  # along the optical axis
    rng = depth * np.sqrt(1.0 + lateral**2)
    bearing_W = _wrap(theta + mount.yaw + bearing_C)
    pos = cam_W + rng[:, None] * np.stack([np.cos(bearing_W), np.sin(bearing_W)], axis=1)
    tolerance = (bearing_tolerance, range_tolerance if use_range else None)
    track, b_err, r_err = _match(bearing_W, rng, t - cam_W, tolerance)
    return FaceTrackAssociation(track, bearing_W, rng, pos, b_err, r_err)


def _checked_inputs(
    boxes: Any, tracks_W: Any, robot_pose_W: Any
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(boxes (K, 4), tracks (N, 2), pose (3,)) as arrays, or ValueError naming the argument."""
    b = as_float_array(boxes, "boxes")
    if b.size == 0:
        b = b.reshape(0, 4)
    if b.ndim != 2 or b.shape[1] != 4:
        raise ValueError(f"boxes must have shape (K, 4), got {b.shape}")
    if not np.isfinite(b).all() or (b[:, 2:] <= 0).any():
        raise ValueError("boxes must be finite with w, h > 0")
    t = as_float_array(tracks_W, "tracks_W")
    t = t.reshape(0, 2) if t.size == 0 else as_points(t, "tracks_W")
    pose = as_float_array(robot_pose_W, "robot_pose_W")
    if pose.shape != (3,) or not np.isfinite(pose).all():
        raise ValueError(f"robot_pose_W must be 3 finite numbers (x, y, θ), got {pose.tolist()}")
    return b, t, pose


def _match(
    bearing_W: FloatArray,
    rng: FloatArray,
    rel: FloatArray,
    tolerance: tuple[float, float | None],
) -> tuple[NDArray[np.int64], FloatArray, FloatArray]:
    """One-to-one greedy matching of K faces (bearing, range) to N tracks at `rel` from the
    camera, within (bearing tolerance, range tolerance or None for bearing only): each face's
    track (−1: none), bearing and range errors (NaN where unmatched)."""
    bearing_tolerance, range_tolerance = tolerance
    k, n = len(bearing_W), len(rel)
    track = np.full(k, -1, dtype=np.int64)
    b_err = np.full(k, np.nan)
    r_err = np.full(k, np.nan)
    if not (k and n):
        return track, b_err, r_err
    t_bearing = np.arctan2(rel[:, 1], rel[:, 0])
    t_range = np.hypot(rel[:, 0], rel[:, 1])
    db = np.abs(_wrap(t_bearing[None, :] - bearing_W[:, None]))  # (K, N)
    dr = t_range[None, :] - rng[:, None]
    ok = db <= bearing_tolerance
    cost = (db / bearing_tolerance) ** 2
    if range_tolerance is not None:
        tol = range_tolerance * rng[:, None]
        ok &= np.abs(dr) <= tol
        cost = cost + (dr / tol) ** 2
    else:
        cost = cost + 1e-9 * t_range[None, :]  # nearer track first at equal bearing
    cost = np.where(ok, cost, np.inf)
    for flat in np.argsort(cost, axis=None, kind="stable"):
        i, j = divmod(int(flat), n)
        if not np.isfinite(cost[i, j]):
            break
        if track[i] >= 0 or (track == j).any():
            continue
        track[i] = j
        b_err[i] = db[i, j]
        r_err[i] = dr[i, j]
    return track, b_err, r_err


def faces_per_track(
    association: FaceTrackAssociation, face_emotion: Any, n_tracks: int
) -> tuple[FloatArray, NDArray[np.bool_]]:
    """E_f per track, ready for `emonav.emotion.fuse`.

    Parameters
    ----------
    association : from `associate_faces` for K faces
    face_emotion : (K, 3) E_f of those faces (happy, angry, sad)
    n_tracks : N, the number of tracks

    Returns
    -------
    (E_f (N, 3) float64 with NaN rows for tracks without a face, has_face (N,) bool).
    """
    e = as_float_array(face_emotion, "face_emotion").reshape(-1, 3)
    if len(e) != len(association.track):
        raise ValueError(f"face_emotion has {len(e)} rows for {len(association.track)} faces")
    out = np.full((n_tracks, 3), np.nan)
    has = np.zeros(n_tracks, dtype=bool)
    matched = association.track >= 0
    if matched.any() and association.track.max() >= n_tracks:
        raise ValueError(f"a face is matched to track {association.track.max()} ≥ {n_tracks}")
    out[association.track[matched]] = e[matched]
    has[association.track[matched]] = True
    return out, has
