"""`emonav run`: the whole system on a robot — an overhead tracker (a video or camera, a
replayed scene, or the emulator's own crowd), optionally the robot's head camera for faces, the
Navigator, and Pepper over NAOqi (a real one, ``emonav pepper-sim``, or an emulator started
here) — with a log line per cycle and the robot stopped at the goal, on Ctrl-C, on a stale
tracker and on any error."""

from __future__ import annotations

import json
import math
import os
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from emonav.navigation import Navigator, RobotState, make_robot
from emonav.robot_link.link import RobotLink, RobotLinkError
from emonav.robot_link.loop import CycleRecord, LoopOptions, NavigationSummary, run_navigation

#: A tracker whose newest frame is older than this stops the robot [s] (issue #17).
STALE_AFTER = 0.5

Frame = tuple[Any, Any]


class StaleTrackerError(RuntimeError):
    """The tracker gave no new frame for longer than it may."""


class LiveTracker:
    """A tracker of run_navigation's kind (t → (ids, positions)) over a frame source
    ``poll() → (monotonic time of its newest frame, ids, positions) | None``, raising
    :class:`StaleTrackerError` when that frame is older than `stale_after` [s]."""

    def __init__(
        self, poll: Callable[[], tuple[float, Any, Any] | None], *, stale_after: float = STALE_AFTER
    ) -> None:
        self._poll = poll
        self._stale_after = stale_after
        self._started = time.monotonic()

    def __call__(self, t: float) -> Frame:
        got = self._poll()
        now = time.monotonic()
        if got is None:
            if now - self._started > self._stale_after:
                raise StaleTrackerError(
                    f"stale tracker: no frame at all for {now - self._started:.2f} s"
                )
            return np.zeros(0, dtype=np.int64), np.zeros((0, 2))
        stamp, ids, xy = got
        if now - stamp > self._stale_after:
            raise StaleTrackerError(
                f"stale tracker: no frame for {now - stamp:.2f} s (limit {self._stale_after} s)"
            )
        return ids, xy


class SceneReplay:
    """A scene's tracks replayed in real time from `start` (scene time, default its first
    frame): ``poll()`` for :class:`LiveTracker`; after the scene's end there is no new frame."""

    def __init__(
        self, scene: Any, start: float | None = None, *, frame_period: float | None = None
    ) -> None:
        from emonav.replay import tracks_of

        self._tracks = tracks_of(scene)
        self._start = float(self._tracks.start_time if start is None else start)
        self._dt = float(frame_period or scene.time_step)
        self._t0: float | None = None

    def poll(self) -> tuple[float, Any, Any] | None:
        now = time.monotonic()
        if self._t0 is None:
            self._t0 = now
        t = self._start + (now - self._t0)
        end = float(self._tracks.end_time)
        if t > end:  # the recording is over: its last frame ages
            return self._t0 + (end - self._start), *self._tracks.at(end)
        frame_t = self._start + math.floor((t - self._start) / self._dt) * self._dt
        ids, xy = self._tracks.at(frame_t)
        return self._t0 + (frame_t - self._start), ids, xy


class SimCrowd:
    """The emulator's own crowd (EmonavSim.people over the robot's qi session)."""

    def __init__(self, session: Any) -> None:
        try:
            self._sim = session.service("EmonavSim")
        except Exception as exc:
            raise ValueError(
                f"--tracks sim needs the NAOqi emulator (emonav pepper-sim): {exc}"
            ) from None

    def poll(self) -> tuple[float, Any, Any] | None:
        _t, ids, xs, ys = self._sim.people()
        xy = np.column_stack([xs, ys]) if len(ids) else np.zeros((0, 2))
        return time.monotonic(), np.asarray(ids, dtype=np.int64), xy


class VideoTracker:
    """The overhead tracker on a video, folder of frames or camera (emonav.perception): frames
    read and tracked on a thread at the source's frame rate; ``poll()`` gives the newest."""

    def __init__(
        self, source: str, homography: Any, detector: str = "fused", *, first_frame: float = 60.0
    ) -> None:
        from emonav import _core
        from emonav.perception.pipeline import _perception
        from emonav.perception.source import resolve_source

        spec = resolve_source(source)
        self._perception = _perception(detector, homography, None)
        self._frames = _core.FrameSource(spec.path, spec.fps or 0.0)
        fps = float(self._frames.info.fps)
        self._period = 0.0 if spec.is_camera or not fps > 0 else 1.0 / fps
        self._latest: tuple[float, Any, Any] | None = None
        self.error: BaseException | None = None
        self.ms_per_frame: list[float] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="emonav-tracker", daemon=True)
        self._thread.start()
        # The detector's first frame takes longer (loading, warming up): wait for it here, so
        # the loop's 0.5 s staleness applies from the first frame on.
        deadline = time.monotonic() + first_frame
        while self._latest is None and self.error is None and time.monotonic() < deadline:
            if not self._thread.is_alive():
                break
            time.sleep(0.02)
        if self._latest is None:
            self.close()
            why = f": {self.error}" if self.error is not None else ""
            raise RuntimeError(f"{source}: the tracker gave no frame within {first_frame} s{why}")

    def _run(self) -> None:
        t0 = time.monotonic()
        n = 0
        try:
            while not self._stop.is_set():
                got = self._frames.read()
                if got is None:
                    return  # the video is over: frames age, the loop sees a stale tracker
                _, t, image = got
                c = time.perf_counter()
                out = self._perception.process(image, t)
                self.ms_per_frame.append(1e3 * (time.perf_counter() - c))
                k = len(out.ids)
                self._latest = (
                    time.monotonic(),
                    np.asarray(out.ids, dtype=np.int64),
                    np.asarray(out.positions, dtype=float).reshape(k, 2),
                )
                n += 1
                wait = t0 + n * self._period - time.monotonic()
                if wait > 0 and self._stop.wait(wait):
                    return
        except BaseException as exc:  # handed to the loop, which stops the robot
            self.error = exc

    def poll(self) -> tuple[float, Any, Any] | None:
        if self.error is not None:
            raise RuntimeError(f"the tracker failed: {self.error}") from self.error
        return self._latest

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5)


class DryRunLink(RobotLink):
    """Reads the robot's state through `inner` and never commands it (``emonav run
    --dry-run``): the loop plans as it would drive."""

    def __init__(self, inner: RobotLink) -> None:
        super().__init__(command_timeout=inner.command_timeout)
        self.inner = inner

    def _read_state_raw(self) -> RobotState:
        return self.inner.read_state()

    def _move(self, vx_R: float, vy_R: float, wz: float) -> None:
        pass

    def _stop_motion(self) -> None:
        pass


@dataclass
class RunLog:
    """Every cycle as a JSON line (state, command, people, labels, faces used and faces seen,
    stage latencies),
    then one line saying how the run ended. Written to PATH.partial as the run goes (a killed
    run keeps its record) and renamed to PATH when it ends."""

    path: Path | None
    stage_ms: dict[str, list[float]] = field(default_factory=dict)
    cycles: int = 0
    _file: Any = None

    def __post_init__(self) -> None:
        if self.path is not None:
            self.path = Path(self.path)
            if self.path.is_dir():
                raise ValueError(f"--log {self.path}: is a folder, not a file")
            if not self.path.parent.is_dir():
                raise FileNotFoundError(f"--log {self.path}: no folder {self.path.parent}")
            self._file = open(self._partial, "w", encoding="utf-8")

    @property
    def _partial(self) -> Path:
        assert self.path is not None
        return self.path.with_name(self.path.name + ".partial")

    def cycle(self, rec: CycleRecord) -> None:
        self.cycles += 1
        for k, v in rec.stage_ms.items():
            self.stage_ms.setdefault(k, []).append(v)
        if self._file is None:
            return
        ped = rec.step.pedestrians
        pos = np.asarray(rec.positions, dtype=float).reshape(-1, 2)
        line = {
            "t": rec.t,
            "state": {
                "position": list(rec.state.position),
                "velocity": list(rec.state.velocity),
                "heading": rec.state.heading,
            },
            "command": [float(c) for c in rec.step.control],
            "at_goal": bool(rec.step.at_goal),
            "people": [
                [int(i), float(p[0]), float(p[1])]
                for i, p in zip(np.asarray(rec.ids).tolist(), pos, strict=True)
            ],
            "labels": {
                str(int(i)): str(lab)
                for i, lab in zip(ped.id.tolist(), list(ped.label), strict=True)
            },
            "faces": {str(k): [float(x) for x in v] for k, v in rec.faces.items()},
            "faces_seen": {str(k): [float(x) for x in v] for k, v in rec.faces_seen.items()},
            "stage_ms": {k: round(v, 3) for k, v in rec.stage_ms.items()},
        }
        self._file.write(json.dumps(line) + "\n")
        self._file.flush()

    def end(self, record: dict[str, Any]) -> None:
        if self._file is None:
            return
        self._file.write(json.dumps({"end": record}) + "\n")
        self._file.close()
        self._file = None
        assert self.path is not None
        os.replace(self._partial, self.path)


def format_stages(stage_ms: dict[str, list[float]], cycles: int, seconds: float) -> str:
    """Each stage's median and 95th-percentile latency [ms] and the loop's rate [Hz]."""
    rows = [f"{'stage':<10}  median ms  p95 ms"]
    for k, v in stage_ms.items():
        a = np.asarray(v)
        rows.append(f"{k:<10}  {np.median(a):9.2f}  {np.percentile(a, 95):6.2f}")
    rate = cycles / seconds if seconds > 0 else 0.0
    rows.append(f"loop rate: {rate:.1f} Hz over {cycles} cycles")
    return "\n".join(rows)


def pepper_navigator() -> Navigator:
    """A Navigator planning for Pepper's base as NAOqi moves it: the holonomic disc at Pepper's
    default MaxVelXY (0.35 m/s) and MaxAccXY (0.3 m/s²), not the paper's 0.83 m/s."""
    from emonav.naoqi.base import MoveConfig

    c = MoveConfig()
    return Navigator(make_robot("holonomic", max_speed=c.max_vel_xy, max_accel=c.max_acc_xy))


def run_robot(
    link: RobotLink,
    tracker: Callable[[float], Any],
    goal: tuple[float, float],
    *,
    navigator: Navigator | None = None,
    face_source: Any = None,
    face_smoother: Any = None,
    max_time: float = 120.0,
    period: float = 0.1,
    log: RunLog | None = None,
) -> tuple[NavigationSummary | None, str, RunLog]:
    """Runs the loop; returns (summary or None on an error, the reason, the log). The robot is
    stopped whatever happens; an error's reason is its message (the log's last line says so).
    face_smoother : an emonav.face.FaceSmoother for the faces (LoopOptions.face_smoother)."""
    log = log or RunLog(None)
    nav = navigator or pepper_navigator()
    summary: NavigationSummary | None = None
    try:
        options = LoopOptions(
            period=period,
            max_time=max_time,
            face_source=face_source,
            face_smoother=face_smoother,
            on_cycle=log.cycle,
        )
        summary = run_navigation(link, nav, tracker, goal, options)
        reason = summary.reason
    except (RobotLinkError, StaleTrackerError, RuntimeError, ValueError, OSError) as exc:
        reason = f"{type(exc).__name__}: {exc}"
    finally:
        try:
            link.stop()
        except RobotLinkError:
            pass
    log.end(
        {
            "reason": reason,
            "reached": bool(summary and summary.reached),
            "stop_reason": link.stop_reason,
            "stop_confirmed": link.stop_confirmed,
            "cycles": log.cycles,
        }
    )
    return summary, reason, log


__all__ = [
    "STALE_AFTER",
    "DryRunLink",
    "LiveTracker",
    "RunLog",
    "SceneReplay",
    "SimCrowd",
    "StaleTrackerError",
    "VideoTracker",
    "format_stages",
    "pepper_navigator",
    "run_robot",
]
