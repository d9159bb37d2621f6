"""The emulator's base: Pepper's omnidirectional platform under NAOqi's move config, with
odometry (and optional drift), integrated on a monotonic clock."""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

from emonav.robot_link.link import _rotate, _wrap_angle

#: (default, lowest, highest) of Pepper's move config (NAOqi 2.5 "Locomotion control", Pepper's
#: move config table): planar speed [m/s], yaw rate [rad/s], planar and yaw acceleration.
MOVE_CONFIG_RANGES: dict[str, tuple[float, float, float]] = {
    "MaxVelXY": (0.35, 0.1, 0.55),
    "MaxVelTheta": (1.0, 0.2, 2.0),
    "MaxAccXY": (0.3, 0.1, 0.55),
    "MaxAccTheta": (0.75, 0.1, 3.0),
}


@dataclass(frozen=True)
class MoveConfig:
    """Pepper's locomotion limits (NAOqi's move config); each within MOVE_CONFIG_RANGES."""

    max_vel_xy: float = 0.35  #: [m/s]
    max_vel_theta: float = 1.0  #: [rad/s]
    max_acc_xy: float = 0.3  #: [m/s²]
    max_acc_theta: float = 0.75  #: [rad/s²]

    def __post_init__(self) -> None:
        for key, value in self.as_naoqi().items():
            _, lo, hi = MOVE_CONFIG_RANGES[key]
            if not (isinstance(value, int | float) and lo <= value <= hi):
                raise ValueError(f"{key} must be in [{lo}, {hi}], got {value!r}")

    def as_naoqi(self) -> dict[str, float]:
        return {
            "MaxVelXY": self.max_vel_xy,
            "MaxVelTheta": self.max_vel_theta,
            "MaxAccXY": self.max_acc_xy,
            "MaxAccTheta": self.max_acc_theta,
        }


def _toward(current: float, target: float, step: float) -> float:
    return (
        target if abs(target - current) <= step else current + math.copysign(step, target - current)
    )


class PepperBase:
    """Pepper's base: a velocity command in the robot frame R, reached within the move
    config's accelerations (the planar one as a vector), integrated in substeps of at most
    `substep` [s] whenever the base is touched (``advance``).

    Poses: ``true_pose`` is in the world frame W (starting at `start` = (x, y, θ)); the
    odometry frame O is the start pose, so ``odometry(False)`` is the true pose in O, and
    ``odometry(True)`` (NAOqi's "use sensors") adds the drift: measured speeds scaled by
    (1 + drift_scale) and a yaw-rate bias drift_yaw [rad/s] while moving, accumulated.
    `on_substep(t, x, y, speed)` is called after each substep (the emulator's collision
    count). Thread-safe.
    """

    def __init__(
        self,
        *,
        start: tuple[float, float, float] = (0.0, 0.0, 0.0),
        config: MoveConfig = MoveConfig(),
        drift_scale: float = 0.0,
        drift_yaw: float = 0.0,
        substep: float = 0.01,
        clock: Callable[[], float] = time.monotonic,
        on_substep: Callable[[float, float, float, float], None] | None = None,
    ) -> None:
        if len(start) != 3 or not all(math.isfinite(v) for v in start):
            raise ValueError(f"start must be 3 finite numbers (x, y, θ), got {start!r}")
        for name, v in (("drift_scale", drift_scale), ("drift_yaw", drift_yaw)):
            if not (math.isfinite(v) and abs(v) <= 0.5):
                raise ValueError(f"{name} must be finite with |{name}| <= 0.5, got {v}")
        if not (math.isfinite(substep) and 0 < substep <= 0.1):
            raise ValueError(f"substep must be in (0, 0.1] s, got {substep}")
        self.config = config
        self._start = (float(start[0]), float(start[1]), float(start[2]))
        self._pose = list(self._start)  # W
        self._odom = [0.0, 0.0, 0.0]  # drifting odometry, O
        self._v = [0.0, 0.0, 0.0]  # R: vx, vy, wz
        self._target = [0.0, 0.0, 0.0]
        self._drift = (float(drift_scale), float(drift_yaw))
        self._substep = substep
        self._clock = clock
        self._on_substep = on_substep
        self._t = clock()
        self._lock = threading.Lock()

    def command(self, vx: float, vy: float, wz: float) -> tuple[float, float, float]:
        """Sets the target velocity in R, saturated to the move config as ALMotion.move does
        (the planar speed scaled keeping the direction). Returns the target set."""
        c = self.config
        speed = math.hypot(vx, vy)
        if speed > c.max_vel_xy:
            vx, vy = vx * c.max_vel_xy / speed, vy * c.max_vel_xy / speed
        wz = max(-c.max_vel_theta, min(c.max_vel_theta, wz))
        with self._lock:
            self._advance()
            self._target = [vx, vy, wz]
        return vx, vy, wz

    def stop(self) -> None:
        """Target zero: the base brakes within its accelerations."""
        self.command(0.0, 0.0, 0.0)

    def advance(self) -> None:
        with self._lock:
            self._advance()

    @property
    def target(self) -> tuple[float, float, float]:
        with self._lock:
            return self._target[0], self._target[1], self._target[2]

    @property
    def velocity(self) -> tuple[float, float, float]:
        """(vx, vy, wz) in R now [m/s, m/s, rad/s]."""
        with self._lock:
            self._advance()
            return self._v[0], self._v[1], self._v[2]

    @property
    def true_pose(self) -> tuple[float, float, float]:
        """(x, y, θ) in W now."""
        with self._lock:
            self._advance()
            return self._pose[0], self._pose[1], self._pose[2]

    def odometry(self, use_sensors: bool) -> tuple[float, float, float]:
        """(x, y, θ) in the odometry frame O (the start pose): the true pose without sensors,
        the drifting odometry with them."""
        with self._lock:
            self._advance()
            if use_sensors:
                return self._odom[0], self._odom[1], self._odom[2]
            x0, y0, th0 = self._start
            dx, dy = _rotate(self._pose[0] - x0, self._pose[1] - y0, -th0)
            return dx, dy, _wrap_angle(self._pose[2] - th0)

    def _advance(self) -> None:
        now = self._clock()
        c = self.config
        while now - self._t > 1e-9:
            dt = min(self._substep, now - self._t)
            # Planar acceleration limit as a vector, yaw's on its own.
            ax, ay = self._target[0] - self._v[0], self._target[1] - self._v[1]
            dv = math.hypot(ax, ay)
            if dv > c.max_acc_xy * dt:
                ax, ay = ax * c.max_acc_xy * dt / dv, ay * c.max_acc_xy * dt / dv
            self._v[0] += ax
            self._v[1] += ay
            self._v[2] = _toward(self._v[2], self._target[2], c.max_acc_theta * dt)
            vx_W, vy_W = _rotate(self._v[0], self._v[1], self._pose[2])
            self._pose[0] += vx_W * dt
            self._pose[1] += vy_W * dt
            self._pose[2] = _wrap_angle(self._pose[2] + self._v[2] * dt)
            scale, bias = self._drift
            ox, oy = _rotate(self._v[0] * (1 + scale), self._v[1] * (1 + scale), self._odom[2])
            self._odom[0] += ox * dt
            self._odom[1] += oy * dt
            moving = math.hypot(*self._v[:2]) > 1e-6 or abs(self._v[2]) > 1e-6
            self._odom[2] = _wrap_angle(
                self._odom[2] + (self._v[2] + (bias if moving else 0.0)) * dt
            )
            self._t += dt
            if self._on_substep is not None:
                self._on_substep(self._t, self._pose[0], self._pose[1], math.hypot(*self._v[:2]))


__all__ = ["MOVE_CONFIG_RANGES", "MoveConfig", "PepperBase"]
