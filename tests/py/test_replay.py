"""The replay benchmark from Python: episodes, planners, the report, and `emonav bench nav`."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from emonav import _core, cli, figures, replay
from emonav.bench import nav
from emonav.datasets import load_scene


def metric(success: bool, t: float, comfort: int = 0, reach: int = 0) -> dict[str, float]:
    return {
        "success": success, "time_s": t, "path_m": t * 0.8, "collisions_moving": 0,
        "collisions_standing": 0, "comfort_intrusions": comfort, "comfort_time_s": 0.1 * comfort,
        "reachability_intrusions": reach, "reachability_time_s": 0.1 * reach,
        "min_distance_m": 1.0, "mean_accel": 0.1, "max_accel": 1.0, "mean_jerk": 1.0,
        "max_jerk": 10.0, "braked": False, "comfort_appeared": 0, "comfort_braking": 0,
        "collisions_moving_appeared": 0, "collisions_moving_braking": 0,
    }  # fmt: skip


def test_paired_figures_on_known_numbers() -> None:
    base = [metric(True, 10.0, 2, 3), metric(True, 20.0, 1, 1), metric(False, 40.0, 5, 5)]
    other = [metric(True, 11.0, 0, 1), metric(True, 22.0, 0, 0), metric(True, 30.0, 0, 0)]
    p = nav.paired(base, other, baseline="base")
    assert p.both_succeeded == 2
    assert p.additional_time_pct == pytest.approx(10.0)  # (33 − 30) / 30
    assert p.intrusions_avoided == 17 - 1
    assert p.comfort_intrusions_avoided == 8
    agg = nav.aggregate(base)
    assert agg.success_rate == pytest.approx(2 / 3)
    assert agg.mean_time_s == pytest.approx(15.0)  # successful episodes only
    assert agg.comfort_intrusions == 8


def test_the_typed_figures_give_the_reports_keys_in_its_order() -> None:
    """Aggregate, Paired and BoundReport.to_json are the report's entries (docs/benchmarks.md,
    "JSON"): these keys, in this order, with plain int, float and str values."""
    base = [metric(True, 10.0, 2, 3), metric(False, 40.0, 5, 5)]
    agg = nav.aggregate(base).to_json()
    assert list(agg) == [
        "episodes", "success_rate", "collisions", "collisions_standing", "comfort_intrusions",
        "comfort_appeared", "comfort_braking", "collisions_moving_appeared",
        "collisions_moving_braking", "comfort_time_s", "reachability_intrusions",
        "reachability_time_s", "mean_time_s", "mean_path_m", "min_distance_m", "mean_accel",
        "max_accel", "mean_jerk", "braked_episodes",
    ]  # fmt: skip
    assert agg["episodes"] == 2 and agg["success_rate"] == 0.5 and agg["mean_time_s"] == 10.0
    assert all(type(v) in (int, float) for v in agg.values())
    p = nav.paired(base, base, baseline="gvo").to_json()
    assert list(p) == [
        "baseline", "both_succeeded", "additional_time_pct", "intrusions_avoided",
        "comfort_intrusions_avoided",
    ]  # fmt: skip
    assert p == {"baseline": "gvo", "both_succeeded": 1, "additional_time_pct": 0.0,
                 "intrusions_avoided": 0, "comfort_intrusions_avoided": 0}  # fmt: skip
    b = nav.bound_report(np.array([9.0, np.nan]), {"gvo": base}).to_json()
    assert list(b) == ["episodes_free", "episodes", "arrival_s", "planners"]
    assert b["arrival_s"] == [9.0, None]
    assert b["planners"]["gvo"] == {
        "both": 1, "time_over_bound_pct": pytest.approx(100 / 9), "comfort_where_avoidable": 2,
        "comfort_where_avoidable_appeared": 0, "comfort_where_unavoidable": 5,
    }  # fmt: skip
    assert list(b["planners"]["gvo"]) == [
        "both", "time_over_bound_pct", "comfort_where_avoidable",
        "comfort_where_avoidable_appeared", "comfort_where_unavoidable",
    ]  # fmt: skip


def test_planner_registry_and_unknown_names() -> None:
    assert {"straight", "orca"} <= set(replay.planner_names())
    known = ", ".join(replay.planner_names())
    with pytest.raises(
        ValueError, match=f"unknown planner 'teleport': known planners are {known}$"
    ):
        _core.run_episodes(
            _core.PedestrianTracks(np.zeros(1), np.zeros(1, np.int64), np.zeros((1, 2))), None, {},
            np.zeros((1, 6)) + [0, 0, 1, 0, 0, 5], "teleport", 0.1, 0.5, 0.25, 0.3, 0.83, 1.0,
        )  # fmt: skip


def test_the_presets_name_parameter_sets_of_the_algorithms(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """The registry names algorithms; the presets are named parameter sets of them, and every
    name `--planners` takes is one or the other; `bench nav --help` lists the presets with their
    descriptions."""
    presets = {p.name: p for p in replay.planner_presets()}
    assert list(presets) == [
        "straight", "orca", "gvo", "proxemic", "proxemic-neutral", "proxemic-cautious",
        "proxemic-oracle", "proxemic-look",
    ]  # fmt: skip
    assert replay.algorithm_names() == ["navigator", "orca", "straight"]
    assert replay.planner_names() == sorted({*presets, *replay.algorithm_names()})
    assert presets["proxemic-neutral"].algorithm == "navigator"
    assert dict(presets["proxemic-neutral"].changes)["navigator.proxemics"] == "neutral"
    assert dict(presets["proxemic-oracle"].changes)["forecast"] == "recorded"
    assert presets["orca"].changes == () and presets["orca"].algorithm == "orca"
    with pytest.raises(SystemExit):
        cli.main(["bench", "nav", "--help"])
    help_text = capsys.readouterr().out
    for p in presets.values():
        assert p.description and p.name in help_text and p.description in help_text, p.name


def test_a_preset_runs_as_its_algorithm_with_its_parameters_set_by_hand() -> None:
    """`proxemic-neutral` is `navigator` with proxemics neutral, `gvo` with proxemics off,
    `proxemic-cautious` with constant_velocity_hypothesis (the oracle's forecast is C++'s to set:
    tests/cpp/test_replay.cpp): the same metrics, episode for episode, on a synthetic crossing."""
    from emonav.navigation import NavigatorParams

    # one walking towards the robot, one crossing its way, one standing beside it
    walkers = {
        1: lambda t: (6 - 0.5 * t, 0.3),
        2: lambda t: (3.0, -4 + 1.2 * t),
        3: lambda t: (1, 1),
    }
    rows = np.array([(t, i, *at(t)) for t in np.arange(0, 20, 0.4) for i, at in walkers.items()])
    tracks = _core.PedestrianTracks(rows[:, 0], rows[:, 1].astype(np.int64), rows[:, 2:])
    episodes = [replay.Episode((-2.0, 0.0), (8.0, 0.0), 4.0, 40.0)]
    labels = {1: "sad", 2: "angry", 3: "neutral"}
    for preset, by_hand in [
        ("gvo", NavigatorParams(proxemics="off")),
        ("proxemic", NavigatorParams()),
        ("proxemic-neutral", NavigatorParams(proxemics="neutral")),
        ("proxemic-cautious", NavigatorParams(constant_velocity_hypothesis=True)),
    ]:
        ((a, ta),) = replay.run_on_tracks(tracks, episodes, preset, labels)
        ((b, tb),) = replay.run_on_tracks(tracks, episodes, "navigator", labels, navigator=by_hand)
        assert a == b, preset
        np.testing.assert_array_equal(ta, tb)
    ((plain, _),) = replay.run_on_tracks(tracks, episodes, "proxemic", labels)
    ((off, _),) = replay.run_on_tracks(tracks, episodes, "gvo", labels)
    assert plain != off, "the scene is too easy to tell the presets apart"


@pytest.mark.usefixtures("data")
def test_episodes_are_deterministic_and_round_trip(tmp_path: Path) -> None:
    scene = load_scene("hotel")
    a = replay.generate_episodes(scene, 5, seed=3)
    assert a == replay.generate_episodes(scene, 5, seed=3)
    assert a != replay.generate_episodes(scene, 5, seed=4)
    for e in a:
        assert e.distance > 3.0 and e.timeout > e.distance / 0.83
        assert scene.obstacle_map().distance(np.array([e.start, e.goal])).min() >= 0.6
    replay.save_episodes(tmp_path / "e.json", scene, 3, a)
    name, b = replay.load_episodes(tmp_path / "e.json")
    assert name == "hotel" and b == a
    (tmp_path / "bad.json").write_text("{}")
    with pytest.raises(ValueError, match=r"bad.json: not an episodes file"):
        replay.load_episodes(tmp_path / "bad.json")


@pytest.mark.usefixtures("data")
def test_bench_nav_report_has_the_stable_keys(tmp_path: Path) -> None:
    code = cli.main(
        ["bench", "nav", "--scene", "hotel", "--planners", "straight,orca", "--episodes", "3",
         "--json", str(tmp_path / "nav.json"), "--plots", str(tmp_path), "--no-gif"]
    )  # fmt: skip
    assert code == 0
    report = json.loads((tmp_path / "nav.json").read_text())
    assert report["scene"] == "hotel" and report["episodes"] == 3
    for name in ("straight", "orca"):
        assert set(report["planners"][name]) >= {
            "success_rate", "collisions", "comfort_intrusions", "reachability_intrusions",
            "mean_time_s", "mean_path_m", "min_distance_m", "comfort_appeared",
            "comfort_braking", "collisions_moving_appeared", "collisions_moving_braking",
        }  # fmt: skip
        agg = report["planners"][name]
        assert agg["comfort_appeared"] + agg["comfort_braking"] <= agg["comfort_intrusions"]
        assert (
            agg["collisions_moving_appeared"] + agg["collisions_moving_braking"]
            <= agg["collisions"]
        )
    assert set(report["paired"]["orca"]) >= {
        "baseline",
        "additional_time_pct",
        "intrusions_avoided",
    }
    assert report["paired"]["orca"]["baseline"] == "straight"
    assert (tmp_path / "nav_hotel_episode_000.png").exists()
    assert (tmp_path / "nav_hotel_success_rate.png").exists()


def bench_nav_report(tmp_path: Path, planners: str, *args: str) -> dict[str, Any]:
    """`emonav bench nav --scene hotel --planners P ARGS --json F` succeeds: F's report."""
    out = tmp_path / "nav.json"
    code = cli.main(["bench", "nav", "--scene", "hotel", "--planners", planners, *args,
                     "--json", str(out)])  # fmt: skip
    assert code == 0
    report: dict[str, Any] = json.loads(out.read_text())
    return report


@pytest.mark.usefixtures("data")
def test_bench_nav_runs_every_robot_model(tmp_path: Path) -> None:
    """The same episodes with a car: its box body is what the metrics measure, and the GVO
    planners plan for it; an unknown model is refused before anything runs."""
    scene = load_scene("hotel")
    episodes = replay.generate_episodes(scene, 2, seed=0)
    labels = nav.evaluation_labels(scene)
    disc = replay.run_planner(scene, episodes, "gvo", labels)
    car = replay.run_planner(
        scene, episodes, "gvo", labels, robot=replay.RobotConfig(model="bicycle")
    )
    assert [m["success"] for m, _ in car] == [True, True]
    assert any(m["path_m"] != n["path_m"] for (m, _), (n, _) in zip(car, disc, strict=True))
    with pytest.raises(ValueError, match="unknown robot model 'tank'"):
        replay.run_planner(scene, episodes, "gvo", labels, robot=replay.RobotConfig(model="tank"))
    report = bench_nav_report(tmp_path, "gvo", "--episodes", "1", "--robot", "unicycle")
    assert report["robot"] == "unicycle"


@pytest.mark.usefixtures("data")
def test_reactive_pedestrians_give_way_where_replayed_ones_walk_into_the_robot(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The same episodes, the robot driving straight at its goal and braking only for imminent
    contact: replayed pedestrians walk into it; responding ones give way, so fewer touch it. An
    unknown pedestrian model is refused, naming the known ones."""
    scene = load_scene("hotel")
    episodes = replay.generate_episodes(scene, 10, seed=0)
    labels = nav.evaluation_labels(scene)

    def contacts(pedestrians: str) -> int:
        cfg = replay.RobotConfig(pedestrians=pedestrians)
        runs = replay.run_planner(scene, episodes, "straight", labels, robot=cfg)
        return sum(m["collisions_moving"] + m["collisions_standing"] for m, _ in runs)

    blind, responding = contacts("replay"), contacts("reactive")
    assert blind >= 3 and responding < blind
    with pytest.raises(
        ValueError, match="pedestrians must be one of replay, reactive, got 'ghost'"
    ):
        replay.RobotConfig(pedestrians="ghost")
    report = bench_nav_report(tmp_path, "straight", "--episodes", "1", "--pedestrians", "reactive")
    assert report["pedestrians"] == "reactive"
    # the oracle needs the recorded future, which responding pedestrians do not follow
    args = ["bench", "nav", "--scene", "hotel", "--planners", "proxemic-oracle"]
    assert cli.main([*args, "--pedestrians", "reactive"]) == 2
    assert "proxemic-oracle plans with the recorded future" in capsys.readouterr().err
    assert cli.main([*args, "--episodes", "1"]) == 0


@pytest.mark.usefixtures("data")
def test_animation_of_an_episode(tmp_path: Path) -> None:
    scene = load_scene("zara01")
    episodes = replay.generate_episodes(scene, 1, seed=0)
    traj = np.array([[0.0, *episodes[0].start], [0.1, *episodes[0].start]])
    path = figures.animate_episode(scene, episodes[0], {"still": traj}, {}, tmp_path / "a.gif")
    assert path.read_bytes()[:6] in (b"GIF89a", b"GIF87a")


@pytest.mark.usefixtures("data")
def test_the_gvo_planners_are_tuned_from_the_benchmark(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`navigator=` (CLI: --gvo, --navigator) reaches the GVO planners: the defaults reproduce
    the plain run exactly, a changed field changes the runs, each planner still takes its
    proxemics from its name, and bad fields or values are refused by name."""
    from emonav.navigation import GvoParams, NavigatorParams

    scene = load_scene("hotel")
    episodes = replay.generate_episodes(scene, 5, seed=0)
    labels = nav.evaluation_labels(scene)

    def paths(planner: str, navigator: NavigatorParams | None) -> list[float]:
        runs = replay.run_planner(scene, episodes, planner, labels, navigator=navigator)
        return [m["path_m"] for m, _ in runs]

    plain = paths("proxemic", None)
    assert paths("proxemic", NavigatorParams()) == plain
    assert paths("proxemic", NavigatorParams(proxemics="off")) == plain  # the name decides
    assert paths("proxemic", NavigatorParams(gvo=GvoParams(horizon=1.5))) != plain
    with pytest.raises(ValueError, match=r"navigator must be an emonav\.navigation\.Navigator"):
        replay.run_planner(
            scene,
            episodes,
            "gvo",
            labels,
            navigator={"comfort_margin": 1},  # type: ignore[arg-type]
        )
    report = bench_nav_report(
        tmp_path, "gvo,proxemic", "--episodes", "2", "--gvo", "reach_weight=1.0",
        "--navigator", "comfort_margin=0.1", "--navigator", "enkf.members=32",
    )  # fmt: skip
    assert report["overrides"] == {
        "comfort_margin": 0.1,
        "enkf.members": 32,
        "gvo.reach_weight": 1.0,
    }
    assert "GVO planners with comfort_margin=0.1, enkf.members=32, gvo.reach_weight=1.0" in (
        capsys.readouterr().out
    )
    base = ["bench", "nav", "--scene", "hotel", "--planners", "gvo", "--episodes", "1"]
    for extra, message in [
        (["--gvo", "reach_wieght=1"], "--gvo: unknown field 'reach_wieght'; known fields are"),
        (["--gvo", "resolution=fine"], "--gvo resolution must be an integer, got 'fine'"),
        (["--gvo", "reach_weight=-1"], "gvo reach_weight must be >= 0, got -1"),
        (["--navigator", "proxemics=off"], "--navigator proxemics is set by each planner's name"),
        (["--gvo", "control_dt=0.2"], "--gvo control_dt is the episode's control period"),
        (["--navigator", "enkf.membrs=3"], "--navigator enkf.: unknown field 'membrs'"),
        (["--navigator", "enkf.members=1"], "members must be in [2, 10000], got 1"),
    ]:
        assert cli.main([*base, *extra]) == 2, extra
        assert message in capsys.readouterr().err, extra


def test_bench_nav_rejects_unknown_planners(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["bench", "nav", "--scene", "hotel", "--planners", "teleport"]) == 2
    assert "unknown planner 'teleport'" in capsys.readouterr().err


def test_replay_speed_figure() -> None:
    assert nav.replay_steps_per_s(repeats=1) > 1000


@pytest.mark.usefixtures("data")
@pytest.mark.parametrize("name", ["eth", "hotel", "zara01"])
def test_replay_reproduces_recorded_positions_at_annotation_times(name: str) -> None:
    scene = load_scene(name)
    tracks = replay.tracks_of(scene)
    times = scene.times()
    for t in times[:: max(1, len(times) // 40)]:
        ids, xy = scene.frame(t)
        got_ids, got_xy = tracks.at(t)
        order = np.argsort(ids, kind="stable")
        np.testing.assert_array_equal(got_ids, ids[order])
        np.testing.assert_array_equal(got_xy, xy[order])


@pytest.mark.usefixtures("data")
def test_the_bound_is_reported_beside_the_planners(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`--bound`: per episode the omniscient intrusion-free arrival (or none), and each planner
    against it. An episode some planner finished without a comfort intrusion has such a path, and
    the reference, which has no acceleration limit, is at most the grid's 5.5 % later than it."""
    report = bench_nav_report(tmp_path, "gvo,proxemic", "--episodes", "6", "--bound")
    b = report["bound"]
    assert b["episodes"] == 6 and len(b["arrival_s"]) == 6
    assert b["episodes_free"] == sum(t is not None for t in b["arrival_s"])
    for name in ("gvo", "proxemic"):
        assert set(b["planners"][name]) == {
            "both", "time_over_bound_pct", "comfort_where_avoidable",
            "comfort_where_avoidable_appeared", "comfort_where_unavoidable",
        }  # fmt: skip
        p = b["planners"][name]
        assert p["comfort_where_avoidable_appeared"] <= p["comfort_where_avoidable"]
        total = b["planners"][name]["comfort_where_avoidable"]
        total += b["planners"][name]["comfort_where_unavoidable"]
        assert total == report["planners"][name]["comfort_intrusions"]
        for m, t in zip(report["per_episode"][name], b["arrival_s"], strict=True):
            if m["success"] and m["comfort_intrusions"] == 0:
                assert t is not None and t <= 1.055 * m["time_s"] + 1e-9
    assert "bound (knows the future" in capsys.readouterr().out
    scene = load_scene("hotel")
    episodes = replay.generate_episodes(scene, 1, seed=0)
    for robot in (replay.RobotConfig(model="bicycle"), replay.RobotConfig(pedestrians="reactive")):
        with pytest.raises(ValueError, match="the bound is for the holonomic robot among replayed"):
            nav.run(scene, episodes, ["gvo"], robot=robot, progress=False, with_bound=True)
