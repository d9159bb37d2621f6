"""The emulator's NAOqi services (ALMotion, ALVideoDevice, ALMemory) and its own control
service (EmonavSim), as plain classes that :mod:`emonav.naoqi.server` binds to ``qi``.

Every argument is validated here: qi does not enforce the declared types (a string reaches a
float slot), so each method takes its arguments untyped and refuses a wrong type, a bool where a
number belongs or a non-finite number with an error naming the call, before anything moves.
Faults (:class:`Faults`) apply to the NAOqi services' calls, never to EmonavSim's.
"""

from __future__ import annotations

import math
import os
import random
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from emonav.naoqi.base import MOVE_CONFIG_RANGES, PepperBase
from emonav.naoqi.camera import (
    BOTTOM_CAMERA,
    LAYERS,
    RESOLUTIONS,
    TOP_CAMERA,
    TOP_CAMERA_FOV,
    HeadCamera,
    encode,
)


def _num(call: str, name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise TypeError(f"{call}: {name} must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{call}: {name} must be finite, got {v}")
    return v


def _int(call: str, name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise TypeError(f"{call}: {name} must be an int, got {value!r}")
    return int(value)


def _str(call: str, name: str, value: Any) -> str:
    if not isinstance(value, str) or not value:
        raise TypeError(f"{call}: {name} must be a non-empty string, got {value!r}")
    return value


@dataclass
class Faults:
    """Injected faults of the NAOqi services' calls.

    latency : added to every call (of `methods`, or all) before it answers [s], ≥ 0
    drop : probability that a call never answers (it blocks `hang` seconds, the client's
        timeout ends it) [0, 1]; seeded by `seed`
    hang : how long a dropped call blocks [s]
    die_after : the server process exits this long after the first ``move`` [s] (None: never)
    """

    latency: float = 0.0
    drop: float = 0.0
    hang: float = 600.0
    die_after: float | None = None
    methods: frozenset[str] = frozenset()
    seed: int = 0
    _rng: random.Random = field(default_factory=random.Random, repr=False)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.latency) and self.latency >= 0):
            raise ValueError(f"latency must be finite and >= 0 s, got {self.latency}")
        if not 0.0 <= self.drop <= 1.0:
            raise ValueError(f"drop must be in [0, 1], got {self.drop}")
        if self.die_after is not None and not (
            math.isfinite(self.die_after) and self.die_after >= 0
        ):
            raise ValueError(f"die_after must be finite and >= 0 s, got {self.die_after}")
        self._rng.seed(self.seed)

    def apply(self, method: str) -> None:
        if self.methods and method not in self.methods:
            return
        if self.drop > 0 and self._rng.random() < self.drop:
            time.sleep(self.hang)
        if self.latency > 0:
            time.sleep(self.latency)


class ALMotion:
    """The locomotion part of NAOqi's ALMotion over a :class:`PepperBase`."""

    def __init__(self, base: PepperBase, faults: Faults, on_move: Callable[[], None]) -> None:
        self._base = base
        self._faults = faults
        self._awake = False
        self._on_move = on_move
        self.moves = 0
        self.stops = 0
        self.last_move = math.nan  # time.monotonic of the last move / stopMove received
        self.last_stop = math.nan

    def _enter(self, method: str) -> None:
        self._faults.apply(method)

    def wakeUp(self) -> None:
        self._enter("wakeUp")
        self._awake = True

    def rest(self) -> None:
        self._enter("rest")
        self._base.stop()
        self._awake = False

    def robotIsWakeUp(self) -> bool:
        self._enter("robotIsWakeUp")
        return self._awake

    def moveInit(self) -> None:
        self._enter("moveInit")
        if not self._awake:
            raise RuntimeError("ALMotion.moveInit: the robot is not awake (call wakeUp)")

    def move(self, x: Any, y: Any, theta: Any) -> None:
        """Velocity in FRAME_ROBOT [m/s, m/s, rad/s], saturated to the move config."""
        self._enter("move")
        v = (
            _num("ALMotion.move", "x", x),
            _num("ALMotion.move", "y", y),
            _num("ALMotion.move", "theta", theta),
        )
        if not self._awake:
            raise RuntimeError("ALMotion.move: the robot is not awake (call wakeUp)")
        self._base.command(*v)
        self.moves += 1
        self.last_move = time.monotonic()
        self._on_move()

    def moveToward(self, x: Any, y: Any, theta: Any) -> None:
        """Normalised velocity in [−1, 1] per axis, times the move config's maxima."""
        self._enter("moveToward")
        v = [_num("ALMotion.moveToward", n, a) for n, a in (("x", x), ("y", y), ("theta", theta))]
        if any(abs(c) > 1 for c in v):
            raise ValueError(
                f"ALMotion.moveToward: each of x, y, theta must be in [-1, 1], got {v}"
            )
        if not self._awake:
            raise RuntimeError("ALMotion.moveToward: the robot is not awake (call wakeUp)")
        c = self._base.config
        self._base.command(v[0] * c.max_vel_xy, v[1] * c.max_vel_xy, v[2] * c.max_vel_theta)
        self.moves += 1
        self.last_move = time.monotonic()
        self._on_move()

    def stopMove(self) -> None:
        self._enter("stopMove")
        self._base.stop()
        self.stops += 1
        self.last_stop = time.monotonic()

    def moveIsActive(self) -> bool:
        self._enter("moveIsActive")
        return any(abs(c) > 1e-9 for c in self._base.target + self._base.velocity)

    def getRobotPosition(self, use_sensors: Any) -> list[float]:
        self._enter("getRobotPosition")
        if not isinstance(use_sensors, bool):
            raise TypeError(
                f"ALMotion.getRobotPosition: useSensors must be a bool, got {use_sensors!r}"
            )
        return list(self._base.odometry(use_sensors))

    def getRobotVelocity(self) -> list[float]:
        self._enter("getRobotVelocity")
        return list(self._base.velocity)

    def getMoveConfig(self, config: Any) -> list[list[Any]]:
        """NAOqi's [[name, value], …] for "Max", "Min" or "Default"."""
        self._enter("getMoveConfig")
        which = _str("ALMotion.getMoveConfig", "config", config)
        col = {"Default": 0, "Min": 1, "Max": 2}
        if which not in col:
            raise ValueError(
                f"ALMotion.getMoveConfig: config must be Default, Min or Max, got {which!r}"
            )
        if which == "Default":
            return [[k, v] for k, v in self._base.config.as_naoqi().items()]
        return [[k, r[col[which]]] for k, r in MOVE_CONFIG_RANGES.items()]


class ALVideoDevice:
    """Subscriptions to the head camera: ``subscribeCamera`` → a handle, ``getImageRemote``
    (the ALImage), ``releaseImage``, ``unsubscribe``."""

    def __init__(
        self,
        camera: HeadCamera,
        faults: Faults,
        scene_view: Callable[[], tuple[tuple[float, float, float], Any, Any]],
    ) -> None:
        self._camera = camera
        self._faults = faults
        self._view = scene_view
        self._subs: dict[str, tuple[int, int, int, int]] = {}
        self._lock = threading.Lock()

    def subscribeCamera(
        self, name: Any, camera: Any, resolution: Any, colorspace: Any, fps: Any
    ) -> str:
        call = "ALVideoDevice.subscribeCamera"
        self._faults.apply("subscribeCamera")
        base = _str(call, "name", name)
        cam, res = _int(call, "cameraIndex", camera), _int(call, "resolution", resolution)
        space, rate = _int(call, "colorSpace", colorspace), _int(call, "fps", fps)
        if cam not in (TOP_CAMERA, BOTTOM_CAMERA):
            raise ValueError(f"{call}: cameraIndex must be 0 (top) or 1 (bottom), got {cam}")
        if res not in RESOLUTIONS:
            raise ValueError(f"{call}: resolution must be one of {sorted(RESOLUTIONS)}, got {res}")
        if space not in LAYERS:
            raise ValueError(f"{call}: colorSpace must be one of {sorted(LAYERS)}, got {space}")
        if not 1 <= rate <= 30:
            raise ValueError(f"{call}: fps must be in [1, 30], got {rate}")
        with self._lock:  # NAOqi suffixes a taken name with _0, _1, …
            handle, k = base, 0
            while handle in self._subs:
                handle, k = f"{base}_{k}", k + 1
            self._subs[handle] = (cam, res, space, rate)
        return handle

    def getImageRemote(self, handle: Any) -> list[Any]:
        call = "ALVideoDevice.getImageRemote"
        self._faults.apply("getImageRemote")
        h = _str(call, "handle", handle)
        with self._lock:
            if h not in self._subs:
                raise ValueError(f"{call}: no subscriber {h!r} (subscribeCamera first)")
            cam, res, space, _ = self._subs[h]
        pose, ids, people = self._view()
        rgb = self._camera.render(pose, ids, people)
        if cam == BOTTOM_CAMERA:  # looks at the floor in front: nobody's face
            rgb = np.full_like(rgb, 80)
        w, hgt = RESOLUTIONS[res]
        if (w, hgt) != (rgb.shape[1], rgb.shape[0]):
            import cv2

            rgb = np.asarray(cv2.resize(rgb, (w, hgt), interpolation=cv2.INTER_AREA), np.uint8)
        buffer, layers = encode(rgb, space)
        now = time.time()
        hfov, vfov = TOP_CAMERA_FOV
        return [
            w,
            hgt,
            layers,
            space,
            int(now),
            int((now % 1) * 1e6),
            buffer,
            cam,
            hfov / 2,
            vfov / 2,
            -hfov / 2,
            -vfov / 2,
        ]

    def releaseImage(self, handle: Any) -> bool:
        self._faults.apply("releaseImage")
        with self._lock:
            return _str("ALVideoDevice.releaseImage", "handle", handle) in self._subs

    def unsubscribe(self, handle: Any) -> bool:
        self._faults.apply("unsubscribe")
        with self._lock:
            return (
                self._subs.pop(_str("ALVideoDevice.unsubscribe", "handle", handle), None)
                is not None
            )


class ALMemory:
    """NAOqi's key-value store, as far as a client reads it: ``getData``, ``insertData``."""

    def __init__(self) -> None:
        self._data: dict[str, Any] = {"Device/SubDeviceList/Battery/Charge/Sensor/Value": 1.0}
        self._lock = threading.Lock()

    def getData(self, key: Any) -> Any:
        k = _str("ALMemory.getData", "key", key)
        with self._lock:
            if k not in self._data:
                raise KeyError(f"ALMemory.getData: no data {k!r}")
            return self._data[k]

    def insertData(self, key: Any, value: Any) -> None:
        with self._lock:
            self._data[_str("ALMemory.insertData", "key", key)] = value


def die_later(seconds: float) -> None:
    """Ends this process `seconds` from now, as a robot that goes away mid-run."""

    def _die() -> None:
        time.sleep(seconds)
        os._exit(3)

    threading.Thread(target=_die, name="emonav-die-after", daemon=True).start()


__all__ = ["ALMemory", "ALMotion", "ALVideoDevice", "Faults", "die_later"]
