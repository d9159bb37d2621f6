"""The robot link's base class: world-frame state in, world-frame velocity commands out, and a
watchdog that stops the robot whatever goes wrong.

A link reads the robot's state in the world frame W and takes world-frame velocity commands,
turning them into the robot's own frame inside. Whatever goes wrong, the robot stops:

- a **watchdog**: no fresh command within ``command_timeout`` [s] → stop;
- a **dropped link**: any call to the robot that raises → stop (best effort);
- a **non-finite command** → ``ValueError`` and stop;
- leaving a ``with`` block, normally or by an exception → stop.

The first three latch: the link is ``stopped`` and refuses commands (:class:`RobotLinkError`)
until :meth:`RobotLink.reset`. The watchdog is a :meth:`RobotLink.check` that the control loop
calls every cycle (and every call into the link makes), on the link's injectable clock (a clock
that goes backwards latches too), plus a background thread (:meth:`RobotLink.start_watchdog`) on
``time.monotonic`` whatever the injected clock, which wakes at the command's deadline. Neither
takes the lock that serialises the robot calls: a call that hangs (a read, a move) holds that
lock, and the watchdog still sends the stop beside it (issue #22: the base must not keep moving
past the timeout). So a backend's ``_stop_motion`` must be callable from another thread while
another robot call is in flight. The backends (:mod:`emonav.robot_link.pepper`,
:mod:`emonav.robot_link.simulated`) implement four robot calls.
"""

from __future__ import annotations

import math
import threading
import time
from abc import ABC, abstractmethod
from collections.abc import Callable
from types import TracebackType
from typing import Any, TypeVar

import numpy as np

from emonav.navigation import RobotState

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
        self._lock = threading.RLock()  # serialises the robot calls of the control loop
        # The watchdog's own state, never held across a robot call (a hung call must not keep
        # the watchdog from stopping the base).
        self._wd_lock = threading.Lock()
        self._armed = False  # a command was sent since the last stop: the watchdog runs
        self._last_command_time = 0.0  # on `clock`
        self._last_command_mono = 0.0  # on time.monotonic, for the thread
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
        when the robot call fails, which latches, or when the watchdog latched while the call was
        in flight, which stops the robot again), and ``ValueError`` for a non-finite or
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
            with self._wd_lock:
                late = self._stop_reason
                if late is None:
                    self._last_command = (vx_R, vy_R, w)
                    self._last_command_time = self._clock()
                    self._last_command_mono = time.monotonic()
                    self._armed = True
            if late is not None:
                # The watchdog latched while the move was in flight: its stop may have reached
                # the base before this move did, so stop again.
                self._send_stop()
                raise RobotLinkError(f"the link stopped while sending ({late}); robot stopped")

    def stop(self) -> None:
        """Stops the robot (not latched: a later command moves it again). Raises
        :class:`RobotLinkError` when the stop could not be sent; the link then latches."""
        with self._lock:
            with self._wd_lock:
                self._armed = False
                self._last_command = (0.0, 0.0, 0.0)
            try:
                self._stop_motion()
            except Exception as exc:
                with self._wd_lock:
                    self._stop_confirmed = False
                    if self._stop_reason is None:
                        self._stop_reason = f"stopping failed: {exc!r}"
                raise RobotLinkError(
                    f"could not stop the robot ({exc!r}): it may still be moving"
                ) from exc
            self._stop_confirmed = True

    def check(self) -> bool:
        """The watchdog: stops and latches the link when the last command is older than
        ``command_timeout`` on the link's clock, or when that clock went backwards since the
        command (a jump must not disarm it). Returns :attr:`stopped`. Never waits for a robot
        call in flight: it can run on any thread."""
        reason = None
        with self._wd_lock:
            if self._armed and self._stop_reason is None:
                age = self._clock() - self._last_command_time
                if age > self._timeout:
                    reason = (
                        f"watchdog: no command for {age:.3f} s (command_timeout {self._timeout} s)"
                    )
                elif age < 0:
                    reason = f"watchdog: the clock went back {-age:.3f} s since the last command"
        if reason is not None:
            self._latch(reason)
        return self.stopped

    def reset(self) -> None:
        """Clears the latched stop: commands are accepted again. Make sure the cause is gone."""
        with self._lock:
            self._check_open()
            with self._wd_lock:
                self._stop_reason = None
                self._armed = False
            self._heading = None  # the next command re-reads the pose

    def start_watchdog(self, interval: float | None = None) -> None:
        """Runs the watchdog on a daemon thread until :meth:`stop_watchdog` or :meth:`close`, so
        a hung loop or a hung robot call still stops the robot. The thread keeps its own time
        (``time.monotonic``, whatever the link's clock) and wakes at each command's deadline, so
        the stop goes out within a few milliseconds of ``command_timeout``; between deadlines it
        runs :meth:`check` every `interval` [s] (default command_timeout / 4) and re-sends a stop
        that did not get through. Starting it twice is a no-op."""
        period = self._timeout / 4 if interval is None else _positive(interval, "interval")
        with self._wd_lock:
            if self._closed:
                raise RobotLinkError(f"the {type(self).__name__} is closed")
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
        """Enters the stopped state and stops the robot, never raising; callable from any
        thread, without the robot-call lock."""
        with self._wd_lock:
            if self._stop_reason is None:
                self._stop_reason = reason
            self._armed = False
            self._last_command = (0.0, 0.0, 0.0)
        self._send_stop()

    def _send_stop(self) -> None:
        try:
            self._stop_motion()
            self._stop_confirmed = True
        except Exception:
            self._stop_confirmed = False

    def _watch(self, period: float) -> None:
        while not self._thread_stop.is_set():
            with self._wd_lock:
                armed = self._armed and self._stop_reason is None
                sent = self._last_command_mono
            wait = period
            if armed:
                left = sent + self._timeout - time.monotonic()
                if left <= 0:
                    with self._wd_lock:  # still the same command, unanswered by a new one?
                        expired = self._armed and self._last_command_mono == sent
                    if expired:
                        self._latch(
                            f"watchdog: no command for {self._timeout - left:.3f} s "
                            f"(command_timeout {self._timeout} s)"
                        )
                    continue
                wait = min(period, left)
            elif self.stopped and not self._stop_confirmed:
                self._send_stop()  # a stop that did not get through is tried again
            if self._thread_stop.wait(wait):
                break
            try:
                self.check()
            except Exception:  # pragma: no cover - check itself never raises
                pass


__all__ = [
    "Clock",
    "RobotLink",
    "RobotLinkError",
]
