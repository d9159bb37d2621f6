"""Pepper's head camera in the emulator, and NAOqi's image format both sides share.

ALVideoDevice's constants (NAOqi 2.5 "ALVideoDevice"): cameras kTopCamera 0, kBottomCamera 1;
resolutions kQQQQVGA 8 (40×30), kQQQVGA 7 (80×60), kQQVGA 0 (160×120), kQVGA 1 (320×240),
kVGA 2 (640×480), k4VGA 3 (1280×960); colour spaces kYuvColorSpace 0 (luma only, 1 layer),
kYUV422ColorSpace 9 (Y0 U Y1 V per pixel pair, 2 layers), kYUVColorSpace 10, kRGBColorSpace 11,
kBGRColorSpace 13 (3 layers). An ALImage is the 12 fields ``[width, height, layers, colorspace,
seconds, microseconds, buffer, camera, left, top, right, bottom]``, the last four the image's
edge angles [rad] (left and top positive). YUV here is full-range BT.601 (JPEG's YCbCr).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

TOP_CAMERA, BOTTOM_CAMERA = 0, 1
RESOLUTIONS: dict[int, tuple[int, int]] = {
    8: (40, 30),
    7: (80, 60),
    0: (160, 120),
    1: (320, 240),
    2: (640, 480),
    3: (1280, 960),
}
K_VGA = 2
Y_SPACE, YUV422_SPACE, YUV_SPACE, RGB_SPACE, BGR_SPACE = 0, 9, 10, 11, 13
LAYERS: dict[int, int] = {Y_SPACE: 1, YUV422_SPACE: 2, YUV_SPACE: 3, RGB_SPACE: 3, BGR_SPACE: 3}
#: Pepper's top (forehead) camera: 56.3° × 43.7° field of view (NAOqi's "Pepper - 2D cameras").
TOP_CAMERA_FOV = (math.radians(56.3), math.radians(43.7))

Image = NDArray[np.uint8]


def _rgb_to_yuv(rgb: Image) -> NDArray[np.float64]:
    r, g, b = (rgb[..., i].astype(np.float64) for i in range(3))
    y = 0.299 * r + 0.587 * g + 0.114 * b
    u = 128.0 - 0.168736 * r - 0.331264 * g + 0.5 * b
    v = 128.0 + 0.5 * r - 0.418688 * g - 0.081312 * b
    return np.stack([y, u, v], axis=-1)


def _yuv_to_rgb(yuv: NDArray[np.float64]) -> Image:
    y, u, v = yuv[..., 0], yuv[..., 1] - 128.0, yuv[..., 2] - 128.0
    rgb = np.stack([y + 1.402 * v, y - 0.344136 * u - 0.714136 * v, y + 1.772 * u], axis=-1)
    return np.clip(np.rint(rgb), 0, 255).astype(np.uint8)


def encode(rgb: Image, colorspace: int) -> tuple[bytes, int]:
    """(buffer, layers) of an (H, W, 3) uint8 RGB image in a NAOqi colour space."""
    if colorspace not in LAYERS:
        raise ValueError(f"colour space {colorspace} is not one of {sorted(LAYERS)}")
    if colorspace == RGB_SPACE:
        out: NDArray[Any] = rgb
    elif colorspace == BGR_SPACE:
        out = rgb[..., ::-1]
    else:
        yuv = _rgb_to_yuv(rgb)
        if colorspace == Y_SPACE:
            out = yuv[..., 0]
        elif colorspace == YUV_SPACE:
            out = yuv
        else:  # YUV422: the pair's mean chroma, Y0 U Y1 V
            if rgb.shape[1] % 2:
                raise ValueError(f"YUV422 needs an even width, got {rgb.shape[1]}")
            pair = yuv.reshape(yuv.shape[0], -1, 2, 3)
            chroma = pair[..., 1:].mean(axis=2)
            out = np.stack(
                [pair[..., 0, 0], chroma[..., 0], pair[..., 1, 0], chroma[..., 1]], axis=-1
            )
        out = np.clip(np.rint(out), 0, 255).astype(np.uint8)
    return np.ascontiguousarray(out).tobytes(), LAYERS[colorspace]


def decode(
    buffer: bytes | bytearray, width: int, height: int, layers: int, colorspace: int
) -> Image:
    """The (H, W, 3) uint8 RGB image of an ALImage's buffer. Raises ValueError when the buffer's
    size or layer count does not match the colour space."""
    if colorspace not in LAYERS:
        raise ValueError(f"colour space {colorspace} is not one of {sorted(LAYERS)}")
    if layers != LAYERS[colorspace]:
        raise ValueError(f"colour space {colorspace} has {LAYERS[colorspace]} layers, got {layers}")
    if not (width > 0 and height > 0) or len(buffer) != width * height * layers:
        raise ValueError(
            f"buffer of {len(buffer)} bytes for a {width}×{height}×{layers} image "
            f"({width * height * layers} bytes)"
        )
    a = np.frombuffer(bytes(buffer), dtype=np.uint8)
    if colorspace == RGB_SPACE:
        return a.reshape(height, width, 3).copy()
    if colorspace == BGR_SPACE:
        return a.reshape(height, width, 3)[..., ::-1].copy()
    if colorspace == Y_SPACE:
        g = a.reshape(height, width)
        return np.repeat(g[..., None], 3, axis=2)
    if colorspace == YUV_SPACE:
        return _yuv_to_rgb(a.reshape(height, width, 3).astype(np.float64))
    q = a.reshape(height, width // 2, 4).astype(np.float64)  # Y0 U Y1 V
    yuv = np.empty((height, width // 2, 2, 3))
    yuv[..., 0, 0], yuv[..., 1, 0] = q[..., 0], q[..., 2]
    yuv[..., :, 1] = q[..., 1:2]
    yuv[..., :, 2] = q[..., 3:4]
    return _yuv_to_rgb(yuv.reshape(height, width, 3))


@dataclass(frozen=True)
class CameraPose:
    """The head camera on the robot, head straight: position in R [m], height above the
    ground [m], optical-axis yaw [rad] (Pepper's forehead camera: about 5 cm ahead of the base
    centre, 1.15 m up)."""

    x: float = 0.05
    y: float = 0.0
    height: float = 1.15
    yaw: float = 0.0


class HeadCamera:
    """Renders what Pepper's top camera sees: each person of the crowd as a body and a face
    photo (from `faces`, one per person by id) placed by the pinhole model at their
    ground-plane position, nearest last; or, with `video`, the frames of a video file (looped,
    at its frame rate, whatever the crowd).

    faces : RGB uint8 face photos, (h, w, 3) each, cropped round one face
    face_height : height of a face's centre above the ground [m]; photo_width : the real width
    a photo spans at the person [m]
    """

    def __init__(
        self,
        *,
        faces: Sequence[Image] = (),
        video: str | Path | None = None,
        pose: CameraPose = CameraPose(),
        fov: tuple[float, float] = TOP_CAMERA_FOV,
        face_height: float = 1.6,
        photo_width: float = 0.24,
        size: tuple[int, int] = (640, 480),
    ) -> None:
        self.pose = pose
        self.fov = fov
        self.size = size
        w, h = size
        self.fx = (w / 2) / math.tan(fov[0] / 2)
        self.fy = (h / 2) / math.tan(fov[1] / 2)
        self._faces = [np.ascontiguousarray(f, dtype=np.uint8) for f in faces]
        for i, f in enumerate(self._faces):
            if f.ndim != 3 or f.shape[2] != 3:
                raise ValueError(f"faces[{i}] must be an (h, w, 3) RGB image, got {f.shape}")
        self._face_height = face_height
        self._photo_width = photo_width
        yy = np.linspace(150, 90, h)[:, None, None]
        self._background = np.broadcast_to(yy, (h, w, 3)).astype(np.uint8).copy()
        self._video: Any = None
        if video is not None:
            import cv2

            cap = cv2.VideoCapture(str(video))
            if not cap.isOpened():
                raise FileNotFoundError(f"{video}: not a readable video")
            self._video = cap
            self._video_fps = cap.get(cv2.CAP_PROP_FPS) or 25.0
            self._video_t0 = time.monotonic()
            self._video_frame = -1
            self._video_last = self._background

    def render(self, robot_pose_W: tuple[float, float, float], ids: Any, people_W: Any) -> Image:
        """The (480, 640, 3) RGB frame for the robot at (x, y, θ) and people (N, 2) in W."""
        if self._video is not None:
            return self._video_image()
        import cv2

        img = self._background.copy()
        w, h = self.size
        x, y, th = robot_pose_W
        c, s = math.cos(th), math.sin(th)
        cam = (x + c * self.pose.x - s * self.pose.y, y + s * self.pose.x + c * self.pose.y)
        yaw = th + self.pose.yaw
        p = np.asarray(people_W, dtype=np.float64).reshape(-1, 2)
        rel = p - np.asarray(cam)
        depth = rel[:, 0] * math.cos(yaw) + rel[:, 1] * math.sin(yaw)
        lateral = -rel[:, 0] * math.sin(yaw) + rel[:, 1] * math.cos(yaw)
        ids_list = [int(i) for i in np.asarray(ids).reshape(-1)]
        for k in np.argsort(-depth):
            d = float(depth[k])
            if d < 0.5:
                continue
            u = w / 2 - self.fx * float(lateral[k]) / d
            v = h / 2 + self.fy * (self.pose.height - self._face_height) / d
            body_w = self.fx * 0.45 / d
            top = round(v + self.fx * 0.12 / d)
            cv2.rectangle(
                img, (round(u - body_w / 2), top), (round(u + body_w / 2), h), (60, 60, 70), -1
            )
            if not self._faces:
                cv2.circle(
                    img, (round(u), round(v)), max(1, round(self.fx * 0.09 / d)), (120, 100, 90), -1
                )
                continue
            photo = self._faces[ids_list[k] % len(self._faces)]
            pw = max(2, round(self.fx * self._photo_width / d))
            ph = max(2, round(pw * photo.shape[0] / photo.shape[1]))
            x0, y0 = round(u - pw / 2), round(v - ph / 2)
            if x0 >= w or y0 >= h or x0 + pw <= 0 or y0 + ph <= 0:
                continue
            scaled = cv2.resize(photo, (pw, ph), interpolation=cv2.INTER_AREA)
            sx, sy = max(0, -x0), max(0, -y0)
            ex, ey = min(pw, w - x0), min(ph, h - y0)
            img[y0 + sy : y0 + ey, x0 + sx : x0 + ex] = scaled[sy:ey, sx:ex]
        return img

    def _video_image(self) -> Image:
        import cv2

        want = int((time.monotonic() - self._video_t0) * self._video_fps)
        while self._video_frame < want:
            ok, frame = self._video.read()
            if not ok:  # loop
                self._video.set(cv2.CAP_PROP_POS_FRAMES, 0)
                ok, frame = self._video.read()
                if not ok:
                    break
            self._video_frame += 1
            self._video_last = cv2.resize(
                cv2.cvtColor(frame, cv2.COLOR_BGR2RGB), self.size, interpolation=cv2.INTER_AREA
            )
        return self._video_last


def read_faces(folder: str | Path) -> list[Image]:
    """The face photos of a folder (.png, .jpg, .jpeg, .bmp), sorted by name, as RGB."""
    from emonav.face.preprocess import read_image

    d = Path(folder)
    if not d.is_dir():
        raise FileNotFoundError(f"--faces {d}: no such folder of face photos")
    paths = sorted(p for p in d.iterdir() if p.suffix.lower() in (".png", ".jpg", ".jpeg", ".bmp"))
    if not paths:
        raise ValueError(f"--faces {d}: no .png/.jpg/.bmp photos in it")
    out = []
    for p in paths:
        img = np.asarray(read_image(p))
        if img.ndim == 2:
            img = np.repeat(img[..., None], 3, axis=2)
        out.append(np.ascontiguousarray(img[..., :3], dtype=np.uint8))
    return out


__all__ = [
    "BGR_SPACE",
    "BOTTOM_CAMERA",
    "K_VGA",
    "LAYERS",
    "RESOLUTIONS",
    "RGB_SPACE",
    "TOP_CAMERA",
    "TOP_CAMERA_FOV",
    "YUV422_SPACE",
    "YUV_SPACE",
    "Y_SPACE",
    "CameraPose",
    "HeadCamera",
    "decode",
    "encode",
    "read_faces",
]
