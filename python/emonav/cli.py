"""The `emonav` command line.

emonav demo [--out DIR] [--scene NAME] [--episodes N] [--planners a,b] [--seed K] [--no-gif]
            [--synthetic]
emonav bench perf [--json FILE] [--sizes 100,1000] [--steps N] [--repeats R]
emonav bench predict --scene S [--json FILE] [--plots DIR] [--limit N] [--ablations]
emonav bench nav --scene S [--planners a,b] [--episodes N] [--bound] [--perceive video|FILE] …
emonav bench enkf [--seeds 0,1] [--json FILE]
emonav bench track --data DIR [--detector NAME] [--homography H] [--json FILE]
emonav estimate --scene S [--json FILE] [--plots DIR]
emonav track SOURCE --out tracks.txt [--homography H] [--detector NAME] [--ground CSV]
             [--overlay overlay.mp4] [--emotions]
emonav calibrate (--points CSV | --mot gt.txt | --h H.txt) --out calibration.json
emonav pepper-sim [--listen tcp://127.0.0.1:9559] [--scene S] [--start X,Y] [--faces DIR] …
emonav run --robot tcp://HOST:PORT|sim --tracks SOURCE|sim --goal X,Y [--start X,Y] [--camera]
           [--max-time S] [--log run.jsonl] [--dry-run]
emonav face …
emonav --version
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import NoReturn

from emonav import __version__
from emonav._argtypes import names, output_file, output_folder, positive_int, seed
from emonav.bench.cli import register as register_bench


def _cmd_demo(args: argparse.Namespace) -> int:
    from emonav import demo

    if args.video is not None:
        from emonav.perception import video_demo

        written = video_demo.main(
            Path(args.out), args.video, homography_path=args.homography,
            episodes=args.episodes if args.episodes_given else 10,
            planners=args.planners, seed=args.seed, detector=args.detector, gif=not args.no_gif,
        )  # fmt: skip
        print("\nwrote:")
        for path in written:
            print(f"  {path}")
        return 0
    written = demo.main(
        Path(args.out),
        scene=args.scene,
        episodes=args.episodes,
        planners=args.planners,
        seed=args.seed,
        gif=not args.no_gif,
        synthetic=args.synthetic,
    )
    print("\nwrote:")
    for path in written:
        print(f"  {path}")
    return 0


def _face_main(rest: Sequence[str]) -> int:
    """`emonav face …`: the face channel's own parser, imported only when asked for (it loads
    PyTorch, which every other command can do without)."""
    try:
        from emonav.face.cli import register
    except ImportError as exc:
        print(
            f"emonav: error: the face channel needs PyTorch and OpenCV ({exc}): run make setup",
            file=sys.stderr,
        )
        return 2
    parser = Parser(prog="emonav")
    register(parser.add_subparsers(dest="command", required=True))
    face_args = parser.parse_args(["face", *rest])
    return run_command(face_args.func, face_args)


def _cmd_face(args: argparse.Namespace) -> int:
    return _face_main(args.rest)


def _cmd_estimate(args: argparse.Namespace) -> int:
    from emonav import estimate
    from emonav.datasets import load_scene
    from emonav.enkf import EnkfParams

    scene = load_scene(args.scene)
    params = EnkfParams(members=args.members, measurement_sigma=args.sigma, seed=args.seed)
    result = estimate.run(scene, params)
    print(estimate.format_report(result))
    if args.json:
        print(f"wrote {estimate.write_json(result, args.json)}")
    if args.plots:
        for path in estimate.write_plots(result, args.plots):
            print(f"wrote {path}")
    return 0


class Parser(argparse.ArgumentParser):
    """argparse with the error policy's one line: ``emonav demo: error: …`` and exit 2, without
    the usage block (``--help`` shows it)."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="emonav", description="Emotion-aware social robot navigation.")
    parser.add_argument("--version", action="version", version=f"emonav {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    demo = sub.add_parser(
        "demo",
        help="the proxemic robot crosses the hotel scene beside plain GVO: table, plots, GIF",
    )
    demo.add_argument("--out", default="out", help="output folder (default: out)")
    demo.add_argument("--scene", default="hotel", help="recorded scene (default: hotel)")
    demo.add_argument(
        "--episodes", type=positive_int, help="episodes (default 20; 10 with --video)"
    )
    demo.add_argument(
        "--planners",
        type=names,
        default=["gvo", "proxemic", "proxemic-neutral"],
        help="comma-separated; the first is the baseline (default: gvo,proxemic,proxemic-neutral)",
    )
    demo.add_argument("--seed", type=seed, default=0, help="episode seed (default: 0)")
    demo.add_argument("--no-gif", action="store_true", help="skip the animation")
    demo.add_argument(
        "--synthetic", action="store_true", help="use the synthetic ORCA crowd even with data"
    )
    demo.add_argument(
        "--video",
        help="a video or MOT sequence folder (e.g. ../shared/data/video/PETS09-S2L1): the robots "
        "cross the tracked crowd, drawn over the real frames",
    )
    demo.add_argument("--homography", type=Path, help="with --video: image → ground calibration")
    demo.add_argument("--detector", default="fused", help="with --video: the detector")
    demo.set_defaults(func=_cmd_demo)

    est = sub.add_parser(
        "estimate", help="EnKF-EM + TEM over a real scene: P, α, emotion per pedestrian"
    )
    est.add_argument(
        "--scene", required=True, help="eth, hotel, zara01, … or a path to a scene folder/file"
    )
    est.add_argument("--json", type=output_file, help="write per-pedestrian results and a summary")
    est.add_argument(
        "--plots", type=output_folder, help="folder for the parameter and emotion plots"
    )
    est.add_argument("--members", type=positive_int, default=64, help="ensemble size (default 64)")
    est.add_argument("--sigma", type=float, default=0.05, help="tracker noise σ [m] (default 0.05)")
    est.add_argument("--seed", type=seed, default=0, help="random seed (default 0)")
    est.set_defaults(func=_cmd_estimate)

    face = sub.add_parser(
        "face", help="facial emotion: detect, train, evaluate, weights", add_help=False
    )
    face.add_argument("rest", nargs=argparse.REMAINDER, help=argparse.SUPPRESS)
    face.set_defaults(func=_cmd_face)

    bench = sub.add_parser("bench", help="benchmarks")
    bench_sub = bench.add_subparsers(dest="bench", required=True)
    register_bench(bench_sub)
    from emonav.perception.cli import register as register_perception

    register_perception(sub, bench_sub)
    from emonav.robot_link.cli import register as register_robot

    register_robot(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["face"]:  # its own parser, with PyTorch loaded only now
        return _face_main(argv[1:])
    args = build_parser().parse_args(argv)
    if args.command == "demo":
        args.episodes_given = args.episodes is not None
        args.episodes = args.episodes if args.episodes is not None else 20
    return run_command(args.func, args)


#: Exit codes: 2 for bad input (argparse's own), 1 for a failure while working, 130 on Ctrl-C.
EXIT_BAD_INPUT, EXIT_FAILURE, EXIT_INTERRUPTED = 2, 1, 130


def run_command(func: Callable[[argparse.Namespace], int], args: argparse.Namespace) -> int:
    """Every command's error policy: one line on stderr and an exit code, never a traceback.
    Bad input (ValueError, a missing or wrong kind of file) exits 2; a failure while working (a
    full disk, a permission refused, a robot that stopped answering) exits 1."""
    try:
        return int(func(args))
    except (ValueError, FileNotFoundError, IsADirectoryError, NotADirectoryError) as exc:
        print(f"emonav: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:
        where = f": {exc.filename}" if getattr(exc, "filename", None) else ""
        print(f"emonav: error: {exc.strerror or exc}{where}", file=sys.stderr)
        return EXIT_FAILURE
    except (RuntimeError, MemoryError) as exc:
        print(f"emonav: error: {type(exc).__name__}: {_one_line(exc)}", file=sys.stderr)
        return EXIT_FAILURE
    except KeyboardInterrupt:
        print("emonav: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip() or type(exc).__name__
    return " ".join(text.split()) if "\n" in text else text


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
