"""`emonav run`: the whole system on Pepper (or its emulator), from the command line."""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import Any

from emonav.perception.source import VIDEO_SUFFIXES


def _point(flag: str, n_max: int = 2) -> Any:
    def parse(text: str) -> tuple[float, ...]:
        try:
            v = tuple(float(x) for x in text.split(","))
        except ValueError:
            raise argparse.ArgumentTypeError(f"{flag} must be X,Y numbers, got {text!r}") from None
        if not 2 <= len(v) <= n_max or not all(math.isfinite(x) for x in v):
            want = "X,Y" if n_max == 2 else "X,Y[,THETA]"
            raise argparse.ArgumentTypeError(f"{flag} must be {want}, finite, got {text!r}")
        return v

    return parse


def _is_video(source: str, homography: Path | None) -> bool:
    p = Path(source)
    if source.isdigit() or p.suffix.lower() in VIDEO_SUFFIXES:
        return True
    return p.is_dir() and (p / "seqinfo.ini").is_file() and homography is not None


def _check_run_args(args: argparse.Namespace) -> None:
    if not (math.isfinite(args.max_time) and args.max_time > 0):
        raise ValueError(f"--max-time must be finite and > 0 s, got {args.max_time}")
    if not (math.isfinite(args.stale_after) and 0 < args.stale_after <= 10):
        raise ValueError(f"--stale-after must be in (0, 10] s, got {args.stale_after}")
    if not (math.isfinite(args.face_half_life) and args.face_half_life >= 0):
        raise ValueError(
            f"--face-half-life must be finite and ≥ 0 s (0: off), got {args.face_half_life}"
        )


def _robot_url(args: argparse.Namespace, start: Any, scene: Any) -> tuple[str, Any]:
    """(NAOqi URL, the emulator started for --robot sim or None)."""
    if args.robot == "sim":
        from emonav.naoqi.server import Emulator

        emulator = Emulator(start=start, scene=scene)
        url = emulator.listen("tcp://127.0.0.1:0")
        print(f"run: emulator listening on {url}", file=sys.stderr)
        return url, emulator
    if "://" not in args.robot:
        raise ValueError(f"--robot must be tcp://HOST:PORT or sim, got {args.robot!r}")
    return args.robot, None


def _tracker_poll(
    args: argparse.Namespace, link: Any, scene: Any, emulated_scene: bool, closers: list[Any]
) -> Any:
    """The tracker's poll: the emulator's crowd, a recorded scene replayed, or a video tracked."""
    from emonav.robot_link.run import SceneReplay, SimCrowd, VideoTracker

    if args.tracks == "sim" or emulated_scene:
        return SimCrowd(link.session).poll
    if scene is not None:
        return SceneReplay(scene).poll
    from emonav.perception.cli import load_homography

    if args.homography is None:
        raise ValueError(f"--tracks {args.tracks} is a video: give --homography H")
    video = VideoTracker(args.tracks, load_homography(args.homography), args.detector)
    closers.append(video)
    return video.poll


def _camera_faces(args: argparse.Namespace, link: Any, closers: list[Any]) -> Any:
    """The robot camera's faces with --camera, else None."""
    if not args.camera:
        return None
    from emonav.robot_link.camera import CameraFaces, PepperCamera

    camera = PepperCamera(link.session)
    closers.append(camera)
    return CameraFaces(camera)


def _face_smoother(args: argparse.Namespace) -> Any:
    """The camera faces' smoother with --camera and --face-half-life > 0, else None."""
    if not args.camera or args.face_half_life == 0:
        return None
    from emonav.face.smoothing import FaceSmoother

    return FaceSmoother(half_life=args.face_half_life)


def _report(args: argparse.Namespace, reason: str, seconds: float, log: Any, emulator: Any) -> None:
    from emonav.robot_link.run import format_stages

    print(f"run: {reason} after {seconds:.1f} s")
    if log.cycles:
        print(format_stages(log.stage_ms, log.cycles, seconds))
    if emulator is not None:
        s = emulator.stats()
        closest = (
            f"closest {s['min_distance']:.2f} m to a person's centre beyond the base"
            if math.isfinite(s["min_distance"])
            else "nobody in the crowd"
        )
        print(
            f"emulator: {s['collisions']} collisions while moving "
            f"({s['collisions_appeared']} with people seen < 1 s), "
            f"{s['collisions_standing']} with the base at rest, {closest}"
        )
    if args.log:
        print(f"wrote {args.log}")


def _close(closers: list[Any], emulator: Any) -> None:
    for c in reversed(closers):
        try:
            c.close()
        except Exception:  # closing what is left; the robot is stopped
            pass
    if emulator is not None:
        emulator.close()


def cmd_run(args: argparse.Namespace) -> int:
    from emonav.robot_link.pepper import connect
    from emonav.robot_link.run import DryRunLink, LiveTracker, RunLog, run_robot

    _check_run_args(args)
    start = (*args.start, 0.0) if len(args.start) == 2 else tuple(args.start)
    log = RunLog(args.log)  # checks the path before any work
    scene = None
    if args.tracks != "sim" and not _is_video(args.tracks, args.homography):
        from emonav.datasets import load_scene

        scene = load_scene(args.tracks)
    url, emulator = _robot_url(args, start, scene)
    closers: list[Any] = []
    try:
        link = connect(url, odometry_pose=start)
        closers.append(link)
        emulated_scene = emulator is not None and scene is not None
        poll = _tracker_poll(args, link, scene, emulated_scene, closers)
        faces = _camera_faces(args, link, closers)
        drive = DryRunLink(link) if args.dry_run else link
        began = time.monotonic()
        summary, reason, log = run_robot(
            drive,
            LiveTracker(poll, stale_after=args.stale_after),
            (args.goal[0], args.goal[1]),
            face_source=faces,
            face_smoother=_face_smoother(args),
            max_time=args.max_time,
            period=args.period,
            log=log,
        )
        _report(args, reason, time.monotonic() - began, log, emulator)
        return 0 if summary is not None else 1
    finally:
        _close(closers, emulator)


def register(sub: Any) -> None:
    from emonav.naoqi.cli import register as register_sim

    register_sim(sub)
    p = sub.add_parser(
        "run",
        help="drive Pepper (or its emulator) to a goal among a tracked crowd: the whole loop",
    )
    p.add_argument("--robot", required=True, help="tcp://HOST:PORT of NAOqi, or sim")
    p.add_argument(
        "--tracks",
        required=True,
        help="a video/camera for the overhead tracker, a scene (name, folder, MOT or "
        "obsmat file) replayed in real time, or sim (the emulator's crowd)",
    )
    p.add_argument("--goal", required=True, type=_point("--goal"), help="X,Y in the tracks' frame")
    p.add_argument(
        "--start",
        type=_point("--start", 3),
        default=(0.0, 0.0),
        help="the robot's odometry origin in that frame: X,Y[,THETA] (default 0,0)",
    )
    p.add_argument("--camera", action="store_true", help="faces from the robot's head camera")
    p.add_argument(
        "--face-half-life",
        type=float,
        default=1.0,
        help="with --camera: each person's face emotion smoothed with this half-life [s] "
        "(default 1; 0: off, every frame's faces as seen)",
    )
    p.add_argument("--max-time", type=float, default=120.0, help="give up after [s] (default 120)")
    p.add_argument("--period", type=float, default=0.1, help="control period [s] (default 0.1)")
    p.add_argument("--log", type=Path, help="write every cycle as JSON lines")
    p.add_argument(
        "--stale-after",
        type=float,
        default=0.5,
        help="stop when the tracker's newest frame is older than this [s] (default 0.5)",
    )
    p.add_argument("--dry-run", action="store_true", help="plan without commanding the robot")
    p.add_argument("--homography", type=Path, help="with a video: image → ground calibration")
    p.add_argument("--detector", default="fused", help="with a video: the detector")
    p.set_defaults(func=cmd_run)
