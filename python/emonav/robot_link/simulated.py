"""Simulation: :class:`SimulatedLink` integrates a :func:`~emonav.navigation.make_robot` model in
time, to run the control loop without hardware; :class:`SimulatedClock` runs it faster than real
time."""

from __future__ import annotations

import math
import threading
import time
from typing import Any

from emonav.navigation import RobotModel, RobotState, robot_state
from emonav.navigation import make_robot as _make_robot
from emonav.robot_link.link import Clock, RobotLink, _number, _positive, _rotate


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
    drop; ``hang_reads(seconds)`` makes every later state read block that long first, to
    rehearse a hung robot call (the watchdog's stop still gets through: the model is guarded
    by its own lock, not held while a read hangs). The holonomic model's heading follows its
    velocity and it has no yaw control: a non-zero wz is refused with ValueError.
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
        self._hang = 0.0
        self._model_lock = threading.Lock()

    @property
    def robot(self) -> RobotModel:
        return self._robot

    @property
    def true_state(self) -> RobotState:
        """The simulated state now (no link involved: for checks and plots)."""
        with self._model_lock:
            self._advance()
            return self._state

    @property
    def true_control(self) -> tuple[float, float]:
        """The world velocity the simulated base is holding [m/s] (for checks)."""
        with self._model_lock:
            return self._control

    def disconnect(self) -> None:
        """Simulates a dropped link: every later robot call raises ConnectionError."""
        self._connected = False

    def hang_reads(self, seconds: float) -> None:
        """Every later state read blocks `seconds` [s] (real time), ≥ 0, before answering."""
        h = _number(seconds, "seconds")
        if not (math.isfinite(h) and h >= 0):
            raise ValueError(f"seconds must be finite and >= 0, got {h}")
        self._hang = h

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
        if self._hang > 0:
            time.sleep(self._hang)
        with self._model_lock:
            self._advance()
            return self._state

    def _move(self, vx_R: float, vy_R: float, wz: float) -> None:
        self._require_link()
        with self._model_lock:
            self._advance()
            self._control = _rotate(vx_R, vy_R, self._state.heading)  # back to W

    def _stop_motion(self) -> None:
        self._require_link()
        with self._model_lock:
            self._advance()
            self._control = (0.0, 0.0)  # the model brakes within its acceleration limit


__all__ = [
    "SimulatedClock",
    "SimulatedLink",
]
