"""`emonav bench nav` on several scenes (the suite's total) and `emonav bench front` (a knob
swept): their figures on known numbers, end to end on small synthetic crowds, and bad input."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from emonav import cli
from emonav.bench import nav
from emonav.bench.nav import suite
from emonav.navigation import NavigatorParams


def metric(success: bool, t: float, comfort: int = 0, collisions: int = 0) -> dict[str, Any]:
    """One episode's metrics (replay.hpp's EpisodeMetrics), the rest zero."""
    return {
        "success": success, "time_s": t, "path_m": t * 0.8, "collisions_moving": collisions,
        "collisions_standing": 0, "comfort_intrusions": comfort, "comfort_time_s": 0.1 * comfort,
        "reachability_intrusions": 0, "reachability_time_s": 0.0, "min_distance_m": 1.0,
        "mean_accel": 0.1, "max_accel": 1.0, "mean_jerk": 1.0, "max_jerk": 10.0, "braked": False,
        "comfort_appeared": 0, "comfort_braking": 0, "collisions_moving_appeared": 0,
        "collisions_moving_braking": 0,
    }  # fmt: skip


def scene_report(
    base: list[dict[str, Any]], other: list[dict[str, Any]], arrival: list[float | None]
) -> dict[str, Any]:
    """The parts of a scene's report (json_report) the suite reads."""
    return {"per_episode": {"gvo": base, "proxemic": other}, "bound": {"arrival_s": arrival}}


def test_the_suites_total_pools_the_episodes_and_the_mean_weighs_scenes_alike() -> None:
    """Two scenes of known episodes: the total is ratios of sums over all episodes, the mean
    over scenes the mean of the scenes' own figures, each worked out here by hand."""
    a = scene_report(
        [metric(True, 10, comfort=4, collisions=2), metric(True, 20, comfort=6)],
        [metric(True, 12, comfort=1), metric(False, 60, comfort=1, collisions=1)],
        [8.0, None],
    )
    b = scene_report(
        [metric(True, 30, comfort=10), metric(False, 90, collisions=2)],
        [metric(True, 33, comfort=2), metric(True, 40, comfort=0)],
        [25.0, 35.0],
    )
    doc = suite.suite_report({"a": a, "b": b}, "gvo", episodes=2)
    scene_a = doc["per_scene"]["a"]["ratios"]["proxemic"]
    assert scene_a["comfort_ratio"] == pytest.approx(2 / 10)
    assert scene_a["collisions_ratio"] == pytest.approx(1 / 2)
    assert scene_a["additional_time_pct"] == pytest.approx(20.0)  # 12 vs 10, both finished
    assert scene_a["time_over_bound_pct"] == pytest.approx(50.0)  # 12 vs 8
    scene_b = doc["per_scene"]["b"]["ratios"]["proxemic"]
    assert scene_b["comfort_ratio"] == pytest.approx(2 / 10)
    assert scene_b["collisions_ratio"] == 0.0
    assert scene_b["additional_time_pct"] == pytest.approx(10.0)  # 33 vs 30
    assert scene_b["time_over_bound_pct"] == pytest.approx(100 * (73 - 60) / 60)

    total = doc["total"]
    assert total["episodes"] == 4 and total["scenes"] == 2
    pro = total["ratios"]["proxemic"]
    assert pro["success_rate"] == pytest.approx(3 / 4)
    assert pro["comfort_intrusions"] == 4 and pro["collisions"] == 1
    assert pro["comfort_ratio"] == pytest.approx(4 / 20)  # Σ 4 over the baseline's Σ 20
    assert pro["collisions_ratio"] == pytest.approx(1 / 4)
    # the episodes both finished: (12 + 33) against (10 + 30)
    assert pro["additional_time_pct"] == pytest.approx(100 * (45 - 40) / 40)
    assert total["paired"]["proxemic"]["both_succeeded"] == 2
    # where a path exists and proxemic finished: (12 + 33 + 40) against (8 + 25 + 35)
    assert pro["time_over_bound_pct"] == pytest.approx(100 * (85 - 68) / 68)
    assert total["bound"]["episodes_free"] == 3 and "arrival_s" not in total["bound"]
    gvo = total["ratios"]["gvo"]
    assert gvo["comfort_ratio"] is None and gvo["additional_time_pct"] is None
    assert gvo["time_over_bound_pct"] == pytest.approx(100 * (40 - 33) / 33)  # 10 + 30, 8 + 25
    assert total["planners"]["proxemic"]["mean_time_s"] == pytest.approx((12 + 33 + 40) / 3)

    mean = doc["mean_over_scenes"]["proxemic"]
    assert mean["comfort_ratio"] == pytest.approx(0.2)
    assert mean["collisions_ratio"] == pytest.approx(0.25)
    assert mean["additional_time_pct"] == pytest.approx(15.0)
    assert mean["success_rate"] == pytest.approx(0.75)
    assert doc["mean_over_scenes"]["gvo"]["comfort_ratio"] is None

    table = suite.format_suite(doc)
    assert "comfort ÷ gvo" in table and "total" in table and "mean/scene" in table
    assert "+12.5%" in table  # the total's additional time


def test_a_ratio_to_a_baseline_without_intrusions_is_undefined() -> None:
    quiet = scene_report([metric(True, 10)], [metric(True, 10, comfort=1)], [9.0])
    busy = scene_report([metric(True, 10, comfort=2)], [metric(True, 10, comfort=1)], [9.0])
    doc = suite.suite_report({"quiet": quiet, "busy": busy}, "gvo")
    assert doc["per_scene"]["quiet"]["ratios"]["proxemic"]["comfort_ratio"] is None
    assert doc["total"]["ratios"]["proxemic"]["comfort_ratio"] == pytest.approx(1.0)
    mean = doc["mean_over_scenes"]["proxemic"]
    assert mean["comfort_ratio"] == pytest.approx(0.5) and mean["comfort_ratio_scenes"] == 1
    assert mean["collisions_ratio"] is None and mean["collisions_ratio_scenes"] == 0


def crowd(path: Path, seed: int) -> Path:
    """A Social-GAN file (frame ped x y, a row every 0.4 s) of a small synthetic crowd: walkers
    crossing a 14 m × 8 m plaza both ways for a minute, one entering every 3.2 s."""
    rng = np.random.default_rng(seed)
    rows = []
    for pid in range(20):
        frame0, y0 = 80 * pid, rng.uniform(0.5, 7.5)  # 25 fps: 3.2 s apart
        speed = rng.uniform(0.9, 1.4) * (1 if pid % 2 else -1)
        x0 = 0.0 if speed > 0 else 14.0
        for k in range(int(14 / abs(speed) / 0.4)):
            t = (frame0 + 10 * k) / 25
            rows.append((frame0 + 10 * k, pid, x0 + speed * 0.4 * k, y0 + 0.2 * np.sin(t)))
    rows.sort()
    path.write_text("".join(f"{f}\t{p}\t{x:.3f}\t{y:.3f}\n" for f, p, x, y in rows))
    return path


@pytest.fixture(scope="module")
def plazas(tmp_path_factory: pytest.TempPathFactory) -> list[str]:
    folder = tmp_path_factory.mktemp("plazas")
    return [str(crowd(folder / "plaza_a.txt", 1)), str(crowd(folder / "plaza_b.txt", 2))]


def run_json(args: list[str], out: Path) -> dict[str, Any]:
    assert cli.main([*args, "--json", str(out)]) == 0
    doc: dict[str, Any] = json.loads(out.read_text())
    return doc


def test_bench_nav_on_two_scenes_reports_each_and_their_total(
    plazas: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`--scene A,B`: each scene's report is the one `--scene A` alone writes (the same
    protocol), and the total is the suite's aggregation of those reports."""
    common = ["--planners", "straight,orca", "--episodes", "2", "--seed", "0", "--bound"]
    doc = run_json(["bench", "nav", "--scene", ",".join(plazas), *common], tmp_path / "s.json")
    out = capsys.readouterr().out
    assert doc["scenes"] == plazas and doc["suite"] is None and doc["baseline"] == "straight"
    assert "== " + plazas[1] in out and "mean/scene" in out
    alone = run_json(["bench", "nav", "--scene", plazas[0], *common], tmp_path / "a.json")
    first = doc["per_scene"][plazas[0]]
    for key in ("planners", "paired", "per_episode", "bound"):
        for part in (first[key], alone[key]):
            for row in part.values() if key == "planners" else []:
                row.pop("run_seconds")
        assert first[key] == alone[key], key
    reports = {name: doc["per_scene"][name] for name in plazas}
    expected = nav.json_safe(suite.total(reports, "straight"))
    for row in doc["total"]["planners"].values():
        row.pop("run_seconds", None)
    assert doc["total"] == expected
    for name in ("straight", "orca"):
        assert doc["total"]["planners"][name]["comfort_intrusions"] == sum(
            r["planners"][name]["comfort_intrusions"] for r in reports.values()
        )
    assert doc["total"]["episodes"] == 4


def test_the_suite_in_two_processes_gives_the_same_figures(
    plazas: list[str], tmp_path: Path
) -> None:
    common = ["bench", "nav", "--scene", ",".join(plazas), "--planners", "straight",
              "--episodes", "1"]  # fmt: skip
    one = run_json(common, tmp_path / "one.json")
    two = run_json([*common, "--jobs", "2"], tmp_path / "two.json")
    assert two["total"]["ratios"] == one["total"]["ratios"]
    for name in plazas:
        assert two["per_scene"][name]["per_episode"] == one["per_scene"][name]["per_episode"]


def test_bench_front_writes_a_point_per_knob_value(plazas: list[str], tmp_path: Path) -> None:
    args = ["bench", "front", "--scene", plazas[0], "--knob", "comfort_margin", "--values",
            "0,0.3", "--episodes", "2", "--baselines", "gvo,straight", "--planner", "proxemic",
            "--plot", str(tmp_path / "front.png")]  # fmt: skip
    doc = run_json(args, tmp_path / "front.json")
    assert doc["knob"] == "comfort_margin" and doc["values"] == [0.0, 0.3]
    assert [p["value"] for p in doc["points"]] == [0.0, 0.3]
    for p in doc["points"]:
        assert set(p) >= {
            "planner", "success_rate", "comfort_intrusions", "collisions", "additional_time_pct",
            "both_succeeded", "comfort_intrusions_avoided", "time_over_bound_pct",
            "dominates_paper",
        }  # fmt: skip
        assert p["planner"] == f"proxemic comfort_margin={p['value']:g}"
    assert list(doc["baselines"]) == ["gvo", "straight"]
    assert doc["baselines"]["gvo"]["additional_time_pct"] == 0.0
    assert doc["bound"]["episodes"] == 2
    assert doc["paper"]["additional_time_pct"] == 11.89
    assert (tmp_path / "front.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--knob", "cuation"], "--knob: NavigatorParams has no field 'cuation'; its numeric "
         "fields are "),
        (["--knob", "running_mean"], "NavigatorParams has no numeric field 'running_mean'"),
        (["--knob", "comfort_margin", "--values", "0,-1"],
         "--values -1: navigator comfort_margin must be >= 0, got -1"),
        (["--knob", "comfort_margin", "--values", "0.1,0.1"], "--values repeats a value"),
        (["--knob", "comfort_margin", "--navigator", "comfort_margin=0.2"],
         "--navigator comfort_margin: it is the knob --knob sweeps"),
        (["--knob", "comfort_margin", "--planner", "gvo"], "--planner gvo is swept"),
        (["--knob", "comfort_margin", "--planner", "orca", "--baselines", "gvo"],
         "--planner orca: the knob is a NavigatorParams field"),
        (["--knob", "comfort_margin", "--baselines", "gvo,teleport"], "unknown planner 'teleport'"),
        (["--knob", "comfort_margin", "--robot", "unicycle"], "the omniscient reference is for "
         "the holonomic robot among replayed pedestrians (got --robot unicycle, --pedestrians "
         "replay): add --no-bound"),
    ],
)  # fmt: skip
def test_bench_front_refuses_bad_input_before_running(
    extra: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert cli.main(["bench", "front", "--scene", "atlantis", *extra]) == 2
    err = capsys.readouterr().err
    assert message in err, err
    if "has no" in message:
        assert "comfort_margin" in err  # the valid ones are listed


def test_the_default_knob_is_caution_and_its_range_is_checked(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert "caution" in {name for name, _, _, _ in NavigatorParams.fields()}
    assert cli.main(["bench", "front", "--scene", "hotel", "--values", "0,1.5"]) == 2
    assert "caution must be in [0, 1], got 1.5" in capsys.readouterr().err


@pytest.mark.parametrize(
    "bad",
    [
        ["bench", "front", "--scene", "hotel", "--values", "0,x"],
        ["bench", "nav", "--suite", "dev", "--scene", "hotel"],
        ["bench", "nav", "--suite", "all"],
        ["bench", "nav", "--scene", "hotel", "--jobs", "0"],
    ],
)
def test_bad_arguments_exit_2(bad: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        cli.main(bad)
    assert exc.value.code == 2
    assert "error:" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("scenes", "extra", "message"),
    [
        ("PLAZA,atlantis", [], "'atlantis' is neither a known scene"),
        ("PLAZA,PLAZA", [], "names 'PLAZA' more than once"),
        ("PLAZA,PLAZA2", ["--perceive", "video"], "--perceive tracks one scene's video"),
        ("PLAZA,PLAZA2", ["--baseline", "gvo"], "baseline 'gvo' is not among the planners"),
        ("PLAZA,PLAZA2", ["--gvo", "reach_wieght=1"], "--gvo: unknown field 'reach_wieght'"),
    ],
)
def test_bench_nav_refuses_a_bad_suite_before_running(
    plazas: list[str],
    scenes: str,
    extra: list[str],
    message: str,
    capsys: pytest.CaptureFixture[str],
) -> None:
    scenes = scenes.replace("PLAZA2", plazas[1]).replace("PLAZA", plazas[0])
    message = message.replace("PLAZA", plazas[0])
    args = ["bench", "nav", "--scene", scenes, "--planners", "straight", *extra]
    assert cli.main(args) == 2
    assert message in capsys.readouterr().err


def test_a_named_suite_runs_its_scenes_and_keeps_an_episodes_file_per_scene(
    plazas: list[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """`--suite dev` runs the suite's scenes (here the two plazas stand in for the five
    development scenes); `--episodes-file F` keeps one file per scene beside F, which the next
    run loads."""
    from emonav.bench import nav_cli

    assert nav_cli._suite_scenes("dev") == ["eth", "hotel", "zara01", "zara03", "students01"]
    monkeypatch.setattr(nav_cli, "_suite_scenes", lambda suite: plazas)
    args = ["bench", "nav", "--suite", "dev", "--planners", "straight", "--episodes", "1",
            "--episodes-file", str(tmp_path / "eps.json")]  # fmt: skip
    doc = run_json(args, tmp_path / "dev.json")
    assert doc["suite"] == "dev" and doc["scenes"] == plazas
    files = sorted(p.name for p in tmp_path.glob("eps_*.json"))
    assert files == ["eps_plaza_a.json", "eps_plaza_b.json"]
    again = run_json([*args[:-4], "--episodes", "3", *args[-2:]], tmp_path / "again.json")
    assert again["total"]["episodes"] == 2  # loaded, not drawn anew
