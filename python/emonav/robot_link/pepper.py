"""Pepper over NAOqi: :class:`PepperLink` drives SoftBank Pepper's omnidirectional base through
the ``ALMotion`` service of a ``qi`` session; :func:`connect` opens one from a URL (the ``qi``
package, NAOqi's Python SDK, is imported only then)."""

from __future__ import annotations

import importlib
import math
import sys
import time
from collections.abc import Sequence
from typing import Any, Protocol

from emonav.navigation import RobotState, robot_state
from emonav.robot_link.link import (
    Clock,
    RobotLink,
    RobotLinkError,
    _number,
    _positive,
    _rotate,
    _wrap_angle,
)


class QiSession(Protocol):
    """What :class:`PepperLink` uses of a ``qi.Session``: ``service(name)``."""

    def service(self, name: str) -> Any: ...


#: Pepper's default walk limits in NAOqi's "Move config" (Locomotion control page): MaxVelXY
#: 0.35 m/s and MaxVelTheta 1.0 rad/s. ALMotion saturates ``move`` to these itself; clamping
#: here too makes ``last_command`` say what the robot was actually asked to do.
PEPPER_MAX_SPEED = 0.35
PEPPER_MAX_YAW_RATE = 1.0


def is_qi_proxy(obj: Any) -> bool:
    """`obj` is a remote qi object (its calls take ``_async=True`` and return a qi.Future)."""
    qi = sys.modules.get("qi")
    core = getattr(qi, "qi_python", None)
    return core is not None and isinstance(obj, core.Object)


class PepperLink(RobotLink):
    """SoftBank Pepper's omnidirectional base through NAOqi's ``ALMotion`` service.

    NAOqi's locomotion control offers ``ALMotion.move(x, y, theta)`` — the instantaneous
    velocity in SI units (m/s, m/s, rad/s) in FRAME_ROBOT, "typically used to control the walk
    from a loop, with external input" — and ``moveToward``, the same normalised to [−1, 1],
    meant for joysticks (doc.aldebaran.com/2-5/naoqi/motion/control-walk.html). This link uses
    ``move``, so the planner's m/s reach the base unscaled, clamped to ``max_speed`` (default
    0.35 m/s, Pepper's default MaxVelXY) and ``max_yaw_rate`` (1.0 rad/s, MaxVelTheta) — check
    them against your NAOqi version's Move config. A ``move`` keeps the robot going until the
    next call or ``stopMove()``, which is why the watchdog matters. Note ALMotion refuses
    locomotion while Pepper's charging hatch is open, and its own safety reflexes may slow the
    base near obstacles.

    State: ``getRobotPosition(use_sensors)`` → [x, y, θ] in the odometry frame O, and
    ``getRobotVelocity()`` → [vx, vy, wz] in FRAME_ROBOT. ``odometry_pose`` = (x, y, θ), the pose
    of O in the tracker's world frame W [m, m, rad], registers the two (identity by default:
    start the robot where W's origin is, facing +x, or measure it).

    Every robot call over a ``qi`` session waits at most ``call_timeout`` [s] for its answer
    (``wakeUp``/``moveInit``: ``wake_timeout``): a call that does not answer in time raises
    TimeoutError inside the link, which latches and stops the robot; the watchdog thread sends
    its ``stopMove`` beside a call in flight (qi serves concurrent calls), so a hung read never
    keeps the base moving past ``command_timeout``.

    Parameters
    ----------
    session : a connected ``qi.Session`` (or anything with ``service("ALMotion")``)
    wake_up : call ``wakeUp()`` and ``moveInit()`` first
    use_sensors : passed to ``getRobotPosition`` (True: the measured odometry)
    call_timeout : longest wait for one ALMotion call's answer [s], > 0 (qi sessions only)
    wake_timeout : the same for ``wakeUp`` and ``moveInit`` [s], > 0
    command_timeout, max_speed, max_yaw_rate, clock : see :class:`RobotLink`
    """

    def __init__(
        self,
        session: QiSession,
        *,
        odometry_pose: Sequence[float] = (0.0, 0.0, 0.0),
        wake_up: bool = True,
        use_sensors: bool = True,
        command_timeout: float = 0.3,
        max_speed: float = PEPPER_MAX_SPEED,
        max_yaw_rate: float = PEPPER_MAX_YAW_RATE,
        call_timeout: float = 0.2,
        wake_timeout: float = 30.0,
        clock: Clock = time.monotonic,
        _owned_session: Any = None,
    ) -> None:
        super().__init__(
            command_timeout=command_timeout,
            max_speed=max_speed,
            max_yaw_rate=max_yaw_rate,
            clock=clock,
        )
        pose = [_number(v, "odometry_pose") for v in odometry_pose]
        if len(pose) != 3 or not all(math.isfinite(v) for v in pose):
            raise ValueError(f"odometry_pose must be 3 finite numbers (x, y, θ), got {pose}")
        self._X_WO = (pose[0], pose[1], pose[2])
        self._use_sensors = bool(use_sensors)
        self._call_timeout = _positive(call_timeout, "call_timeout")
        wake_s = _positive(wake_timeout, "wake_timeout")
        self._session = _owned_session
        try:
            self._motion = session.service("ALMotion")
        except Exception as exc:
            raise RobotLinkError(f"NAOqi has no ALMotion service: {exc!r}") from exc
        # A qi proxy answers `_async=True` with a future, waited on with a timeout; anything
        # else (a plain object standing in for the service) is called directly.
        self._timed = is_qi_proxy(self._motion)
        if wake_up:
            try:
                self._call("wakeUp", timeout=wake_s)
                self._call("moveInit", timeout=wake_s)
            except Exception as exc:
                raise RobotLinkError(f"ALMotion.wakeUp/moveInit failed: {exc!r}") from exc

    @property
    def session(self) -> Any:
        """The qi session :func:`connect` opened (None when the link was given one)."""
        return self._session

    def _call(self, name: str, *args: Any, timeout: float | None = None) -> Any:
        """ALMotion.`name`(*args), waiting at most `timeout` (default call_timeout) [s]."""
        method = getattr(self._motion, name)
        if not self._timed:
            return method(*args)
        wait = self._call_timeout if timeout is None else timeout
        future = method(*args, _async=True)
        try:
            return future.value(max(1, round(wait * 1000)))
        except RuntimeError as exc:
            if "timeout" in str(exc).lower():
                raise TimeoutError(f"ALMotion.{name} did not answer within {wait} s") from None
            raise

    @staticmethod
    def _triple(value: Any, what: str) -> tuple[float, float, float]:
        try:
            v = [float(x) for x in value]
        except (TypeError, ValueError):
            raise ValueError(f"ALMotion.{what} returned {value!r}, not 3 numbers") from None
        if len(v) != 3 or not all(math.isfinite(x) for x in v):
            raise ValueError(f"ALMotion.{what} returned {v}, not 3 finite numbers")
        return v[0], v[1], v[2]

    def _read_state_raw(self) -> RobotState:
        x_O, y_O, th_O = self._triple(
            self._call("getRobotPosition", self._use_sensors), "getRobotPosition"
        )
        vx_R, vy_R, _wz = self._triple(self._call("getRobotVelocity"), "getRobotVelocity")
        x0, y0, th0 = self._X_WO
        px, py = _rotate(x_O, y_O, th0)  # p_W = R(θ0) p_O + t0
        heading = _wrap_angle(th0 + th_O)
        vx_W, vy_W = _rotate(vx_R, vy_R, heading)  # v_W = R(θ_W) v_R
        return robot_state((x0 + px, y0 + py), (vx_W, vy_W), heading)

    def _move(self, vx_R: float, vy_R: float, wz: float) -> None:
        self._call("move", vx_R, vy_R, wz)

    def _stop_motion(self) -> None:
        self._call("stopMove")

    def _release(self) -> None:
        if self._session is not None:
            self._session.close()
            self._session = None


def connect(url: str, **options: Any) -> PepperLink:
    """A :class:`PepperLink` over a new NAOqi session to `url` (e.g. ``"tcp://192.168.1.10:9559"``;
    NAOqi 2.9 uses ``"tcps://IP:9503"``); the link's :meth:`~RobotLink.close` closes the session.

    `options` go to :class:`PepperLink`. Raises ImportError when the ``qi`` package (NAOqi's
    Python SDK, libqi-python) is missing, ValueError for a malformed URL and ConnectionError when
    the robot cannot be reached.
    """
    if not isinstance(url, str) or "://" not in url:
        raise ValueError(f"url must look like 'tcp://IP:9559', got {url!r}")
    try:
        qi = importlib.import_module("qi")
    except ImportError as exc:
        raise ImportError(
            "PepperLink needs NAOqi's Python SDK, the `qi` package (libqi-python): "
            f"`pip install qi` (wheels for Linux x86_64 and recent Pythons) ({exc})"
        ) from exc
    session = qi.Session()
    try:
        session.connect(url)
    except Exception as exc:
        raise ConnectionError(f"could not connect to NAOqi at {url}: {exc}") from exc
    try:
        return PepperLink(session, _owned_session=session, **options)
    except BaseException:
        session.close()
        raise


__all__ = [
    "PEPPER_MAX_SPEED",
    "PEPPER_MAX_YAW_RATE",
    "PepperLink",
    "QiSession",
    "connect",
]
