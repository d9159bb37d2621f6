"""`emonav bench perf`'s Pepper figures, over real libqi on loopback against the emulator
(emonav.naoqi) in this process:

- ``naoqi_move_rtt_ms``: one ``ALMotion.move`` through :class:`PepperLink`'s timed call, sent
  and answered (median over 200);
- ``run_cycle_ms_20peds``: one cycle of the control loop (tracker, state read, Navigator, command)
  with 20 people replayed in real time, no camera (median over the cycles of a 3 s run at 10 Hz);
  ``run_cycle_ms_20peds_camera``: the same with the head camera at 640×480 (frame over the wire,
  face detection, classification, association);
- ``link_loss_stop_ms``: from the last command to the emulator's receiving ``stopMove`` while a
  state read hangs (1 s of injected latency: the link's lock is held), the watchdog's thread
  stopping the base (command_timeout 0.3 s; median over `repeats`).
"""

from __future__ import annotations

import math
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np


def crossing_crowd(n: int = 20, seconds: float = 120.0, seed: int = 3) -> Any:
    """`n` people walking back and forth across a 10 m × 10 m square ahead of the origin at
    0.8–1.3 m/s, everyone present all the time (a Scene, rows every 0.4 s)."""
    from emonav.datasets import Scene

    rng = np.random.default_rng(seed)
    t = np.arange(0.0, seconds, 0.4)
    centre = np.column_stack([rng.uniform(2, 10, n), rng.uniform(-5, 5, n)])
    angle = rng.uniform(0, 2 * np.pi, n)
    speed = rng.uniform(0.8, 1.3, n)
    rows = []
    for i in range(n):
        d = np.array([math.cos(angle[i]), math.sin(angle[i])])
        phase = (speed[i] * t) % 16.0  # there and back over 8 m
        s = np.where(phase < 8.0, phase, 16.0 - phase) - 4.0
        xy = centre[i] + s[:, None] * d
        rows.append(np.column_stack([t, np.full_like(t, i), xy]))
    a = np.concatenate(rows)
    return Scene(
        name="crossing20",
        source=Path("crossing20"),
        t=a[:, 0],
        ped_id=a[:, 1].astype(np.int64),
        x=a[:, 2],
        y=a[:, 3],
        time_step=0.4,
    )


def _cycle_ms(url: str, scene: Any, camera: bool) -> float:
    from emonav.robot_link.pepper import connect
    from emonav.robot_link.run import LiveTracker, RunLog, SceneReplay, run_robot

    link = connect(url)
    faces = None
    try:
        if camera:
            from emonav.robot_link.camera import CameraFaces, PepperCamera

            faces = CameraFaces(PepperCamera(link.session))
        log = RunLog(None)
        run_robot(
            link,
            LiveTracker(SceneReplay(scene).poll),
            (30.0, 0.0),
            face_source=faces,
            max_time=3.0,
            log=log,
        )
        return float(np.median(log.stage_ms["cycle"]))
    finally:
        if faces is not None:
            faces.camera.close()
        link.close()


def perf_figures(repeats: int = 5) -> tuple[dict[str, float], str]:
    """The figures, and a note (why some are missing)."""
    try:
        import qi  # noqa: F401
    except ImportError:
        return {}, "no Pepper figures: qi is not installed (pip install 'emonav[pepper]')"
    from emonav.naoqi.server import Emulator
    from emonav.robot_link.pepper import connect

    scene = crossing_crowd()
    emu = Emulator(scene=scene)
    url = emu.listen("tcp://127.0.0.1:0")
    out: dict[str, float] = {}
    note = "loopback, the emulator in this process"
    try:
        link = connect(url)
        rtt = []
        for _ in range(200):
            t0 = time.perf_counter()
            link._call("move", 0.0, 0.0, 0.0)
            rtt.append(time.perf_counter() - t0)
        link.close()
        out["naoqi_move_rtt_ms"] = 1e3 * float(np.median(rtt))
        out["run_cycle_ms_20peds"] = _cycle_ms(url, scene, camera=False)
        try:
            out["run_cycle_ms_20peds_camera"] = _cycle_ms(url, scene, camera=True)
        except ImportError as exc:
            note += f"; no camera figure, the face channel does not import ({exc})"
        gaps = []
        for _ in range(max(1, min(repeats, 5))):
            emu.faults.latency = 0.0
            link = connect(url, command_timeout=0.3, call_timeout=2.0)
            link.read_state()
            emu.faults.methods = frozenset({"getRobotPosition"})
            emu.faults.latency = 1.0
            link.start_watchdog()
            link.send_velocity(0.3, 0.0)
            reader = threading.Thread(target=link.read_state)
            reader.start()
            reader.join()
            gaps.append(emu.motion.last_stop - emu.motion.last_move)
            emu.faults.latency = 0.0
            emu.faults.methods = frozenset()
            link.close()
        out["link_loss_stop_ms"] = 1e3 * float(np.median(gaps))
    finally:
        emu.close()
    return out, note


__all__ = ["crossing_crowd", "perf_figures"]
