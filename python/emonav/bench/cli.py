"""The benchmark commands: `emonav bench perf`, `bench predict`, `bench enkf`, `bench soak`;
`bench nav` and `bench front` are emonav.bench.nav_cli's, `bench track` the perception's
(emonav.perception.cli). Each handler imports its benchmark only when it runs."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from emonav._argtypes import output_file, output_folder, positive_int, seed
from emonav.bench.nav_cli import register as register_nav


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
    from emonav.bench import pepper

    pepper_figures, pepper_note = pepper.perf_figures(args.repeats)
    figures.update(pepper_figures)
    progress(f"pepper: done ({pepper_note})")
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
    from emonav.bench import predict, predict_ablations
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
        rep["ablations"] = predict_ablations.run_ablations(scene, result, limit=args.limit)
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


def _cmd_bench_soak(args: argparse.Namespace) -> int:
    from emonav import io
    from emonav.bench import soak

    rep = soak.run(
        args.steps,
        people=args.people,
        block=args.block,
        seed=args.seed,
        progress=lambda msg: print(msg, file=sys.stderr, flush=True),
    )
    print(soak.format_report(rep))
    if args.json:
        print(f"wrote {io.write_json(args.json, rep)}")
    return 0


def register(bench_sub: Any) -> None:
    """Adds `perf`, `nav`, `front`, `predict`, `enkf` and `soak` to `emonav bench`'s subparsers."""
    perf = bench_sub.add_parser("perf", help="speed figures, side by side with RVO2")
    perf.add_argument("--json", type=output_file, help="also write the figures to this JSON file")
    perf.add_argument("--sizes", type=_sizes, default=(100, 1000), help="crowd sizes")
    perf.add_argument("--steps", type=positive_int, default=100, help="steps per run")
    perf.add_argument("--repeats", type=positive_int, default=5, help="interleaved repetitions")
    perf.set_defaults(func=_cmd_bench_perf)
    register_nav(bench_sub)
    bpred = bench_sub.add_parser(
        "predict",
        help="path prediction: ADE/FDE on the ETH/UCY protocol (8 observed, 12 predicted)",
    )
    bpred.add_argument("--scene", help="eth, hotel, zara01, eth-sgan, … or a scene folder/file")
    bpred.add_argument(
        "--suite",
        help="dev: the five development scenes at 4.8 s and 8 s, choices leave-one-scene-out",
    )
    bpred.add_argument("--json", type=output_file, help="write the report")
    bpred.add_argument("--plots", type=output_folder, help="folder for the worst and best windows")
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
    validation.add_argument(
        "--json", type=output_file, help="also write the figures to this JSON file"
    )
    validation.add_argument(
        "--seeds", type=_seeds, default=tuple(range(30)), help="crowd seeds (default 0–29)"
    )
    validation.set_defaults(func=_cmd_bench_enkf)
    bsoak = bench_sub.add_parser(
        "soak", help="memory and step time over a long run with people coming and going"
    )
    bsoak.add_argument("--steps", type=positive_int, default=100_000, help="steps of 0.1 s")
    bsoak.add_argument("--people", type=positive_int, default=20, help="people at once")
    bsoak.add_argument("--block", type=positive_int, default=5000, help="steps per report line")
    bsoak.add_argument("--seed", type=seed, default=0, help="crowd seed (default 0)")
    bsoak.add_argument("--json", type=output_file, help="write the report")
    bsoak.set_defaults(func=_cmd_bench_soak)
