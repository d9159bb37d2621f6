"""Robot links: the backend between the Navigator and a robot's base, built to keep people safe.

A link reads the robot's state in the world frame W and takes world-frame velocity commands,
turning them into the robot's own frame inside. Whatever goes wrong, the robot stops:

- a **watchdog**: no fresh command within ``command_timeout`` [s] → stop;
- a **dropped link**: any call to the robot that raises → stop (best effort);
- a **non-finite command** → ``ValueError`` and stop;
- leaving a ``with`` block, normally or by an exception → stop.

The first three latch: the link is ``stopped`` and refuses commands (:class:`RobotLinkError`)
until :meth:`RobotLink.reset`. The watchdog is a :meth:`RobotLink.check` that the control loop
calls every cycle (and every call into the link makes), plus an optional background thread
(:meth:`RobotLink.start_watchdog`) for a loop that hangs; its clock is injectable, so it is tested
without sleeping.

Backends: :class:`PepperLink` (SoftBank Pepper over NAOqi through the optional ``qi`` package;
:func:`connect` opens one from a URL) and :class:`SimulatedLink` (a :func:`make_robot` model
integrated in time, to run the loop without hardware). :func:`run_navigation` is the control
loop: tracker → robot state → :meth:`Navigator.step` → command, every ``period``.

>>> from emonav.navigation import Navigator
>>> from emonav.robot_link import SimulatedClock, SimulatedLink, run_navigation
>>> clock = SimulatedClock()
>>> nav = Navigator("holonomic")
>>> with SimulatedLink(start=(0.0, 0.0), clock=clock) as link:
...     summary = run_navigation(link, nav, lambda t: ([7], [[3.0, 1.5]]), (6.0, 0.0),
...                              clock=clock, sleep=clock.sleep)
>>> summary.reached, summary.reason
(True, 'goal')
"""

from __future__ import annotations

import importlib
import math
import threading
import time
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from types import TracebackType
from typing import Any, Protocol, TypeVar

import numpy as np

from emonav.navigation import Navigator, NavigatorStep, RobotModel, RobotState, robot_state
from emonav.navigation import make_robot as _make_robot

Clock = Callable[[], float]
"""A monotonic clock: seconds as a float (``time.monotonic`` by default)."""

_L = TypeVar("_L", bound="RobotLink")


class RobotLinkError(RuntimeError):
    """The link to the robot dropped, or it is stopped (latched) and refuses commands."""


def _wrap_angle(a: float) -> float:
    """The angle in (−π, π]."""
    w = math.remainder(a, 2.0 * math.pi)
    return math.pi if w == -math.pi else w


def _rotate(x: float, y: float, angle: float) -> tuple[float, float]:
    """(x, y) rotated by `angle` [rad] (counter-clockwise)."""
    c, s = math.cos(angle), math.sin(angle)
    return c * x - s * y, s * x + c * y


def _number(value: Any, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise ValueError(f"{name} must be a number, got {value!r}")
    return float(value)


def _limit(value: Any, name: str) -> float:
    """A limit > 0; inf means none."""
    v = _number(value, name)
    if not v > 0:  # also refuses NaN
        raise ValueError(f"{name} must be > 0 (inf: no limit), got {v}")
    return v


def _positive(value: Any, name: str) -> float:
    v = _number(value, name)
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{name} must be finite and > 0, got {v}")
    return v


class RobotLink(ABC):
    """A robot backend: world-frame state in, world-frame velocity commands out, and a
    watchdog that stops the robot when commands stop coming or the link drops.

    Parameters
    ----------
    command_timeout : the robot is stopped when no command came within this [s], > 0
    max_speed : planar speed the commands are clamped to [m/s], > 0 (inf: no clamp)
    max_yaw_rate : |wz| the commands are clamped to [rad/s], > 0 (inf: no clamp)
    clock : monotonic clock [s] of the watchdog (injectable for tests and simulation)

    A subclass implements four robot calls, each allowed to raise when the link drops:
    ``_read_state_raw`` (the state in W), ``_move`` (a velocity in the robot frame R),
    ``_stop_motion`` and ``_release``.
    """

    def __init__(
        self,
        *,
        command_timeout: float = 0.3,
        max_speed: float = math.inf,
        max_yaw_rate: float = math.inf,
        clock: Clock = time.monotonic,
    ) -> None:
        self._timeout = _positive(command_timeout, "command_timeout")
        self._max_speed = _limit(max_speed, "max_speed")
        self._max_yaw_rate = _limit(max_yaw_rate, "max_yaw_rate")
        if not callable(clock):
            raise ValueError(f"clock must be callable, got {clock!r}")
        self._clock = clock
        self._lock = threading.RLock()
        self._armed = False  # a command was sent since the last stop: the watchdog runs
        self._last_command_time = 0.0
        self._last_command: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self._heading: float | None = None  # from the last read_state
        self._stop_reason: str | None = None
        self._stop_confirmed = True
        self._closed = False
        self._thread: threading.Thread | None = None
        self._thread_stop = threading.Event()

    # -- what a backend implements ---------------------------------------------------------

    @abstractmethod
    def _read_state_raw(self) -> RobotState:
        """The robot's state in the world frame W."""

    @abstractmethod
    def _move(self, vx_R: float, vy_R: float, wz: float) -> None:
        """Commands a velocity in the robot frame R [m/s, m/s, rad/s]."""

    @abstractmethod
    def _stop_motion(self) -> None:
        """Stops the base."""

    def _release(self) -> None:  # noqa: B027 - optional hook: most backends hold nothing
        """Frees what the link holds (called once by :meth:`close`, after stopping)."""

    # -- the public interface --------------------------------------------------------------

    @property
    def command_timeout(self) -> float:
        """The watchdog's timeout [s]."""
        return self._timeout

    @property
    def stopped(self) -> bool:
        """The link is latched stopped (watchdog, link drop, bad command) until :meth:`reset`."""
        return self._stop_reason is not None

    @property
    def stop_reason(self) -> str | None:
        """Why the link latched, or None."""
        return self._stop_reason

    @property
    def stop_confirmed(self) -> bool:
        """The last stop request reached the robot without an error (False: it may still be
        moving — e.g. the link dropped and the stop could not be sent either)."""
        return self._stop_confirmed

    @property
    def closed(self) -> bool:
        return self._closed

    @property
    def last_command(self) -> tuple[float, float, float]:
        """The last velocity sent, in the robot frame after clamping: (vx_R, vy_R, wz)."""
        return self._last_command

    def read_state(self) -> RobotState:
        """The robot's state: position [m], velocity [m/s] in W, heading [rad] in W.

        Allowed while stopped (reading is safe). A robot call that raises, or a state that is not
        finite, latches the link and raises :class:`RobotLinkError`.
        """
        with self._lock:
            self._check_open()
            self.check()
            state = self._robot_call("reading the state", self._read_state_raw)
            if not isinstance(state, RobotState):  # pragma: no cover - a backend bug
                raise TypeError(f"{type(self).__name__} returned {state!r}, not a RobotState")
            self._heading = state.heading
            return state

    def send_velocity(self, vx: float, vy: float, wz: float = 0.0) -> None:
        """Commands the world-frame velocity (vx, vy) [m/s] and yaw rate wz [rad/s].

        The command is turned into the robot frame with the heading of the last
        :meth:`read_state` (read now if there was none) and clamped to ``max_speed`` (scaled, the
        direction kept) and ``max_yaw_rate``. Raises :class:`RobotLinkError` while stopped (or
        when the robot call fails, which latches), and ``ValueError`` for a non-finite or
        non-numeric command, which also stops the robot and latches.
        """
        with self._lock:
            self._check_open()
            self.check()
            if self.stopped:
                raise RobotLinkError(
                    f"the link is stopped ({self._stop_reason}): call reset() before sending"
                )
            try:
                cmd = (_number(vx, "vx"), _number(vy, "vy"), _number(wz, "wz"))
            except ValueError as exc:
                self._latch(f"bad command: {exc}")
                raise
            if not all(math.isfinite(c) for c in cmd):
                self._latch(f"non-finite command (vx, vy, wz) = {cmd}")
                raise ValueError(
                    f"velocity command must be finite, got (vx, vy, wz) = {cmd}; robot stopped"
                )
            if self._heading is None:
                self.read_state()
            assert self._heading is not None
            vx_R, vy_R = _rotate(cmd[0], cmd[1], -self._heading)  # v_R = R(−θ) v_W
            speed = math.hypot(vx_R, vy_R)
            if speed > self._max_speed:
                vx_R, vy_R = vx_R * self._max_speed / speed, vy_R * self._max_speed / speed
            w = max(-self._max_yaw_rate, min(self._max_yaw_rate, cmd[2]))
            self._robot_call("sending a velocity", self._move, vx_R, vy_R, w)
            self._last_command = (vx_R, vy_R, w)
            self._last_command_time = self._clock()
            self._armed = True

    def stop(self) -> None:
        """Stops the robot (not latched: a later command moves it again). Raises
        :class:`RobotLinkError` when the stop could not be sent; the link then latches."""
        with self._lock:
            self._armed = False
            self._last_command = (0.0, 0.0, 0.0)
            try:
                self._stop_motion()
            except Exception as exc:
                self._stop_confirmed = False
                if self._stop_reason is None:
                    self._stop_reason = f"stopping failed: {exc!r}"
                raise RobotLinkError(
                    f"could not stop the robot ({exc!r}): it may still be moving"
                ) from exc
            self._stop_confirmed = True

    def check(self) -> bool:
        """The watchdog: stops and latches the link when the last command is older than
        ``command_timeout``. Returns :attr:`stopped`."""
        with self._lock:
            if self._armed and self._stop_reason is None:
                age = self._clock() - self._last_command_time
                if age > self._timeout:
                    self._latch(
                        f"watchdog: no command for {age:.3f} s (command_timeout {self._timeout} s)"
                    )
            return self.stopped

    def reset(self) -> None:
        """Clears the latched stop: commands are accepted again. Make sure the cause is gone."""
        with self._lock:
            self._check_open()
            self._stop_reason = None
            self._armed = False
            self._heading = None  # the next command re-reads the pose

    def start_watchdog(self, interval: float | None = None) -> None:
        """Runs :meth:`check` every `interval` [s] (default command_timeout / 4) on a daemon
        thread until :meth:`stop_watchdog` or :meth:`close`, so a hung loop still stops the
        robot. Starting it twice is a no-op."""
        period = self._timeout / 4 if interval is None else _positive(interval, "interval")
        with self._lock:
            self._check_open()
            if self._thread is not None and self._thread.is_alive():
                return
            self._thread_stop.clear()
            self._thread = threading.Thread(
                target=self._watch, args=(period,), name="emonav-watchdog", daemon=True
            )
            self._thread.start()

    def stop_watchdog(self) -> None:
        """Ends the background watchdog thread (the :meth:`check` calls stay)."""
        thread = self._thread
        self._thread_stop.set()
        if thread is not None and thread is not threading.current_thread():
            thread.join()
        self._thread = None

    @property
    def watchdog_running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def close(self) -> None:
        """Stops the robot (best effort), ends the watchdog thread and frees the link. Calling it
        again does nothing; afterwards every call but :meth:`stop` raises RobotLinkError."""
        if self._closed:
            return
        self.stop_watchdog()
        with self._lock:
            try:
                self.stop()
            except RobotLinkError:
                pass
            finally:
                self._closed = True
                self._release()

    def __enter__(self: _L) -> _L:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        try:
            self.stop()
        except RobotLinkError:
            if exc_type is None:
                raise  # a stop that failed must not go unnoticed
        finally:
            self.close()

    # -- helpers ---------------------------------------------------------------------------

    def _check_open(self) -> None:
        if self._closed:
            raise RobotLinkError(f"the {type(self).__name__} is closed")

    def _robot_call(self, what: str, fn: Callable[..., Any], *args: Any) -> Any:
        try:
            return fn(*args)
        except Exception as exc:
            self._latch(f"{what} failed: {exc!r}")
            raise RobotLinkError(
                f"{what} failed ({exc!r}); the robot was told to stop "
                f"({'done' if self._stop_confirmed else 'that failed too'})"
            ) from exc

    def _latch(self, reason: str) -> None:
        """Enters the stopped state and stops the robot, never raising."""
        if self._stop_reason is None:
            self._stop_reason = reason
        self._armed = False
        self._last_command = (0.0, 0.0, 0.0)
        try:
            self._stop_motion()
            self._stop_confirmed = True
        except Exception:
            self._stop_confirmed = False

    def _watch(self, period: float) -> None:
        while not self._thread_stop.wait(period):
            try:
                self.check()
            except Exception:  # pragma: no cover - check itself never raises
                pass


# ---------------------------------------------------------------------------------------------
# Pepper over NAOqi


class QiSession(Protocol):
    """What :class:`PepperLink` uses of a ``qi.Session``: ``service(name)``."""

    def service(self, name: str) -> Any: ...


#: Pepper's default walk limits in NAOqi's "Move config" (Locomotion control page): MaxVelXY
#: 0.35 m/s and MaxVelTheta 1.0 rad/s. ALMotion saturates ``move`` to these itself; clamping
#: here too makes ``last_command`` say what the robot was actually asked to do.
PEPPER_MAX_SPEED = 0.35
PEPPER_MAX_YAW_RATE = 1.0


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

    Parameters
    ----------
    session : a connected ``qi.Session`` (or anything with ``service("ALMotion")``)
    wake_up : call ``wakeUp()`` and ``moveInit()`` first
    use_sensors : passed to ``getRobotPosition`` (True: the measured odometry)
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
        self._session = _owned_session
        try:
            self._motion = session.service("ALMotion")
        except Exception as exc:
            raise RobotLinkError(f"NAOqi has no ALMotion service: {exc!r}") from exc
        if wake_up:
            try:
                self._motion.wakeUp()
                self._motion.moveInit()
            except Exception as exc:
                raise RobotLinkError(f"ALMotion.wakeUp/moveInit failed: {exc!r}") from exc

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
            self._motion.getRobotPosition(self._use_sensors), "getRobotPosition"
        )
        vx_R, vy_R, _wz = self._triple(self._motion.getRobotVelocity(), "getRobotVelocity")
        x0, y0, th0 = self._X_WO
        px, py = _rotate(x_O, y_O, th0)  # p_W = R(θ0) p_O + t0
        heading = _wrap_angle(th0 + th_O)
        vx_W, vy_W = _rotate(vx_R, vy_R, heading)  # v_W = R(θ_W) v_R
        return robot_state((x0 + px, y0 + py), (vx_W, vy_W), heading)

    def _move(self, vx_R: float, vy_R: float, wz: float) -> None:
        self._motion.move(vx_R, vy_R, wz)

    def _stop_motion(self) -> None:
        self._motion.stopMove()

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


# ---------------------------------------------------------------------------------------------
# Simulation


class SimulatedClock:
    """A clock that moves only when slept on: ``clock()`` → now [s], ``clock.sleep(dt)``."""

    def __init__(self, start: float = 0.0) -> None:
        self._now = _number(start, "start")

    def __call__(self) -> float:
        return self._now

    def sleep(self, dt: float) -> None:
        """Advances the time by `dt` [s], ≥ 0."""
        d = _number(dt, "dt")
        if not (math.isfinite(d) and d >= 0):
            raise ValueError(f"dt must be finite and >= 0, got {d}")
        self._now += d


class SimulatedLink(RobotLink):
    """A robot model from :func:`emonav.navigation.make_robot` (holonomic: Pepper-like)
    integrated in time: the last command is held (as a real base holds it) and integrated, in
    steps of at most ``substep`` [s], up to the clock's present whenever the link is used.

    ``disconnect()`` makes every later robot call raise ConnectionError, to rehearse a link
    drop. The holonomic model's heading follows its velocity and it has no yaw control: a
    non-zero wz is refused with ValueError.
    """

    def __init__(
        self,
        robot: RobotModel | str = "holonomic",
        start: Any = (0.0, 0.0),
        *,
        command_timeout: float = 0.3,
        clock: Clock = time.monotonic,
        substep: float = 0.02,
    ) -> None:
        super().__init__(command_timeout=command_timeout, clock=clock)
        self._robot = _make_robot(robot) if isinstance(robot, str) else robot
        if self._robot.name != "holonomic":
            raise ValueError(
                f"SimulatedLink drives a holonomic base (world velocity commands), "
                f"got a {self._robot.name!r} model"
            )
        self._state = start if isinstance(start, RobotState) else robot_state(start)
        self._substep = _positive(substep, "substep")
        self._control: tuple[float, float] = (0.0, 0.0)  # world velocity, held
        self._t = clock()
        self._connected = True

    @property
    def robot(self) -> RobotModel:
        return self._robot

    @property
    def true_state(self) -> RobotState:
        """The simulated state now (no link involved: for checks and plots)."""
        self._advance()
        return self._state

    def disconnect(self) -> None:
        """Simulates a dropped link: every later robot call raises ConnectionError."""
        self._connected = False

    def send_velocity(self, vx: float, vy: float, wz: float = 0.0) -> None:
        if isinstance(wz, int | float) and math.isfinite(wz) and wz != 0.0:
            raise ValueError(
                f"the simulated holonomic base has no yaw control: wz must be 0, got {wz}"
            )
        super().send_velocity(vx, vy, wz)

    def _advance(self) -> None:
        now = self._clock()
        while now - self._t > 1e-12:
            dt = min(self._substep, now - self._t)
            self._state = self._robot.step(self._state, self._control, dt)
            self._t += dt

    def _require_link(self) -> None:
        if not self._connected:
            raise ConnectionError("simulated link is disconnected")

    def _read_state_raw(self) -> RobotState:
        self._require_link()
        self._advance()
        return self._state

    def _move(self, vx_R: float, vy_R: float, wz: float) -> None:
        self._require_link()
        self._advance()
        self._control = _rotate(vx_R, vy_R, self._state.heading)  # back to W

    def _stop_motion(self) -> None:
        self._require_link()
        self._advance()
        self._control = (0.0, 0.0)  # the model brakes within its acceleration limit


# ---------------------------------------------------------------------------------------------
# The control loop


@dataclass(frozen=True)
class NavigationSummary:
    """How a :func:`run_navigation` ended.

    time : from start to stop [s]; reached : the goal was reached; reason : ``"goal"``,
    ``"timeout"`` (max_time passed), ``"blocked"`` (max_time passed while someone stood at the
    goal: the robot was waiting outside their comfort distance) or ``"interrupted"``
    (KeyboardInterrupt); steps : control cycles run; blocked_steps : of which the goal was
    blocked; min_pedestrian_distance : smallest pedestrian-centre-to-body distance seen at a
    cycle [m] (inf: nobody was tracked); dropped : tracker rows dropped for non-finite positions;
    final_state : the robot's last state read.
    """

    time: float
    reached: bool
    reason: str
    steps: int
    blocked_steps: int
    min_pedestrian_distance: float
    dropped: int
    final_state: RobotState | None


def _unpack_frame(frame: Any) -> tuple[Any, Any, Mapping[int, Any] | None]:
    if not isinstance(frame, tuple | list) or len(frame) not in (2, 3):
        raise ValueError(
            f"tracker must return (ids, positions) or (ids, positions, faces), got {frame!r}"
        )
    faces = frame[2] if len(frame) == 3 else None
    return frame[0], frame[1], faces


def _drop_non_finite(
    ids: Any, positions: Any, faces: Mapping[int, Any] | None
) -> tuple[Any, Any, Mapping[int, Any] | None, int]:
    """DESIGN.md: inside the running loop a pedestrian with a non-finite position is dropped."""
    p = np.asarray(positions, dtype=np.float64)
    if p.ndim != 2 or p.shape[1:] != (2,) or p.shape[0] == 0:
        return ids, positions, faces, 0
    good = np.isfinite(p).all(axis=1)
    if good.all():
        return ids, positions, faces, 0
    i = np.asarray(ids)
    if i.shape != (p.shape[0],):
        return ids, positions, faces, 0  # let Navigator.step name the shape error
    kept = set(i[good].tolist())
    kept_faces = None if faces is None else {k: v for k, v in faces.items() if k in kept}
    return i[good], p[good], kept_faces, int((~good).sum())


def run_navigation(
    link: RobotLink,
    navigator: Navigator,
    tracker: Callable[[float], Any],
    goal: Any,
    *,
    period: float = 0.1,
    tolerance: float = 0.3,
    max_time: float = 120.0,
    clock: Clock = time.monotonic,
    sleep: Callable[[float], None] = time.sleep,
    watchdog_thread: bool = True,
    on_step: Callable[[float, RobotState, NavigatorStep], None] | None = None,
) -> NavigationSummary:
    """Drives `link` to `goal` with `navigator`, one control cycle every `period` [s].

    Each cycle: ``tracker(t)`` with t = ``clock()`` → ``(ids, positions[, faces])`` (world frame;
    rows with non-finite positions are dropped and counted); ``link.read_state()``;
    ``navigator.step(t, ...)``; ``link.send_velocity(*step.control)``; ``on_step(t, state,
    step)`` if given; then ``sleep`` the rest of the period. The navigator's robot must be
    holonomic (its control is a world velocity) and `period` shorter than the link's
    command_timeout. With `watchdog_thread` the link's background watchdog runs during the loop
    (started and ended here unless it was already running).

    The robot is stopped when the goal is reached, when `max_time` [s] passes, on
    KeyboardInterrupt (all three return a :class:`NavigationSummary`) and on any other exception,
    which is re-raised after stopping (a dropped link or a latched watchdog raises
    :class:`RobotLinkError`).
    """
    if not isinstance(link, RobotLink):
        raise ValueError(f"link must be a RobotLink, got {link!r}")
    if not isinstance(navigator, Navigator):
        raise ValueError(f"navigator must be an emonav Navigator, got {navigator!r}")
    if navigator.robot.name != "holonomic":
        raise ValueError(
            f"run_navigation sends world velocities: the navigator's robot must be holonomic, "
            f"got {navigator.robot.name!r}"
        )
    if not callable(tracker):
        raise ValueError(f"tracker must be callable (time -> frame), got {tracker!r}")
    per = _positive(period, "period")
    limit = _positive(max_time, "max_time")
    if per >= link.command_timeout:
        raise ValueError(
            f"period ({per} s) must be shorter than the link's command_timeout "
            f"({link.command_timeout} s), or the watchdog stops the robot every cycle"
        )
    if link.stopped:
        raise RobotLinkError(f"the link is stopped ({link.stop_reason}): call reset() first")
    navigator.set_goal(goal, tolerance=tolerance)

    own_thread = watchdog_thread and not link.watchdog_running
    if own_thread:
        link.start_watchdog()
    start = clock()
    steps = 0
    blocked_steps = 0
    blocked = False
    dropped = 0
    nearest = math.inf
    state: RobotState | None = None
    reason = "timeout"
    try:
        while True:
            t = clock()
            if t - start > limit:
                reason = "blocked" if blocked else "timeout"
                break
            if link.check():
                raise RobotLinkError(f"the link stopped: {link.stop_reason}")
            ids, positions, faces = _unpack_frame(tracker(t))
            ids, positions, faces, n_bad = _drop_non_finite(ids, positions, faces)
            dropped += n_bad
            state = link.read_state()
            step = navigator.step(t, ids, positions, state, faces)
            steps += 1
            blocked = step.goal_blocked
            blocked_steps += int(blocked)
            for p in np.asarray(positions, dtype=np.float64).reshape(-1, 2):
                d = navigator.robot.distance_to_body(state, (float(p[0]), float(p[1])))
                nearest = min(nearest, d)
            if on_step is not None:
                on_step(t, state, step)
            if step.at_goal:
                reason = "goal"
                break
            link.send_velocity(step.control[0], step.control[1], 0.0)
            rest = per - (clock() - t)
            if rest > 0:
                sleep(rest)
    except KeyboardInterrupt:
        reason = "interrupted"
    except BaseException:
        try:
            link.stop()
        except RobotLinkError:
            pass  # the original error says more; the link is latched and says why
        raise
    finally:
        if own_thread:
            link.stop_watchdog()
    link.stop()
    return NavigationSummary(
        time=clock() - start,
        reached=reason == "goal",
        reason=reason,
        steps=steps,
        blocked_steps=blocked_steps,
        min_pedestrian_distance=nearest,
        dropped=dropped,
        final_state=state,
    )


__all__ = [
    "PEPPER_MAX_SPEED",
    "PEPPER_MAX_YAW_RATE",
    "NavigationSummary",
    "PepperLink",
    "QiSession",
    "RobotLink",
    "RobotLinkError",
    "SimulatedClock",
    "SimulatedLink",
    "connect",
    "run_navigation",
]
