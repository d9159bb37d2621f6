"""`emonav bench front`: the comfort-for-time curve of one NavigatorParams knob (the benchmark
is emonav.bench.nav.front): its arguments and handler, which imports the benchmark only when it
runs."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from emonav._argtypes import names, output_file
from emonav.bench.nav_cli import (
    add_episodes,
    add_overrides,
    add_robot,
    check_planners,
    field_overrides,
    nav_episodes,
    navigator_params,
)


def _values(text: str) -> list[str]:
    """--values: comma-separated numbers, kept as text (the knob's type converts them)."""
    found = [s.strip() for s in text.split(",") if s.strip()]
    try:
        [float(s) for s in found]
    except ValueError:
        found = []
    if not found:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated numbers like 0,0.25,0.5, got {text!r}"
        )
    return found


def _knob_params(args: argparse.Namespace) -> tuple[Any, list[Any], list[Any], dict[str, Any]]:
    """(the baselines' NavigatorParams or None, the swept planner's per value, the values, the
    overrides) of `bench front`; ValueError naming a knob NavigatorParams does not have (listing
    those it has), one that is no number, or a value out of the field's range."""
    from emonav.navigation import NavigatorParams

    numeric = sorted(
        name
        for name, _, default, _ in NavigatorParams.fields()
        if isinstance(default, int | float) and not isinstance(default, bool)
    )
    if args.knob not in numeric:
        what = "numeric field" if args.knob in _fields(NavigatorParams) else "field"
        raise ValueError(
            f"--knob: NavigatorParams has no {what} {args.knob!r}; its numeric fields are "
            f"{', '.join(numeric)}"
        )
    base, overrides = navigator_params(args)
    if args.knob in overrides:
        raise ValueError(f"--navigator {args.knob}: it is the knob --knob sweeps")
    values, params = [], []
    for text in args.values:
        value = field_overrides(NavigatorParams, [(args.knob, text)], "--values")[args.knob]
        try:
            params.append((base or NavigatorParams()).replace(**{args.knob: value}))
        except ValueError as exc:
            raise ValueError(f"--values {text}: {exc}") from None
        values.append(value)
    if len(set(values)) != len(values):
        raise ValueError(f"--values repeats a value: {', '.join(args.values)}")
    return base, params, values, overrides


def _fields(cls: Any) -> set[str]:
    return {name for name, _, _, _ in cls.fields()}


def _cmd_bench_front(args: argparse.Namespace) -> int:
    from emonav import io, replay
    from emonav.bench import nav
    from emonav.bench.nav import front
    from emonav.datasets import load_scene

    base, params, values, overrides = _knob_params(args)
    check_planners(args, [args.planner, *args.baselines])
    if args.planner in args.baselines:
        raise ValueError(f"--planner {args.planner} is swept: it cannot be a baseline too")
    navigators = [p.name for p in replay.planner_presets() if p.algorithm == "navigator"]
    if args.planner not in [*navigators, "navigator"]:
        raise ValueError(
            f"--planner {args.planner}: the knob is a NavigatorParams field, so the planner "
            f"swept is a Navigator's: one of {', '.join(navigators)}"
        )
    if args.bound and (args.robot, args.pedestrians) != ("holonomic", "replay"):
        raise ValueError(
            "the omniscient reference is for the holonomic robot among replayed pedestrians "
            f"(got --robot {args.robot}, --pedestrians {args.pedestrians}): add --no-bound"
        )
    scene = load_scene(args.scene)
    episodes = nav_episodes(args, scene, args.episodes_file)
    labels = nav.evaluation_labels(scene)
    robot = replay.RobotConfig(model=args.robot, pedestrians=args.pedestrians)
    if overrides:
        print("GVO planners with " + ", ".join(f"{k}={v}" for k, v in overrides.items()))
    results = front.run_front(
        scene, episodes, labels, planner=args.planner, knob=args.knob, params=params,
        values=values, baselines=args.baselines, base_params=base, robot=robot,
        with_bound=args.bound,
    )  # fmt: skip
    report = front.front_report(results, planner=args.planner, knob=args.knob, values=values)
    report |= {"seed": args.seed, "robot": args.robot, "pedestrians": args.pedestrians,
               "overrides": overrides}  # fmt: skip
    print(front.format_front(report))
    stem = f"front_{Path(scene.name).stem}_{args.knob}"
    json_path = args.json or Path(args.out) / f"{stem}.json"
    print(f"wrote {io.write_json(json_path, nav.json_safe(report))}")
    print(f"wrote {nav.write_front_plot(report, args.plot or Path(args.out) / f'{stem}.png')}")
    return 0


def add_front(bench_sub: Any) -> None:
    bfront = bench_sub.add_parser(
        "front",
        help="the comfort-for-time trade: comfort intrusions against additional time over gvo, "
        "one NavigatorParams knob swept (JSON and PNG)",
    )
    bfront.add_argument("--scene", required=True, help="eth, hotel, zara01, … or a path")
    bfront.add_argument(
        "--knob",
        default="caution",
        help="the numeric NavigatorParams field swept (default caution), e.g. comfort_margin",
    )
    bfront.add_argument(
        "--values",
        type=_values,
        default=["0", "0.25", "0.5", "0.75", "1"],
        help="the knob's values, comma-separated (default 0,0.25,0.5,0.75,1)",
    )
    bfront.add_argument(
        "--planner", default="proxemic", help="the planner swept (default proxemic)"
    )
    bfront.add_argument(
        "--baselines",
        type=names,
        default=["gvo", "straight", "orca"],
        help="run once each; the first is the one the additional time is over "
        "(default gvo,straight,orca)",
    )
    add_episodes(bfront)
    bfront.add_argument(
        "--bound",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="the omniscient reference and each point's time over it (default: on)",
    )
    add_robot(bfront)
    add_overrides(bfront)
    bfront.add_argument("--out", default="out", help="folder of the default outputs (default out)")
    bfront.add_argument(
        "--json", type=output_file, help="the JSON (default OUT/front_SCENE_KNOB.json)"
    )
    bfront.add_argument(
        "--plot", type=output_file, help="the PNG (default OUT/front_SCENE_KNOB.png)"
    )
    bfront.set_defaults(func=_cmd_bench_front)
