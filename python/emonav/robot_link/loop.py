"""The control loop: :func:`run_navigation` runs tracker → robot state → :meth:`Navigator.step`
→ command every ``period`` (its :class:`LoopOptions`) and says how it ended in a
:class:`NavigationSummary`."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from emonav.navigation import Navigator, NavigatorStep, RobotState
from emonav.robot_link.link import Clock, RobotLink, RobotLinkError, _positive

if TYPE_CHECKING:  # emonav.face imports torch: only a loop given a smoother needs it
    from emonav.face.smoothing import FaceSmoother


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


FaceSource = Callable[[RobotState, Any, Any], Mapping[int, Any]]
"""(robot state, ids, positions) → {track id: E_f}: the robot camera's faces of a cycle."""


@dataclass(frozen=True)
class CycleRecord:
    """One control cycle of :func:`run_navigation`: t [s] on the loop's clock, the robot's
    state, the navigator's step, the tracker's ids and positions (after dropping non-finite
    rows), the faces used, and each stage's latency [ms]: ``tracking``, ``faces``,
    ``navigator`` (estimation, emotion, prediction and planning: one C++ call), ``link`` (the
    state read and the command) and the whole ``cycle``."""

    t: float
    state: RobotState
    step: NavigatorStep
    ids: Any
    positions: Any
    faces: Mapping[int, Any]
    stage_ms: Mapping[str, float]
    faces_seen: Mapping[int, Any] = field(default_factory=dict)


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


@dataclass(frozen=True)
class LoopOptions:
    """How :func:`run_navigation` runs its loop.

    period : one control cycle every this [s], > 0 and shorter than the link's command_timeout;
    tolerance : the goal's tolerance [m] (:meth:`Navigator.set_goal`); max_time : the loop stops
    after this [s], > 0; clock, sleep : the loop's time source and wait (a
    :class:`~emonav.robot_link.SimulatedClock`'s ``clock`` and ``clock.sleep`` run it without
    hardware); watchdog_thread : the link's background watchdog runs during the loop (started
    and ended there unless it was already running); on_step : ``on_step(t, state, step)`` after
    each step; face_source : ``face_source(state, ids, positions)`` gives the faces of a tracker
    that gave none (e.g. :class:`~emonav.robot_link.camera.CameraFaces`); face_smoother : an
    :class:`emonav.face.FaceSmoother` that each cycle's faces (the tracker's or face_source's)
    pass through at the cycle's time before the navigator sees them (reset when the loop
    starts; None: faces as seen); on_cycle : receives a :class:`CycleRecord` per cycle.
    """

    period: float = 0.1
    tolerance: float = 0.3
    max_time: float = 120.0
    clock: Clock = time.monotonic
    sleep: Callable[[float], None] = time.sleep
    watchdog_thread: bool = True
    on_step: Callable[[float, RobotState, NavigatorStep], None] | None = None
    face_source: FaceSource | None = None
    face_smoother: FaceSmoother | None = None
    on_cycle: Callable[[CycleRecord], None] | None = None


@dataclass
class _Tally:
    """What the loop counts as it runs (a :class:`NavigationSummary`'s fields)."""

    steps: int = 0
    blocked_steps: int = 0
    blocked: bool = False
    dropped: int = 0
    nearest: float = math.inf
    state: RobotState | None = None


def _check_arguments(
    link: RobotLink, navigator: Navigator, tracker: Callable[[float], Any], options: LoopOptions
) -> tuple[float, float]:
    """(period, max_time) checked, or ValueError / RobotLinkError naming the argument."""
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
    per = _positive(options.period, "period")
    limit = _positive(options.max_time, "max_time")
    if per >= link.command_timeout:
        raise ValueError(
            f"period ({per} s) must be shorter than the link's command_timeout "
            f"({link.command_timeout} s), or the watchdog stops the robot every cycle"
        )
    if link.stopped:
        raise RobotLinkError(f"the link is stopped ({link.stop_reason}): call reset() first")
    return per, limit


def _cycle(
    link: RobotLink,
    navigator: Navigator,
    tracker: Callable[[float], Any],
    options: LoopOptions,
    t: float,
    tally: _Tally,
) -> NavigatorStep:
    """One control cycle at t: tracker → state → faces → step → command, counted in `tally`."""
    c0 = time.perf_counter()
    ids, positions, faces = _unpack_frame(tracker(t))
    ids, positions, faces, n_bad = _drop_non_finite(ids, positions, faces)
    tally.dropped += n_bad
    c1 = time.perf_counter()
    state = tally.state = link.read_state()
    c2 = time.perf_counter()
    if options.face_source is not None and faces is None:
        faces = options.face_source(state, ids, positions)
    seen = faces
    if options.face_smoother is not None:
        options.face_smoother.update(t, faces)
        faces = options.face_smoother.faces(np.asarray(ids).reshape(-1).tolist())
    c3 = time.perf_counter()
    step = navigator.step(t, ids, positions, state, faces)
    c4 = time.perf_counter()
    tally.steps += 1
    tally.blocked = step.goal_blocked
    tally.blocked_steps += int(tally.blocked)
    for p in np.asarray(positions, dtype=np.float64).reshape(-1, 2):
        d = navigator.robot.distance_to_body(state, (float(p[0]), float(p[1])))
        tally.nearest = min(tally.nearest, d)
    if options.on_step is not None:
        options.on_step(t, state, step)
    if not step.at_goal:
        link.send_velocity(step.control[0], step.control[1], 0.0)
    c5 = time.perf_counter()
    if options.on_cycle is not None:
        stage_ms = {
            "tracking": 1e3 * (c1 - c0),
            "faces": 1e3 * (c3 - c2),
            "navigator": 1e3 * (c4 - c3),
            "link": 1e3 * (c2 - c1 + c5 - c4),
            "cycle": 1e3 * (c5 - c0),
        }
        options.on_cycle(
            CycleRecord(t, state, step, ids, positions, faces or {}, stage_ms, seen or {})
        )
    return step


def _drive(
    link: RobotLink,
    navigator: Navigator,
    tracker: Callable[[float], Any],
    options: LoopOptions,
    start: float,
    tally: _Tally,
) -> str:
    """Cycles until the goal or max_time; returns the reason (``"goal"``, ``"timeout"``,
    ``"blocked"``)."""
    clock = options.clock
    while True:
        t = clock()
        if t - start > options.max_time:
            return "blocked" if tally.blocked else "timeout"
        if link.check():
            raise RobotLinkError(f"the link stopped: {link.stop_reason}")
        step = _cycle(link, navigator, tracker, options, t, tally)
        if step.at_goal:
            return "goal"
        rest = options.period - (clock() - t)
        if rest > 0:
            options.sleep(rest)


def run_navigation(
    link: RobotLink,
    navigator: Navigator,
    tracker: Callable[[float], Any],
    goal: Any,
    options: LoopOptions | None = None,
) -> NavigationSummary:
    """Drives `link` to `goal` with `navigator`, one control cycle every ``options.period`` [s]
    (:class:`LoopOptions`; its defaults without).

    Each cycle: ``tracker(t)`` with t = ``options.clock()`` → ``(ids, positions[, faces])``
    (world frame; rows with non-finite positions are dropped and counted);
    ``link.read_state()``; the faces of ``options.face_source`` if the tracker gave none,
    through ``options.face_smoother`` if given; ``navigator.step(t, ...)``;
    ``link.send_velocity(*step.control)``; ``options.on_step`` and ``options.on_cycle`` if
    given; then ``options.sleep`` the rest of the period. The
    navigator's robot must be holonomic (its control is a world velocity) and the period
    shorter than the link's command_timeout.

    The robot is stopped when the goal is reached, when ``options.max_time`` [s] passes, on
    KeyboardInterrupt (all three return a :class:`NavigationSummary`) and on any other exception,
    which is re-raised after stopping (a dropped link or a latched watchdog raises
    :class:`RobotLinkError`).
    """
    opts = LoopOptions() if options is None else options
    if not isinstance(opts, LoopOptions):
        raise ValueError(f"options must be a LoopOptions, got {options!r}")
    if opts.face_smoother is not None:
        from emonav.face.smoothing import FaceSmoother

        if not isinstance(opts.face_smoother, FaceSmoother):
            raise ValueError(
                f"face_smoother must be an emonav.face.FaceSmoother, got {opts.face_smoother!r}"
            )
    per, limit = _check_arguments(link, navigator, tracker, opts)
    opts = replace(opts, period=per, max_time=limit)
    navigator.set_goal(goal, tolerance=opts.tolerance)
    if opts.face_smoother is not None:
        opts.face_smoother.reset()  # one smoother per loop: a run starts with no face history
    own_thread = opts.watchdog_thread and not link.watchdog_running
    if own_thread:
        link.start_watchdog()
    tally = _Tally()
    start = opts.clock()
    reason = "timeout"
    try:
        reason = _drive(link, navigator, tracker, opts, start, tally)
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
        time=opts.clock() - start,
        reached=reason == "goal",
        reason=reason,
        steps=tally.steps,
        blocked_steps=tally.blocked_steps,
        min_pedestrian_distance=tally.nearest,
        dropped=tally.dropped,
        final_state=tally.state,
    )


__all__ = [
    "CycleRecord",
    "FaceSource",
    "LoopOptions",
    "NavigationSummary",
    "run_navigation",
]
