"""The emulator: :class:`Emulator` builds Pepper's base, head camera and crowd and serves
ALMotion, ALVideoDevice, ALMemory and EmonavSim over real libqi (``qi``); :class:`EmulatorProcess`
runs it as a subprocess on a free loopback port (tests, ``bench perf``, ``emonav run --robot
sim``) and always ends it."""

from __future__ import annotations

import importlib
import math
import os
import queue
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Sequence
from types import TracebackType
from typing import Any

import numpy as np

from emonav.naoqi.base import MoveConfig, PepperBase
from emonav.naoqi.camera import HeadCamera, Image
from emonav.naoqi.services import ALMemory, ALMotion, ALVideoDevice, Faults, die_later

READY = "pepper-sim: listening on "
#: Collision radii [m]: Pepper's base as the replay benchmark's robot disc, and a pedestrian's
#: body (emonav.replay.RobotConfig's defaults).
ROBOT_RADIUS, PEDESTRIAN_RADIUS = 0.3, 0.25
#: A collision is the base's when it moves faster than this [m/s], and "appeared" when the
#: person's track is younger than APPEARED [s] (the replay benchmark's ReplayParams moving_speed
#: and attribution_window: the robot had less than that to see them).
MOVING_SPEED, APPEARED = 0.05, 1.0


def import_qi(*, quiet: bool = True) -> Any:
    """The `qi` module; `quiet`: libqi logs errors only (not each registered service)."""
    try:
        qi = importlib.import_module("qi")
    except ImportError as exc:
        raise ImportError(
            "the NAOqi emulator needs the `qi` package (libqi-python): "
            f"pip install 'emonav[pepper]' ({exc})"
        ) from exc
    if quiet:
        qi.logging.setLevel(qi.logging.ERROR)
    return qi


class Crowd:
    """People replayed from a scene in real time: scene time = `start` + seconds since the
    crowd started; nobody before the scene's start or after its end."""

    def __init__(self, scene: Any = None, start: float | None = None) -> None:
        self._tracks = None
        self._t0 = time.monotonic()
        self._start = 0.0
        self._first: dict[int, float] = {}  # each person's first scene time
        if scene is not None:
            from emonav.replay import tracks_of

            self._tracks = tracks_of(scene)
            # Rows are sorted by time: each id's first row is its first appearance.
            ids, first_row = np.unique(scene.ped_id, return_index=True)
            self._first = dict(zip(ids.tolist(), scene.t[first_row].tolist(), strict=True))
            self._start = float(self._tracks.start_time if start is None else start)

    def scene_time(self, mono: float | None = None) -> float:
        return self._start + ((time.monotonic() if mono is None else mono) - self._t0)

    def age(self, person: int, t: float) -> float:
        """How long person `person` has been in the scene at scene time `t` [s]."""
        return t - self._first.get(person, t)

    def at(self, mono: float | None = None) -> tuple[float, Any, Any]:
        """(scene time [s], ids (N,), positions (N, 2) in W) now, or at monotonic `mono`."""
        t = self.scene_time(mono)
        if self._tracks is None:
            return t, np.zeros(0, dtype=np.int64), np.zeros((0, 2))
        ids, xy = self._tracks.at(t)
        return t, ids, xy


class Emulator:
    """Pepper's base, head camera and a crowd, and the services that serve them.

    start : the base's pose in W (x, y, θ); the odometry frame O is there
    scene / scene_start : the crowd (any Scene) and the scene time it starts at (default its
    first frame); faces / video : the camera's face photos or video (see HeadCamera)
    """

    def __init__(
        self,
        *,
        start: tuple[float, float, float] = (0.0, 0.0, 0.0),
        scene: Any = None,
        scene_start: float | None = None,
        faces: Sequence[Image] = (),
        video: str | None = None,
        config: MoveConfig | None = None,
        drift_scale: float = 0.0,
        drift_yaw: float = 0.0,
        faults: Faults | None = None,
    ) -> None:
        self.crowd = Crowd(scene, scene_start)
        self.faults = faults or Faults()
        self.collisions = 0  # while the base moves (above MOVING_SPEED)
        self.collisions_appeared = 0  # of which with a person seen for less than APPEARED
        self.collisions_standing = 0  # people walking into the base at rest
        self.min_distance = math.inf
        self._touching: set[int] = set()
        self._stats_lock = threading.Lock()
        self.base = PepperBase(
            start=start,
            config=config or MoveConfig(),
            drift_scale=drift_scale,
            drift_yaw=drift_yaw,
            on_substep=self._substep,
        )
        self.camera = HeadCamera(faces=faces, video=video)
        self._dying = False
        self.motion = ALMotion(self.base, self.faults, self._first_move)
        self.video = ALVideoDevice(self.camera, self.faults, self._view)
        self.memory = ALMemory()
        self.session: Any = None
        self.url = ""
        self._stopped = threading.Event()
        self._ticker = threading.Thread(target=self._tick, name="emonav-sim-tick", daemon=True)

    # -- the simulation ------------------------------------------------------------------

    def _substep(self, mono: float, x: float, y: float, speed: float) -> None:
        t, ids, xy = self.crowd.at(mono)
        if len(xy) == 0:
            self._touching = set()
            return
        d = np.hypot(xy[:, 0] - x, xy[:, 1] - y) - ROBOT_RADIUS
        touching = {int(i) for i in ids[d < PEDESTRIAN_RADIUS]}
        with self._stats_lock:
            self.min_distance = min(self.min_distance, float(d.min()))
            for person in touching - self._touching:  # each contact counted once, as it begins
                if speed <= MOVING_SPEED:
                    self.collisions_standing += 1
                    continue
                self.collisions += 1
                if self.crowd.age(person, t) < APPEARED:
                    self.collisions_appeared += 1
            self._touching = touching

    def _tick(self) -> None:
        while not self._stopped.wait(0.02):  # the base moves (and is checked) unasked
            self.base.advance()

    def _first_move(self) -> None:
        if self.faults.die_after is not None and not self._dying:
            self._dying = True
            die_later(self.faults.die_after)

    def _view(self) -> tuple[tuple[float, float, float], Any, Any]:
        _, ids, xy = self.crowd.at()
        return self.base.true_pose, ids, xy

    def people(self) -> list[Any]:
        """[scene time, ids, xs, ys] of the crowd now (EmonavSim.people)."""
        t, ids, xy = self.crowd.at()
        return [
            t,
            [int(i) for i in ids],
            [float(v) for v in xy[:, 0]],
            [float(v) for v in xy[:, 1]],
        ]

    def stats(self) -> dict[str, Any]:
        # The base's lock is taken before the stats' one (in _substep): read the base first.
        target = list(self.base.target)
        speed = math.hypot(*self.base.velocity[:2])
        with self._stats_lock:
            return {
                "collisions": self.collisions,  # while moving
                "collisions_appeared": self.collisions_appeared,
                "collisions_standing": self.collisions_standing,
                "min_distance": self.min_distance,  # inf: nobody was ever there
                "moves": self.motion.moves,
                "stops": self.motion.stops,
                "last_move": self.motion.last_move,
                "last_stop": self.motion.last_stop,
                "target": target,
                "speed": speed,
            }

    def set_fault(self, name: Any, value: Any) -> None:
        """EmonavSim.setFault: "latency" [s], "drop" [0, 1], "methods" (comma-separated)."""
        if name == "latency":
            v = float(value)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"EmonavSim.setFault: latency must be finite and >= 0, got {v}")
            self.faults.latency = v
        elif name == "drop":
            v = float(value)
            if not 0 <= v <= 1:
                raise ValueError(f"EmonavSim.setFault: drop must be in [0, 1], got {v}")
            self.faults.drop = v
        elif name == "methods":
            self.faults.methods = frozenset(m for m in str(value).split(",") if m)
        else:
            raise ValueError(f"EmonavSim.setFault: unknown fault {name!r} (latency, drop, methods)")

    # -- serving ---------------------------------------------------------------------------

    def listen(self, url: str = "tcp://127.0.0.1:0") -> str:
        """Serves the services at `url` (port 0: a free one); returns the URL listened on."""
        qi = import_qi()
        session = qi.Session()
        try:
            session.listenStandalone(url)
        except RuntimeError as exc:
            raise ValueError(f"--listen {url}: cannot listen there ({exc})") from None
        void, dyn = qi.Void, qi.Dynamic
        motion_api = {
            "wakeUp": (void, 0),
            "rest": (void, 0),
            "robotIsWakeUp": (qi.Bool, 0),
            "moveInit": (void, 0),
            "move": (void, 3),
            "moveToward": (void, 3),
            "stopMove": (void, 0),
            "moveIsActive": (qi.Bool, 0),
            "getRobotPosition": (dyn, 1),
            "getRobotVelocity": (dyn, 0),
            "getMoveConfig": (dyn, 1),
        }
        video_api = {
            "subscribeCamera": (qi.String, 5),
            # The frame must travel in a raw-buffer slot: bytes in an untyped one arrive as a str.
            "getImageRemote": ("(iiiiiiriffff)", 1),
            "releaseImage": (qi.Bool, 1),
            "unsubscribe": (qi.Bool, 1),
        }
        sim_api: dict[str, tuple[Any, int, Callable[..., Any]]] = {
            "truePose": (dyn, 0, lambda: list(self.base.true_pose)),
            "people": (dyn, 0, self.people),
            "getStats": (dyn, 0, self.stats),
            "setFault": (void, 2, self.set_fault),
            "shutdown": (void, 0, self.shutdown),
        }
        session.registerService(
            "ALMotion",
            _qi_object(
                qi,
                "ALMotion",
                {n: (r, k, getattr(self.motion, n)) for n, (r, k) in motion_api.items()},
            ),
        )
        session.registerService(
            "ALVideoDevice",
            _qi_object(
                qi,
                "ALVideoDevice",
                {n: (r, k, getattr(self.video, n)) for n, (r, k) in video_api.items()},
            ),
        )
        session.registerService(
            "ALMemory",
            _qi_object(
                qi,
                "ALMemory",
                {
                    "getData": (dyn, 1, self.memory.getData),
                    "insertData": (void, 2, self.memory.insertData),
                },
            ),
        )
        session.registerService("EmonavSim", _qi_object(qi, "EmonavSim", sim_api))
        self.session = session
        self.url = str(session.endpoints()[0])
        self._ticker.start()
        return self.url

    def shutdown(self) -> None:
        self._stopped.set()

    def wait(self) -> None:
        """Blocks until :meth:`shutdown` (EmonavSim.shutdown, SIGTERM, Ctrl-C)."""
        try:
            while not self._stopped.wait(0.2):
                pass
        finally:
            self.close()

    def close(self) -> None:
        self._stopped.set()
        if self.session is not None:
            try:
                self.session.close()
            except RuntimeError:
                pass
            self.session = None


def _qi_object(qi: Any, name: str, api: dict[str, tuple[Any, int, Callable[..., Any]]]) -> Any:
    """A qi service object: each method takes `nargs` untyped (qi.Dynamic) arguments, so the
    implementation sees what the caller really sent and validates it; calls run concurrently
    (qi.multiThreaded), as NAOqi's own services do: a stopMove is served while a slow
    getRobotPosition is in flight."""
    members: dict[str, Any] = {}
    for method, (ret, nargs, fn) in api.items():
        members[method] = qi.bind(ret, [qi.Dynamic] * nargs, methodName=method)(_arity(fn, nargs))
    return qi.multiThreaded()(type(name, (), members))()


def _arity(fn: Callable[..., Any], n: int) -> Callable[..., Any]:
    # qi reads a method's arity from its signature: spell it out rather than *args.
    if n == 0:
        return lambda self: fn()
    if n == 1:
        return lambda self, a: fn(a)
    if n == 2:
        return lambda self, a, b: fn(a, b)
    if n == 3:
        return lambda self, a, b, c: fn(a, b, c)
    if n == 5:
        return lambda self, a, b, c, d, e: fn(a, b, c, d, e)
    raise ValueError(f"no arity {n}")  # pragma: no cover


def serve(emulator: Emulator, url: str, *, announce: Callable[[str], None] = print) -> None:
    """Listens at `url`, announces ``pepper-sim: listening on URL`` and serves until SIGTERM,
    Ctrl-C or EmonavSim.shutdown."""
    listened = emulator.listen(url)
    signal.signal(signal.SIGTERM, lambda *_: emulator.shutdown())
    announce(f"{READY}{listened}")
    sys.stdout.flush()
    try:
        emulator.wait()
    except KeyboardInterrupt:
        emulator.close()


class EmulatorProcess:
    """``emonav pepper-sim`` as a subprocess on a free loopback port; a context manager that
    always ends it (SIGTERM, then SIGKILL). `args` are pepper-sim's options (not --listen)."""

    def __init__(self, args: Sequence[str] = (), *, ready_timeout: float = 60.0) -> None:
        self.args = list(args)
        self.url = ""
        self._ready_timeout = ready_timeout
        self.proc: subprocess.Popen[str] | None = None
        self._lines: queue.Queue[str] = queue.Queue()

    def start(self) -> str:
        cmd = [
            sys.executable,
            "-m",
            "emonav",
            "pepper-sim",
            "--listen",
            "tcp://127.0.0.1:0",
            *self.args,
        ]
        env = {**os.environ, "PYTHONUNBUFFERED": "1"}
        self.proc = subprocess.Popen(
            cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env
        )
        threading.Thread(target=self._read, daemon=True).start()
        deadline = time.monotonic() + self._ready_timeout
        seen: list[str] = []
        while time.monotonic() < deadline:
            try:
                line = self._lines.get(timeout=0.1)
            except queue.Empty:
                if self.proc.poll() is not None:
                    break
                continue
            seen.append(line)
            if line.startswith(READY):
                self.url = line[len(READY) :].strip()
                return self.url
        self.kill()
        tail = "".join(seen[-5:])
        raise RuntimeError(f"pepper-sim did not start: {tail.strip() or 'no output'}")

    def _read(self) -> None:
        assert self.proc is not None and self.proc.stdout is not None
        for line in self.proc.stdout:
            self._lines.put(line)

    @property
    def alive(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def kill(self) -> None:
        """Ends the emulator now (SIGKILL): the robot going away mid-run."""
        if self.proc is not None and self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(timeout=10)

    def close(self) -> None:
        if self.proc is None:
            return
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.kill()
        if self.proc.stdout is not None:
            self.proc.stdout.close()

    def __enter__(self) -> EmulatorProcess:
        self.start()
        return self

    def __exit__(
        self, et: type[BaseException] | None, e: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()


__all__ = ["READY", "Crowd", "Emulator", "EmulatorProcess", "import_qi", "serve"]
