"""The perception commands: `emonav track`, `emonav calibrate`, `emonav bench track`."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from emonav import io


def _writable(path: Path | None, flag: str) -> None:
    """Refuses an output path before any work: a folder, or a place that cannot be written."""
    if path is not None:
        io.check_output_file(path, flag)


def load_homography(path: Path) -> Any:
    """An `_core.Homography` from a calibration JSON or an ``H.txt`` (image → ground)."""
    from emonav.perception import calibration

    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such homography file")
    return calibration.load(path).to_core_homography()


def describe(cal: Any) -> str:
    """A calibration's errors in one paragraph."""
    return (
        f"image → ground homography from {cal.points} points ({cal.inliers} inliers): ground "
        f"error rms {cal.rms_error_m:.3f} m, median {cal.median_error_m:.3f} m, max "
        f"{cal.max_error_m:.3f} m; back in the image rms {cal.rms_error_px:.2f} px"
    )


def _homography_for(args: argparse.Namespace, spec: Any, *, fallback_to_gt: bool) -> Any:
    if args.homography is not None:
        return load_homography(args.homography)
    if fallback_to_gt and spec.gt is not None:
        from emonav.perception import calibration

        result = calibration.calibrate_from_mot(spec.gt)
        print(
            f"no --homography: fitted to {spec.gt}'s world columns "
            f"(median error {result.median_error_m:.3f} m over {result.points} boxes)"
        )
        return result.to_core_homography()
    return None


def _cmd_track(args: argparse.Namespace) -> int:
    from emonav import _core
    from emonav.perception.overlay import Overlay, VideoOut
    from emonav.perception.pipeline import track, write_ground, write_tracks
    from emonav.perception.source import resolve_source

    for path, flag in ((args.out, "--out"), (args.ground, "--ground"), (args.overlay, "--overlay"),
                       (args.json, "--json")):  # fmt: skip
        _writable(path, flag)
    spec = resolve_source(args.source, fps=args.fps)
    homography = _homography_for(args, spec, fallback_to_gt=False)
    if homography is None and (args.ground or args.emotions):
        raise ValueError("--ground and --emotions need ground positions: give --homography H")
    overlay = Overlay(homography, emotions=args.emotions) if args.overlay else None
    video = None
    if args.overlay:  # at the source's own rate (a camera that does not say: 30 fps)
        fps = spec.fps or (30.0 if spec.is_camera else _core.FrameSource(spec.path).info.fps)
        video = VideoOut(args.overlay, fps, gif_stride=2)

    def run(on_frame: Any) -> Any:
        return track(spec, homography=homography, detector=args.detector,
                     max_frames=args.max_frames, on_frame=on_frame,
                     threads=args.threads)  # fmt: skip

    if video is not None and overlay is not None:
        with video.open() as out:
            tracks = run(lambda _i, t, image, frame: out.write(overlay.draw(image, t, frame)))
    else:
        tracks = run(None)
    written = [write_tracks(args.out, tracks)]
    if args.ground:
        written.append(write_ground(args.ground, tracks))
    if args.overlay:
        written.append(args.overlay)
    print(
        f"{tracks.frames} frames, {tracks.num_tracks} tracks, {len(tracks.ped_id)} boxes; "
        f"{tracks.ms_per_frame:.1f} ms per frame (detection + tracking)"
    )
    if args.json:
        summary = {"source": str(args.source), "frames": tracks.frames,
                   "tracks": tracks.num_tracks, "boxes": len(tracks.ped_id),
                   "fps": tracks.fps, "ms_per_frame": tracks.ms_per_frame,
                   "detector": args.detector}  # fmt: skip
        written.append(io.write_json(args.json, summary))
    for path in written:
        print(f"wrote {path}")
    return 0


def _cmd_calibrate(args: argparse.Namespace) -> int:
    import numpy as np

    from emonav.perception import calibration

    _writable(args.out, "--out")
    given = [a for a in (args.points, args.mot, args.h) if a is not None]
    if len(given) != 1:
        raise ValueError("give exactly one of --points FILE, --mot GT, --h H.txt")
    if args.ransac is not None and not args.ransac > 0:
        raise ValueError(f"--ransac must be > 0 metres, got {args.ransac}")
    robust: dict[str, Any] = (
        {"method": "ransac", "ransac_threshold_m": args.ransac} if args.ransac is not None else {}
    )
    if args.points is not None:
        if not args.points.is_file():
            raise FileNotFoundError(f"{args.points}: no such file")
        try:
            table = np.loadtxt(args.points, delimiter=",", ndmin=2, comments="#")
        except ValueError as exc:
            raise ValueError(f"{args.points}: expected rows u,v,x,y ({exc})") from None
        if table.shape[1] != 4:
            raise ValueError(f"{args.points}: expected 4 columns u,v,x,y, got {table.shape[1]}")
        result = calibration.calibrate_from_points(table[:, :2], table[:, 2:], **robust)
    elif args.mot is not None:
        result = calibration.calibrate_from_mot(args.mot, **robust)
    else:
        result = calibration.load(args.h, pixel_order="row_col" if args.row_col else "uv")
    print(describe(result))
    calibration.save(args.out, result)
    print(f"wrote {args.out}")
    return 0


def _cmd_bench_track(args: argparse.Namespace) -> int:
    from emonav.perception.evaluate import evaluate_tracks
    from emonav.perception.pipeline import track, write_tracks
    from emonav.perception.source import resolve_source

    for path, flag in ((args.json, "--json"), (args.tracks, "--tracks")):
        _writable(path, flag)
    spec = resolve_source(args.data, fps=args.fps)
    if spec.gt is None:
        raise FileNotFoundError(f"{args.data}: no gt/gt.txt (bench track needs the MOT layout)")
    homography = _homography_for(args, spec, fallback_to_gt=True)
    tracks = track(spec, homography=homography, detector=args.detector, max_frames=args.max_frames,
                   threads=args.threads)  # fmt: skip
    metrics = evaluate_tracks(
        spec.gt, tracks, frames=(1, tracks.frames), sequence=spec.name,
        ms_per_frame=tracks.ms_per_frame,
    )  # fmt: skip
    print(metrics.format())
    if args.tracks:
        print(f"wrote {write_tracks(args.tracks, tracks)}")
    if args.json:
        print(f"wrote {io.write_json(args.json, metrics.to_json())}")
    return 0


def _path(text: str) -> Path:
    return Path(text)


_THREADS_HELP = "OpenCV threads (default 1: the same output every run; more: faster, not bit-exact)"


def _threads(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"--threads must be an integer >= 1, got {text!r}")
    return n


def register(sub: Any, bench_sub: Any) -> None:
    """Adds `track` and `calibrate` to the top-level subparsers, `track` to bench's."""
    tr = sub.add_parser(
        "track", help="video → ground-plane tracks (detection, tracking, homography): MOT file"
    )
    tr.add_argument("source", help="a video file, a folder of frames, a MOT sequence folder, "
                    "or a camera index")  # fmt: skip
    tr.add_argument("--out", type=_path, required=True, help="tracks file (MOTChallenge format)")
    tr.add_argument("--homography", type=_path, help="image → ground: calibration JSON or H.txt")
    tr.add_argument("--detector", default="fused", help="hog, mog2, fused (default), onnx:FILE")
    tr.add_argument("--ground", type=_path, help="also a CSV t,id,x,y,vx,vy in metres")
    tr.add_argument("--overlay", type=_path, help="video of the tracks over the frames (.mp4/.gif)")
    tr.add_argument(
        "--emotions",
        action="store_true",
        help="run EnKF-EM + TEM on the tracks: labels and comfort discs in the overlay",
    )
    tr.add_argument("--fps", type=float, help="frame rate (a folder of frames needs it)")
    tr.add_argument("--max-frames", type=int, help="stop after N frames")
    tr.add_argument("--json", type=_path, help="a summary: frames, tracks, ms per frame")
    tr.add_argument("--threads", type=_threads, default=1, help=_THREADS_HELP)
    tr.set_defaults(func=_cmd_track)

    cal = sub.add_parser(
        "calibrate", help="image → ground homography, saved as JSON with its error"
    )
    cal.add_argument("--points", type=_path, help="CSV rows u,v,x,y (pixels, metres)")
    cal.add_argument("--mot", type=_path, help="a MOT ground truth with world columns (gt.txt)")
    cal.add_argument("--h", type=_path, help="an existing H.txt (image → world)")
    cal.add_argument(
        "--ransac", type=float, help="RANSAC inlier threshold [m] (default: all points)"
    )
    cal.add_argument(
        "--row-col", action="store_true",
        help="with --h: the file maps [row, col, 1] (ETH's H.txt), not [u, v, 1]",
    )  # fmt: skip
    cal.add_argument("--out", type=_path, required=True, help="calibration JSON")
    cal.set_defaults(func=_cmd_calibrate)

    bt = bench_sub.add_parser(
        "track", help="tracking quality on a MOTChallenge sequence: MOTA, IDF1, HOTA, ground error"
    )
    bt.add_argument("--data", type=_path, required=True, help="a MOT sequence folder")
    bt.add_argument("--detector", default="fused", help="hog, mog2, fused (default), onnx:FILE")
    bt.add_argument(
        "--homography",
        type=_path,
        help="image → ground (default: fitted to the ground truth's world columns)",
    )
    bt.add_argument("--fps", type=float, help="frame rate (default: seqinfo.ini's)")
    bt.add_argument("--max-frames", type=int, help="only the first N frames")
    bt.add_argument("--tracks", type=_path, help="also write the tracks (MOT format)")
    bt.add_argument("--json", type=_path, help="write the metrics")
    bt.add_argument("--threads", type=_threads, default=1, help=_THREADS_HELP)
    bt.set_defaults(func=_cmd_bench_track)
