"""The benchmark commands: `emonav bench perf`, `bench nav`, `bench predict`, `bench enkf`
(`bench track` is the perception's, emonav.perception.cli). Each handler imports its benchmark
only when it runs."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from emonav._argtypes import names, positive_int


def _int_list(text: str, smallest: int, example: str) -> tuple[int, ...]:
    try:
        values = tuple(int(s) for s in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated integers like {example}, got {text!r}"
        ) from None
    if min(values) < smallest:
        raise argparse.ArgumentTypeError(f"expected integers >= {smallest}, got {text!r}")
    return values


def _sizes(text: str) -> tuple[int, ...]:
    return _int_list(text, 1, "100,1000")


def _seeds(text: str) -> tuple[int, ...]:
    return _int_list(text, 0, "0,1,2")


def _print_figures(figures: dict[str, float]) -> None:
    width = max(len(k) for k in figures)
    for key, value in figures.items():
        print(f"{key.ljust(width)}  {value:.4f}")


def _cmd_bench_perf(args: argparse.Namespace) -> int:
    from emonav import io
    from emonav.bench import enkf, nav, perf, planning, predict

    def progress(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    figures = perf.orca_figures(args.sizes, args.steps, args.repeats, progress)
    if not any(k.startswith("orca_vs_rvo2") for k in figures):
        print("note: pyrvo (RVO2) is not installed, so no ratios: pip install 'emonav[test]'")
    figures.update(enkf.perf_figures(args.repeats))
    progress("enkf: done")
    figures.update(predict.perf_figure())
    progress("prediction: done")
    figures["replay_steps_per_s"] = nav.replay_steps_per_s(args.repeats)
    progress("replay: done")
    planning_figures, obstacles_note = planning.planning_figures(args.repeats)
    figures.update(planning_figures)
    progress(f"planning: done ({obstacles_note})")
    from emonav.bench import track

    track_figures, track_note = track.perf_figures(args.repeats)
    figures.update(track_figures)
    progress(f"perception: done ({track_note})")
    try:
        from emonav.face.bench import face_ms_per_face_b16
    except ImportError as exc:
        print(f"note: no face figures, the face channel does not import ({exc})")
    else:
        figures["face_ms_per_face_b16"] = face_ms_per_face_b16()
        progress("face: done")
    _print_figures(figures)
    if args.json:
        io.write_json(args.json, {**figures, "environment": perf.environment()})
        print(f"wrote {args.json}")
    return 0


def _cmd_bench_enkf(args: argparse.Namespace) -> int:
    from emonav import io
    from emonav.bench import enkf

    figures = enkf.synthetic_validation(seeds=args.seeds)

    def beside(prefix: str, keep: tuple[str, ...] | None = None, **kwargs: Any) -> None:
        """The same crowds with one thing changed, as enkf_<prefix>_* (only the figures whose
        names hold one of `keep`, when given)."""
        other = enkf.synthetic_validation(seeds=args.seeds, **kwargs)
        figures.update(
            {
                k.replace("enkf_", f"enkf_{prefix}_", 1): v
                for k, v in other.items()
                if keep is None or any(word in k for word in keep)
            }
        )

    beside("known_model", known_model=True)  # the truth's preference model
    # The defaults but an isotropic random walk of v_pref.
    beside("isotropic_pref", ("median",), overrides={"pref_speed_noise_ratio": 1.0})
    # And with each track's r updated from its own observations only.
    beside("own_observations", ("median", "coverage"), overrides={"neighbor_observations": 0})
    _print_figures(figures)
    if args.json:
        io.write_json(args.json, figures)
        print(f"wrote {args.json}")
    return 0


def _cmd_bench_predict_suite(args: argparse.Namespace) -> int:
    from emonav import io
    from emonav.bench import predict_suite
    from emonav.datasets import DEV_SCENES_SGAN

    if args.suite != "dev":
        raise ValueError(f"--suite must be 'dev', got {args.suite!r}")
    rep = predict_suite.run_suite(
        DEV_SCENES_SGAN, progress=lambda msg: print(msg, file=sys.stderr, flush=True)
    )
    print(predict_suite.format_suite(rep))
    if args.json:
        print(f"wrote {io.write_json(args.json, rep)}")
    return 0


def _cmd_bench_predict(args: argparse.Namespace) -> int:
    from emonav import io
    from emonav.bench import predict
    from emonav.datasets import load_scene

    if (args.scene is None) == (args.suite is None):
        raise ValueError("give either --scene S or --suite dev")
    if args.suite is not None:
        return _cmd_bench_predict_suite(args)
    scene = load_scene(args.scene)
    result = predict.run(scene, limit=args.limit)
    rep = predict.report(result)
    print(predict.format_table(rep))
    if args.ablations:
        rep["ablations"] = predict.run_ablations(scene, result, limit=args.limit)
        for name, row in rep["ablations"].items():
            print(
                f"  emonav, {name:<22} ADE {row['ade']:.3f} FDE {row['fde']:.3f} "
                f"(/cv {row['ade_over_cv']:.3f} {row['fde_over_cv']:.3f})"
            )
    if args.json:
        print(f"wrote {io.write_json(args.json, rep)}")
    if args.plots:
        for path in predict.write_plots(result, args.plots):
            print(f"wrote {path}")
    return 0


def _assignment(text: str) -> tuple[str, str]:
    name, sep, value = text.partition("=")
    if not sep or not name.strip() or not value.strip():
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    return name.strip(), value.strip()


def _overrides(cls: Any, pairs: list[tuple[str, str]], flag: str) -> dict[str, Any]:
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


def _navigator_params(args: argparse.Namespace) -> tuple[Any, dict[str, Any]]:
    """The GVO planners' NavigatorParams from --navigator and --gvo (None when neither is given),
    and the overrides, for the report."""
    from emonav.navigation import GvoParams, NavigatorParams

    pairs = args.navigator or []
    enkf_pairs = [(n.removeprefix("enkf."), v) for n, v in pairs if n.startswith("enkf.")]
    nav = _overrides(
        NavigatorParams, [p for p in pairs if not p[0].startswith("enkf.")], "--navigator"
    )
    base = NavigatorParams()
    enkf = _overrides(type(base.enkf), enkf_pairs, "--navigator enkf.")
    for name in ("proxemics", "constant_velocity_hypothesis"):
        if name in nav:
            raise ValueError(f"--navigator {name} is set by each planner's name (see --planners)")
    gvo = _overrides(GvoParams, args.gvo or [], "--gvo")
    if "control_dt" in gvo:
        raise ValueError("--gvo control_dt is the episode's control period (RobotConfig.dt)")
    if not nav and not gvo and not enkf:
        return None, {}
    params = NavigatorParams(**nav, gvo=GvoParams(**gvo), enkf=base.enkf.replace(**enkf))
    return params, {
        **nav,
        **{f"enkf.{k}": v for k, v in enkf.items()},
        **{f"gvo.{k}": v for k, v in gvo.items()},
    }


def _nav_scene(args: argparse.Namespace) -> tuple[Any, Any, dict[str, Any]]:
    """(the scene, the tracker's view of it or None, the perception's note) for `bench nav`."""
    from emonav.datasets import load_scene

    scene = load_scene(args.scene)
    if not args.perceive:
        return scene, None, {}
    if args.pedestrians == "reactive":
        raise ValueError("--perceive tracks a recording: it cannot run with reactive pedestrians")
    from emonav.perception.in_the_loop import perceive

    return perceive(scene, args.perceive, args.detector)


def _nav_episodes(args: argparse.Namespace, scene: Any) -> Any:
    """`bench nav`'s episodes: loaded from --episodes-file when it exists, else generated (and
    saved there)."""
    from emonav import replay

    if args.episodes_file and Path(args.episodes_file).exists():
        name, episodes = replay.load_episodes(args.episodes_file)
        if name != scene.name:
            raise ValueError(f"{args.episodes_file} holds episodes of {name!r}, not {scene.name!r}")
        print(f"loaded {len(episodes)} episodes from {args.episodes_file}")
        return episodes
    episodes = replay.generate_episodes(scene, args.episodes, seed=args.seed)
    if args.episodes_file:
        replay.save_episodes(args.episodes_file, scene, args.seed, episodes)
        print(f"wrote {len(episodes)} episodes to {args.episodes_file}")
    return episodes


def _cmd_bench_nav(args: argparse.Namespace) -> int:
    from emonav import io, replay
    from emonav.bench import nav

    known = replay.planner_names()
    unknown = [p for p in args.planners if p not in known]
    if unknown:
        raise ValueError(f"unknown planner {unknown[0]!r}: known planners are {', '.join(known)}")
    scene, perceived, perception_note = _nav_scene(args)
    episodes = _nav_episodes(args, scene)
    if args.pedestrians == "reactive" and "proxemic-oracle" in args.planners:
        raise ValueError(
            "proxemic-oracle plans with the recorded future: it runs on replayed pedestrians "
            "only, not with --pedestrians reactive"
        )
    navigator, overrides = _navigator_params(args)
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
        print(f"wrote {io.write_json(args.json, report)}")
    if args.plots:
        gif = not args.no_gif
        if gif and args.pedestrians == "reactive":
            print("no GIF with --pedestrians reactive: it would draw the recordings, not them")
            gif = False
        written = nav.write_plots(scene, episodes, results, report, args.plots, labels, gif=gif)
        print(f"wrote {len(written)} plots to {args.plots}")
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
        help="planners on the same robot episodes of a real scene (replay benchmark)",
        epilog=_planners_epilog(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    bnav.add_argument("--scene", required=True, help="eth, hotel, zara01, … or a path")
    bnav.add_argument(
        "--planners", type=names, default=["straight", "orca"], help="comma-separated names"
    )
    bnav.add_argument("--baseline", help="planner the others are paired against (default: first)")
    bnav.add_argument("--episodes", type=positive_int, default=50, help="episodes (default 50)")
    bnav.add_argument("--seed", type=int, default=0, help="episode seed (default 0)")
    bnav.add_argument(
        "--episodes-file", type=Path, help="load episodes from this JSON, or save them to it"
    )
    bnav.add_argument("--json", type=Path, help="write the report")
    bnav.add_argument("--plots", type=Path, help="folder for paths, summary charts and a GIF")
    bnav.add_argument("--no-gif", action="store_true", help="skip the animation")
    bnav.add_argument(
        "--robot",
        choices=("holonomic", "unicycle", "bicycle"),
        default="holonomic",
        help="robot model (default holonomic: Pepper's base)",
    )
    bnav.add_argument(
        "--pedestrians",
        choices=("replay", "reactive"),
        default="replay",
        help="replay: people walk their recordings, blind to the robot (the IROS paper's "
        "protocol, default); reactive: each walks its recording but gives way to the robot (ORCA)",
    )
    _add_nav_tuning(bnav)
    bnav.set_defaults(func=_cmd_bench_nav)


def _add_nav_tuning(bnav: argparse.ArgumentParser) -> None:
    """`bench nav`'s parameter overrides, the bound and perception."""
    bnav.add_argument(
        "--gvo",
        type=_assignment,
        action="append",
        metavar="NAME=VALUE",
        help="set a GvoParams field of the GVO planners (repeatable), e.g. reach_weight=1.0",
    )
    bnav.add_argument(
        "--navigator",
        type=_assignment,
        action="append",
        metavar="NAME=VALUE",
        help="set a scalar NavigatorParams field of the GVO planners (repeatable), e.g. "
        "comfort_margin=0.1, or one of its estimator's: enkf.members=32",
    )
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


def register(bench_sub: Any) -> None:
    """Adds `perf`, `nav`, `predict` and `enkf` to `emonav bench`'s subparsers."""
    perf = bench_sub.add_parser("perf", help="speed figures, side by side with RVO2")
    perf.add_argument("--json", type=Path, help="also write the figures to this JSON file")
    perf.add_argument("--sizes", type=_sizes, default=(100, 1000), help="crowd sizes")
    perf.add_argument("--steps", type=positive_int, default=100, help="steps per run")
    perf.add_argument("--repeats", type=positive_int, default=5, help="interleaved repetitions")
    perf.set_defaults(func=_cmd_bench_perf)
    _add_nav(bench_sub)
    bpred = bench_sub.add_parser(
        "predict",
        help="path prediction: ADE/FDE on the ETH/UCY protocol (8 observed, 12 predicted)",
    )
    bpred.add_argument("--scene", help="eth, hotel, zara01, eth-sgan, … or a scene folder/file")
    bpred.add_argument(
        "--suite",
        help="dev: the five development scenes at 4.8 s and 8 s, choices leave-one-scene-out",
    )
    bpred.add_argument("--json", type=Path, help="write the report")
    bpred.add_argument("--plots", type=Path, help="folder for the worst and best windows")
    bpred.add_argument(
        "--limit", type=positive_int, help="only the first N observation instants (a quick run)"
    )
    bpred.add_argument(
        "--ablations", action="store_true", help="also emonav with each design choice changed"
    )
    bpred.set_defaults(func=_cmd_bench_predict)
    validation = bench_sub.add_parser(
        "enkf", help="EnKF-EM against synthetic truth (ORCA crowds with Table I parameters)"
    )
    validation.add_argument("--json", type=Path, help="also write the figures to this JSON file")
    validation.add_argument(
        "--seeds", type=_seeds, default=tuple(range(30)), help="crowd seeds (default 0–29)"
    )
    validation.set_defaults(func=_cmd_bench_enkf)
