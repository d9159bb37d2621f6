"""`emonav bench nav` on one scene, or on several (`--scene eth,hotel`, `--suite dev`): its
arguments and handler, and the parts `bench front` (emonav.bench.front_cli) shares with it:
the parameter overrides, the episodes, the robot. The handler imports the benchmark only when it
runs."""

from __future__ import annotations

import argparse
import functools
import multiprocessing
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from emonav._argtypes import names, output_file, output_folder, positive_int, seed

#: The named scene lists of `--suite` (emonav.datasets' tuples, named here so that building the
#: parser imports no dataset code).
SUITES = ("dev",)


def _assignment(text: str) -> tuple[str, str]:
    name, sep, value = text.partition("=")
    if not sep or not name.strip() or not value.strip():
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    return name.strip(), value.strip()


def field_overrides(cls: Any, pairs: list[tuple[str, str]], flag: str) -> dict[str, Any]:
    """NAME=VALUE pairs for the scalar fields of Params class `cls` (from its parameter table),
    converted to each field's type (that of its default); ValueError naming an unknown field or a
    bad value."""
    scalar = {
        name: type(default)
        for name, _, default, _ in cls.fields()
        if isinstance(default, bool | int | float | str)
    }
    out: dict[str, Any] = {}
    for name, text in pairs:
        if name not in scalar:
            known = ", ".join(sorted(scalar))
            raise ValueError(f"{flag}: unknown field {name!r}; known fields are {known}")
        kind = scalar[name]
        if kind is bool:
            if text.lower() not in ("true", "false", "1", "0"):
                raise ValueError(f"{flag} {name} must be true or false, got {text!r}")
            out[name] = text.lower() in ("true", "1")
        elif kind is str:
            out[name] = text
        else:
            try:
                out[name] = kind(text)
            except ValueError:
                what = "an integer" if kind is int else "a number"
                raise ValueError(f"{flag} {name} must be {what}, got {text!r}") from None
    return out


def navigator_params(args: argparse.Namespace) -> tuple[Any, dict[str, Any]]:
    """The GVO planners' NavigatorParams from --navigator and --gvo (None when neither is given),
    and the overrides, for the report."""
    from emonav.navigation import GvoParams, NavigatorParams

    pairs = args.navigator or []
    nested = ("enkf.", "search.")
    enkf_pairs = [(n.removeprefix("enkf."), v) for n, v in pairs if n.startswith("enkf.")]
    search_pairs = [(n.removeprefix("search."), v) for n, v in pairs if n.startswith("search.")]
    nav = field_overrides(
        NavigatorParams, [p for p in pairs if not p[0].startswith(nested)], "--navigator"
    )
    base = NavigatorParams()
    enkf = field_overrides(type(base.enkf), enkf_pairs, "--navigator enkf.")
    search = field_overrides(type(base.search), search_pairs, "--navigator search.")
    for name in ("proxemics", "constant_velocity_hypothesis", "look_ahead"):
        if name in nav:
            raise ValueError(f"--navigator {name} is set by each planner's name (see --planners)")
    gvo = field_overrides(GvoParams, args.gvo or [], "--gvo")
    if "control_dt" in gvo:
        raise ValueError("--gvo control_dt is the episode's control period (RobotConfig.dt)")
    if not nav and not gvo and not enkf and not search:
        return None, {}
    params = NavigatorParams(
        **nav, gvo=GvoParams(**gvo), enkf=base.enkf.replace(**enkf),
        search=base.search.replace(**search),
    )  # fmt: skip
    return params, {
        **nav,
        **{f"enkf.{k}": v for k, v in enkf.items()},
        **{f"search.{k}": v for k, v in search.items()},
        **{f"gvo.{k}": v for k, v in gvo.items()},
    }


def _suite_scenes(suite: str) -> list[str]:
    from emonav.datasets import DEV_SCENES

    return {"dev": list(DEV_SCENES)}[suite]


def _scene_names(args: argparse.Namespace) -> list[str]:
    """The scenes of `bench nav`: --suite's, or --scene's comma-separated list (at least one,
    each once)."""
    if args.suite:
        return _suite_scenes(args.suite)
    scenes = names(args.scene)
    twice = sorted({s for s in scenes if scenes.count(s) > 1})
    if twice:
        raise ValueError(f"--scene names {twice[0]!r} more than once")
    return scenes


def _check_scenes(scenes: list[str]) -> None:
    """Every scene loads (load_scene's error names the known ones), before any runs."""
    from emonav.datasets import load_scene

    for name in scenes:
        load_scene(name)


def check_planners(args: argparse.Namespace, planners: list[str]) -> None:
    """Known names, the baseline among them, and what the pedestrian model allows."""
    from emonav import replay

    known = replay.planner_names()
    unknown = [p for p in planners if p not in known]
    if unknown:
        raise ValueError(f"unknown planner {unknown[0]!r}: known planners are {', '.join(known)}")
    if args.pedestrians == "reactive" and "proxemic-oracle" in planners:
        raise ValueError(
            "proxemic-oracle plans with the recorded future: it runs on replayed pedestrians "
            "only, not with --pedestrians reactive"
        )


def _nav_scene(args: argparse.Namespace, name: str) -> tuple[Any, Any, dict[str, Any]]:
    """(the scene, the tracker's view of it or None, the perception's note) for `bench nav`."""
    from emonav.datasets import load_scene

    scene = load_scene(name)
    if not args.perceive:
        return scene, None, {}
    if args.pedestrians == "reactive":
        raise ValueError("--perceive tracks a recording: it cannot run with reactive pedestrians")
    from emonav.perception.in_the_loop import perceive

    return perceive(scene, args.perceive, args.detector)


def _episodes_file(path: Path | None, scene: Any, several: bool) -> Path | None:
    """--episodes-file for one scene: the file itself, or with several scenes, one file per
    scene beside it (episodes.json → episodes_hotel.json)."""
    if path is None or not several:
        return path
    return path.with_name(f"{path.stem}_{Path(scene.name).stem}{path.suffix}")


def nav_episodes(args: argparse.Namespace, scene: Any, path: Path | None) -> Any:
    """`bench nav`'s episodes: loaded from `path` when it exists, else generated (and saved
    there)."""
    from emonav import replay

    if path and path.exists():
        name, episodes = replay.load_episodes(path)
        if name != scene.name:
            raise ValueError(f"{path} holds episodes of {name!r}, not {scene.name!r}")
        print(f"loaded {len(episodes)} episodes from {path}")
        return episodes
    episodes = replay.generate_episodes(scene, args.episodes, seed=args.seed)
    if path:
        replay.save_episodes(path, scene, args.seed, episodes)
        print(f"wrote {len(episodes)} episodes to {path}")
    return episodes


def _cmd_bench_nav(args: argparse.Namespace) -> int:
    scenes = _scene_names(args)
    check_planners(args, args.planners)
    if args.suite is None and len(scenes) == 1:
        return _nav_one(args, scenes[0])
    return _nav_suite(args, scenes)


def _nav_one(args: argparse.Namespace, name: str) -> int:
    """`bench nav` on one scene: its table, JSON and plots."""
    from emonav import io, replay
    from emonav.bench import nav

    scene, perceived, perception_note = _nav_scene(args, name)
    episodes = nav_episodes(args, scene, args.episodes_file)
    navigator, overrides = navigator_params(args)
    if overrides:
        print("GVO planners with " + ", ".join(f"{k}={v}" for k, v in overrides.items()))
    labels = nav.evaluation_labels(scene)
    robot = replay.RobotConfig(model=args.robot, pedestrians=args.pedestrians)

    def run_all(perceived: Any = None) -> tuple[dict[str, Any], Any]:
        return nav.run(
            scene, episodes, args.planners, baseline=args.baseline, labels=labels, robot=robot,
            navigator=navigator, with_bound=args.bound, perceived=perceived,
        )  # fmt: skip

    report, results = run_all()
    report["robot"] = args.robot
    report["pedestrians"] = args.pedestrians
    report["overrides"] = overrides
    print(nav.format_table(report))
    if perceived is not None:
        from emonav.perception.in_the_loop import format_side_by_side, side_by_side

        print(f"\nthe same planners seeing only the tracker's {perceived.num_pedestrians} tracks:")
        seen, _ = run_all(perceived)
        print(nav.format_table(seen))
        table = side_by_side(report, seen)
        print("\nwhat perception costs (ground truth → tracker's view):")
        print(format_side_by_side(table))
        report = {"truth": report, "perceived": seen, "side_by_side": table,
                  "perception": perception_note}  # fmt: skip
    if args.json:
        print(f"wrote {io.write_json(args.json, nav.json_safe(report))}")
    if args.plots:
        _nav_plots(args, scene, episodes, results, report, labels)
    return 0


def _nav_plots(
    args: argparse.Namespace, scene: Any, episodes: Any, results: Any, report: Any, labels: Any
) -> None:
    from emonav.bench import nav

    gif = not args.no_gif
    if gif and args.pedestrians == "reactive":
        print("no GIF with --pedestrians reactive: it would draw the recordings, not them")
        gif = False
    written = nav.write_plots(scene, episodes, results, report, args.plots, labels, gif=gif)
    print(f"wrote {len(written)} plots to {args.plots}")


def _suite_scene(args: argparse.Namespace, name: str, *, progress: bool = True) -> dict[str, Any]:
    """One scene of the suite: its JSON report (and its plots, when asked), run where it is
    called — in the command's process, or in a worker of --jobs."""
    from emonav import replay
    from emonav.bench import nav

    t0 = time.perf_counter()
    scene, _, _ = _nav_scene(args, name)
    episodes = nav_episodes(args, scene, _episodes_file(args.episodes_file, scene, True))
    navigator, overrides = navigator_params(args)
    labels = nav.evaluation_labels(scene)
    robot = replay.RobotConfig(model=args.robot, pedestrians=args.pedestrians)
    report, results = nav.run(
        scene, episodes, args.planners, baseline=args.baseline, labels=labels, robot=robot,
        navigator=navigator, with_bound=args.bound, progress=progress,
    )  # fmt: skip
    report["robot"] = args.robot
    report["pedestrians"] = args.pedestrians
    report["overrides"] = overrides
    report["run_seconds"] = time.perf_counter() - t0  # the scene's, its labels' estimation included
    if args.plots:
        _nav_plots(args, scene, episodes, results, report, labels)
    return report


def _nav_suite(args: argparse.Namespace, scenes: list[str]) -> int:
    """`bench nav` on several scenes: the same protocol on each (in --jobs processes), a table
    per scene, the suite's summary (per scene, total, mean over scenes) and one JSON."""
    from emonav import io
    from emonav.bench import nav
    from emonav.bench.nav import suite

    if args.perceive:
        raise ValueError("--perceive tracks one scene's video or tracks: give one --scene")
    baseline = args.baseline or args.planners[0]
    if baseline not in args.planners:
        raise ValueError(f"baseline {baseline!r} is not among the planners {args.planners}")
    _, overrides = navigator_params(args)  # refused here, before any run
    if overrides:
        print("GVO planners with " + ", ".join(f"{k}={v}" for k, v in overrides.items()))
    _check_scenes(scenes)
    t0 = time.perf_counter()
    reports: dict[str, dict[str, Any]] = {}

    def show(name: str, report: dict[str, Any]) -> None:
        reports[name] = report
        print(f"\n== {name}: {report['episodes']} episodes ({report['run_seconds']:.1f} s) ==")
        print(nav.format_table(report), flush=True)

    if args.jobs == 1:
        for name in scenes:
            show(name, _suite_scene(args, name))
    else:
        work = functools.partial(_suite_scene, args, progress=False)
        spawn = multiprocessing.get_context("spawn")  # no fork of a process holding threads
        with ProcessPoolExecutor(min(args.jobs, len(scenes)), mp_context=spawn) as pool:
            print(f"{len(scenes)} scenes in {min(args.jobs, len(scenes))} processes", flush=True)
            for name, report in zip(scenes, pool.map(work, scenes), strict=True):
                show(name, report)
    doc = suite.suite_report(
        reports, baseline, suite=args.suite, planners=args.planners, episodes=args.episodes,
        seed=args.seed, robot=args.robot, pedestrians=args.pedestrians, overrides=overrides,
        with_bound=args.bound, run_seconds=time.perf_counter() - t0,
    )  # fmt: skip
    print()
    print(suite.format_suite(doc))
    if args.json:
        print(f"wrote {io.write_json(args.json, nav.json_safe(doc))}")
    return 0


def _planners_epilog() -> str:
    """The --planners names for `bench nav --help`: the presets with their one-line
    descriptions (C++ planner.hpp's table; emonav.replay.planner_presets), then the algorithms.
    Read from _core, which is loaded already: emonav.replay would slow every command's start."""
    from emonav import _core

    presets = _core.planner_presets()
    width = max(len(p.name) for p in presets)
    lines = ["planners (--planners; presets of the C++ table, planner.hpp):"]
    lines += [f"  {p.name.ljust(width)}  {p.description}" for p in presets]
    algorithms = ", ".join(_core.algorithm_names())
    lines.append(f"or an algorithm with its parameters as given: {algorithms}")
    return "\n".join(lines)


def _add_nav(bench_sub: Any) -> None:
    bnav = bench_sub.add_parser(
        "nav",
        help="planners on the same robot episodes of a real scene, or of several "
        "(replay benchmark)",
        epilog=_planners_epilog(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    where = bnav.add_mutually_exclusive_group(required=True)
    where.add_argument(
        "--scene", help="eth, hotel, zara01, … or a path; several comma-separated: a suite"
    )
    where.add_argument(
        "--suite",
        choices=SUITES,
        help="a named suite of scenes (dev: eth, hotel, zara01, zara03, students01)",
    )
    bnav.add_argument(
        "--planners", type=names, default=["straight", "orca"], help="comma-separated names"
    )
    bnav.add_argument("--baseline", help="planner the others are paired against (default: first)")
    add_episodes(bnav, several=True)
    bnav.add_argument("--json", type=output_file, help="write the report")
    bnav.add_argument(
        "--plots", type=output_folder, help="folder for paths, summary charts and a GIF"
    )
    bnav.add_argument("--no-gif", action="store_true", help="skip the animation")
    bnav.add_argument(
        "--jobs",
        type=positive_int,
        default=1,
        help="with several scenes: run them in this many processes (default 1)",
    )
    add_robot(bnav)
    add_overrides(bnav)
    bnav.add_argument(
        "--bound",
        action="store_true",
        help="also the omniscient reference: the earliest intrusion-free arrival of a robot that "
        "knows the future (holonomic, replayed pedestrians; about 0.25 s an episode)",
    )
    bnav.add_argument(
        "--perceive",
        metavar="video|FILE",
        help="the planners see only a tracker's output — of the scene's own video (video), or "
        "a tracks file (MOT format, world columns) — judged against the ground truth, beside "
        "the same planners seeing the ground truth",
    )
    bnav.add_argument(
        "--detector", default="fused", help="with --perceive video: the detector (default fused)"
    )
    bnav.set_defaults(func=_cmd_bench_nav)


def add_episodes(parser: argparse.ArgumentParser, *, several: bool = False) -> None:
    """--episodes, --seed, --episodes-file (`several`: the command takes several scenes)."""
    parser.add_argument("--episodes", type=positive_int, default=50, help="episodes (default 50)")
    parser.add_argument("--seed", type=seed, default=0, help="episode seed (default 0)")
    per_scene = " (with several scenes, one file per scene beside it: F_SCENE.json)"
    parser.add_argument(
        "--episodes-file",
        type=Path,
        help="load episodes from this JSON, or save them to it" + (per_scene if several else ""),
    )


def add_robot(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--robot",
        choices=("holonomic", "unicycle", "bicycle"),
        default="holonomic",
        help="robot model (default holonomic: Pepper's base)",
    )
    parser.add_argument(
        "--pedestrians",
        choices=("replay", "reactive"),
        default="replay",
        help="replay: people walk their recordings, blind to the robot (the IROS paper's "
        "protocol, default); reactive: each walks its recording but gives way to the robot (ORCA)",
    )


def add_overrides(parser: argparse.ArgumentParser) -> None:
    """The GVO planners' parameter overrides."""
    parser.add_argument(
        "--gvo",
        type=_assignment,
        action="append",
        metavar="NAME=VALUE",
        help="set a GvoParams field of the GVO planners (repeatable), e.g. reach_weight=1.0",
    )
    parser.add_argument(
        "--navigator",
        type=_assignment,
        action="append",
        metavar="NAME=VALUE",
        help="set a scalar NavigatorParams field of the GVO planners (repeatable), e.g. "
        "comfort_margin=0.1, caution=0.5, or one of its estimator's or its search's: "
        "enkf.members=32, search.horizon=6",
    )


def register(bench_sub: Any) -> None:
    """Adds `nav` and `front` (emonav.bench.front_cli) to `emonav bench`'s subparsers."""
    from emonav.bench.front_cli import add_front

    _add_nav(bench_sub)
    add_front(bench_sub)
