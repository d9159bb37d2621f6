"""Pepper's head camera as the face channel's source: :class:`PepperCamera` subscribes to
``ALVideoDevice`` and decodes its ALImages; :class:`CameraFaces` turns each frame into the
``faces`` of :meth:`Navigator.step` (face detection → the 4-class classifier → association with
the overhead tracks by bearing and size, from the image's own angles and the head's pose)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from emonav.naoqi.camera import (
    K_VGA,
    LAYERS,
    RESOLUTIONS,
    RGB_SPACE,
    TOP_CAMERA,
    CameraPose,
    decode,
)
from emonav.navigation import RobotState
from emonav.robot_link.link import RobotLinkError, _positive
from emonav.robot_link.pepper import is_qi_proxy


@dataclass(frozen=True)
class CameraFrame:
    """One decoded ALImage: image (H, W, 3) uint8 RGB; time [s, Unix] the robot stamped it;
    camera index; the horizontal and vertical fields of view [rad] from its edge angles."""

    image: np.ndarray
    time: float
    camera: int
    fov: tuple[float, float]

    def intrinsics(self) -> Any:
        """The pinhole intrinsics (emonav.face.CameraIntrinsics) from the image's angles."""
        from emonav.face import CameraIntrinsics

        h, w = self.image.shape[:2]
        fx = (w / 2) / math.tan(self.fov[0] / 2)
        fy = (h / 2) / math.tan(self.fov[1] / 2)
        return CameraIntrinsics(fx=fx, fy=fy, cx=w / 2, cy=h / 2)


def parse_alimage(value: Any) -> CameraFrame:
    """A CameraFrame from ALVideoDevice.getImageRemote's 12 fields ``[width, height, layers,
    colorspace, seconds, microseconds, buffer, camera, left, top, right, bottom]``; ValueError
    naming what is wrong otherwise."""
    if not isinstance(value, list | tuple) or len(value) != 12:
        got = len(value) if isinstance(value, list | tuple) else type(value).__name__
        raise ValueError(f"getImageRemote returned {got}, not the 12 fields of an ALImage")
    w, h, layers, space, sec, usec, buffer, cam, left, top, right, bottom = value
    if not isinstance(buffer, bytes | bytearray | memoryview):
        raise ValueError(
            f"ALImage buffer is a {type(buffer).__name__}, not raw bytes (served in an untyped "
            "slot? it must be a raw buffer, signature (iiiiiiriffff))"
        )
    image = decode(bytes(buffer), int(w), int(h), int(layers), int(space))
    angles = [float(a) for a in (left, top, right, bottom)]
    if (
        not all(math.isfinite(a) for a in angles)
        or angles[0] <= angles[2]
        or angles[1] <= angles[3]
    ):
        raise ValueError(f"ALImage angles (left, top, right, bottom) are not an image's: {angles}")
    return CameraFrame(
        image,
        float(sec) + float(usec) * 1e-6,
        int(cam),
        (angles[0] - angles[2], angles[1] - angles[3]),
    )


class PepperCamera:
    """A subscription to one of Pepper's cameras through ``ALVideoDevice`` of a qi session.

    camera : 0 top (the face camera), 1 bottom; resolution : NAOqi's index (2: 640×480);
    colorspace : 11 RGB, 13 BGR, 10 YUV, 9 YUV422, 0 luma only; fps : 1–30; pose : where the
    camera sits on the robot (head straight); call_timeout : longest wait for a frame [s].
    ``read()`` → :class:`CameraFrame`; ``close()`` unsubscribes (a context manager too).
    """

    def __init__(
        self,
        session: Any,
        *,
        name: str = "emonav",
        camera: int = TOP_CAMERA,
        resolution: int = K_VGA,
        colorspace: int = RGB_SPACE,
        fps: int = 10,
        pose: CameraPose | None = None,
        call_timeout: float = 1.0,
    ) -> None:
        if resolution not in RESOLUTIONS:
            raise ValueError(f"resolution must be one of {sorted(RESOLUTIONS)}, got {resolution}")
        if colorspace not in LAYERS:
            raise ValueError(f"colorspace must be one of {sorted(LAYERS)}, got {colorspace}")
        if not (isinstance(fps, int) and 1 <= fps <= 30):
            raise ValueError(f"fps must be an int in [1, 30], got {fps!r}")
        self.pose = pose if pose is not None else CameraPose()
        self._timeout_ms = max(1, round(_positive(call_timeout, "call_timeout") * 1000))
        try:
            self._video = session.service("ALVideoDevice")
        except Exception as exc:
            raise RobotLinkError(f"NAOqi has no ALVideoDevice service: {exc!r}") from exc
        self._timed = is_qi_proxy(self._video)
        self.handle = str(self._call("subscribeCamera", name, camera, resolution, colorspace, fps))
        self._open = True

    def _call(self, method: str, *args: Any) -> Any:
        fn = getattr(self._video, method)
        if not self._timed:
            return fn(*args)
        try:
            return fn(*args, _async=True).value(self._timeout_ms)
        except RuntimeError as exc:
            if "timeout" in str(exc).lower():
                raise TimeoutError(
                    f"ALVideoDevice.{method} did not answer within {self._timeout_ms} ms"
                ) from None
            raise

    def read(self) -> CameraFrame:
        """The latest frame, decoded to RGB."""
        if not self._open:
            raise RobotLinkError("the PepperCamera is closed")
        frame = parse_alimage(self._call("getImageRemote", self.handle))
        self._call("releaseImage", self.handle)
        return frame

    def close(self) -> None:
        if self._open:
            self._open = False
            try:
                self._call("unsubscribe", self.handle)
            except Exception:  # the robot may be gone: nothing left to free
                pass

    def __enter__(self) -> PepperCamera:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class CameraFaces:
    """The robot camera's faces for :meth:`Navigator.step`: each call reads a frame, detects
    and classifies its faces (emonav.face.detect_emotions with `detector` and `classifier`,
    default Haar with a 1.2 pyramid step and the shipped 4-class weights) and matches them to
    the tracks by bearing and size (emonav.face.associate_faces with the frame's intrinsics and
    the head's pose on the robot). Returns {track id: E_f = (happy, angry, sad)} of this frame
    alone; ``last`` keeps the last detection. The loop smooths them over time per track with
    ``LoopOptions.face_smoother`` (emonav.face.FaceSmoother; ``emonav run --face-half-life``)."""

    def __init__(
        self,
        camera: PepperCamera,
        *,
        classifier: Any = None,
        detector: Any = None,
        bearing_tolerance: float = math.radians(6.0),
        use_range: bool = True,
    ) -> None:
        from emonav import face

        self.camera = camera
        self._face = face
        self._classifier = (
            classifier if classifier is not None else face.FaceClassifier.load("emonav")
        )
        # A coarser pyramid than the detector's default (1.2, not 1.1): half the time on a
        # 640×480 frame (57 → 30 ms measured on the loaded development machine), still finding
        # faces of 30 px and more (about 3 m away on Pepper's top camera).
        self._detector = (
            detector if detector is not None else face.HaarFaceDetector(scale_factor=1.2)
        )
        self._bearing_tolerance = bearing_tolerance
        self._use_range = use_range
        self.last: Any = None
        self.last_association: Any = None

    def __call__(
        self, state: RobotState, ids: Any, positions: Any
    ) -> dict[int, tuple[float, float, float]]:
        frame = self.camera.read()
        found = self._face.detect_emotions(
            frame.image, detector=self._detector, classifier=self._classifier
        )
        self.last = found
        i = np.asarray(ids, dtype=np.int64).reshape(-1)
        p = np.asarray(positions, dtype=np.float64).reshape(-1, 2)
        if len(found) == 0 or len(i) == 0:
            self.last_association = None
            return {}
        pose = self.camera.pose
        assoc = self._face.associate_faces(
            found.boxes,
            p,
            intrinsics=frame.intrinsics(),
            robot_pose_W=(state.position[0], state.position[1], state.heading),
            mount=self._face.CameraMount(x=pose.x, y=pose.y, yaw=pose.yaw),
            bearing_tolerance=self._bearing_tolerance,
            use_range=self._use_range,
        )
        self.last_association = assoc
        out: dict[int, tuple[float, float, float]] = {}
        for k, track in enumerate(assoc.track.tolist()):
            if track >= 0:
                e = found.emotions.e_f[k]
                out[int(i[track])] = (float(e[0]), float(e[1]), float(e[2]))
        return out


__all__ = ["CameraFaces", "CameraFrame", "PepperCamera", "parse_alimage"]
