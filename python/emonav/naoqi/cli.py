"""`emonav pepper-sim`: the NAOqi emulator from the command line."""

from __future__ import annotations

import argparse
import math
from typing import Any


def _floats(n_min: int, n_max: int, what: str) -> Any:
    def parse(text: str) -> tuple[float, ...]:
        try:
            v = tuple(float(x) for x in text.split(","))
        except ValueError:
            raise argparse.ArgumentTypeError(f"{what} must be numbers, got {text!r}") from None
        if not n_min <= len(v) <= n_max or not all(math.isfinite(x) for x in v):
            raise argparse.ArgumentTypeError(
                f"{what} must be {n_min}–{n_max} finite numbers, got {text!r}"
            )
        return v

    return parse


def cmd_pepper_sim(args: argparse.Namespace) -> int:
    from emonav.naoqi.camera import read_faces
    from emonav.naoqi.server import Emulator, serve
    from emonav.naoqi.services import Faults

    if "://" not in args.listen:
        raise ValueError(f"--listen must look like tcp://127.0.0.1:9559, got {args.listen!r}")
    scene = None
    if args.scene is not None:
        from emonav.datasets import load_scene

        scene = load_scene(args.scene)
    start = (*args.start, 0.0) if len(args.start) == 2 else args.start
    faults = Faults(
        latency=args.latency,
        drop=args.drop,
        die_after=args.die_after,
        seed=args.seed,
        methods=frozenset(m for m in (args.fault_methods or "").split(",") if m),
    )
    emulator = Emulator(
        start=start,
        scene=scene,
        scene_start=args.scene_start,
        faces=read_faces(args.faces) if args.faces else (),
        video=args.camera_video,
        drift_scale=args.drift[0],
        drift_yaw=args.drift[1],
        faults=faults,
    )
    serve(emulator, args.listen)
    return 0


def register(sub: Any) -> None:
    p = sub.add_parser(
        "pepper-sim",
        help="a NAOqi emulator (ALMotion, ALVideoDevice, ALMemory) over real libqi: rehearse "
        "`emonav run` without the robot",
    )
    p.add_argument("--listen", default="tcp://127.0.0.1:9559", help="URL (port 0: a free one)")
    p.add_argument("--scene", help="the crowd: any scene load_scene takes, replayed in real time")
    p.add_argument("--scene-start", type=float, help="scene time the replay starts at [s]")
    p.add_argument(
        "--start",
        type=_floats(2, 3, "--start"),
        default=(0.0, 0.0, 0.0),
        help="the base's pose in the crowd's frame: X,Y[,THETA] (default 0,0,0)",
    )
    p.add_argument("--faces", help="folder of face photos the head camera shows on people")
    p.add_argument("--camera-video", help="a video file the head camera plays instead")
    p.add_argument(
        "--drift",
        type=_floats(2, 2, "--drift"),
        default=(0.0, 0.0),
        help="odometry drift SCALE,YAW_RATE_BIAS (default 0,0)",
    )
    p.add_argument("--latency", type=float, default=0.0, help="added to every call [s]")
    p.add_argument("--drop", type=float, default=0.0, help="probability a call never answers")
    p.add_argument("--fault-methods", help="comma-separated methods the faults hit (default all)")
    p.add_argument("--die-after", type=float, help="exit this long after the first move [s]")
    p.add_argument("--seed", type=int, default=0, help="seed of --drop (default 0)")
    p.set_defaults(func=cmd_pepper_sim)
