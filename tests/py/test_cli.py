"""The command line, the demo and the benchmark, end to end on small inputs."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from emonav import cli, demo, io, plots
from emonav.scenarios import circle_swap, corridor

ROOT = Path(__file__).resolve().parents[2]


def test_version_and_help(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        cli.main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.startswith("emonav 0.")


def test_demo_scenarios_arrive_without_crossing_walls() -> None:
    for scenario in (circle_swap(), corridor()):
        crowd = scenario.crowd(0.1)
        traj = crowd.simulate(1200, scenario.goals, scenario.speeds, arrival_radius=0.1)
        n = traj.shape[1]
        arrived = int((np.linalg.norm(traj[-1] - scenario.goals, axis=1) < 0.1).sum())
        assert arrived == n, f"{scenario.name}: {arrived}/{n} arrived"
        # ORCA lets people overlap slightly when its program is infeasible in dense crossings;
        # these scenes keep it to a few centimetres.
        r = crowd.radius
        gap = np.linalg.norm(traj[:, :, None] - traj[:, None, :], axis=3) - (r[:, None] + r)
        gap[:, np.arange(n), np.arange(n)] = np.inf
        assert gap.min() > -0.1
        if scenario.obstacles is not None:
            wall = scenario.obstacles.distance(traj.reshape(-1, 2)).reshape(traj.shape[:2])
            assert (wall - r).min() >= -1e-9


def _check_demo_output(folder: Path, scene: str, out: str) -> None:
    assert "wrote:" in out and "gvo" in out and "proxemic" in out
    report = json.loads((folder / "metrics.json").read_text())
    assert report["scene"] == scene and report["episodes"] == 1
    assert set(report["planners"]) == {"gvo", "proxemic"}
    assert report["paired"]["proxemic"]["baseline"] == "gvo"
    table = (folder / "metrics.md").read_text()
    assert "| gvo |" in table and "| proxemic |" in table
    assert "could have reached the goal without any comfort intrusion in" in table
    assert set(report["bound"]["planners"]) == {"gvo", "proxemic"}
    path_plot = folder / f"nav_{scene}_episode_000.png"
    assert path_plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (folder / f"nav_{scene}_comfort_intrusions.png").stat().st_size > 0
    for path in (folder / "metrics.md", path_plot):
        assert str(path) in out, f"{path} not printed"
    assert not list(folder.glob(".*")), "temporary files left behind"


def test_demo_on_the_synthetic_crowd_writes_table_plots_and_gif(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["demo", "--out", str(tmp_path), "--episodes", "1", "--planners", "gvo,proxemic"]
    assert cli.main([*args, "--synthetic"]) == 0
    out = capsys.readouterr().out
    assert "SYNTHETIC ORCA crowd" in out
    _check_demo_output(tmp_path, "synthetic", out)
    (gif,) = tmp_path.glob("demo_synthetic_episode_*.gif")
    assert gif.read_bytes()[:6] in (b"GIF89a", b"GIF87a")
    assert json.loads((tmp_path / "metrics.json").read_text())["data"]["synthetic"] is True


def test_demo_on_hotel_when_the_data_is_there(
    data: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    if not (data / "trajectories" / "ETH" / "seq_hotel").exists():
        pytest.skip(f"no seq_hotel under {data}")
    args = ["demo", "--out", str(tmp_path), "--episodes", "1", "--planners", "gvo,proxemic"]
    assert cli.main([*args, "--no-gif"]) == 0
    out = capsys.readouterr().out
    assert "SYNTHETIC" not in out and "recorded crowd" in out
    _check_demo_output(tmp_path, "hotel", out)
    assert not list(tmp_path.glob("*.gif"))


def test_demo_without_data_says_so_and_runs_synthetic(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def missing() -> None:
        raise FileNotFoundError("no data folder: tried here")

    monkeypatch.setattr(demo, "find_data_root", missing)
    d = demo.demo_scene("hotel")
    assert d.synthetic and d.scene.name == "synthetic"
    assert "no data folder: tried here" in d.description and "EMONAV_DATA" in d.description


def test_demo_with_data_refuses_an_unknown_scene_instead_of_going_synthetic(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    assert cli.main(["demo", "--scene", "nowhere", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "'nowhere' is neither a known scene" in err
    assert not out.exists()


def test_demo_rejects_an_unknown_planner(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    assert cli.main(["demo", "--planners", "gvo,teleport", "--out", str(out)]) == 2
    assert "unknown planner 'teleport'" in capsys.readouterr().err
    assert not out.exists()


def test_animation_is_a_gif(tmp_path: Path) -> None:
    traj = np.cumsum(np.full((6, 3, 2), 0.1), axis=0)
    path = plots.animate_crowds(
        tmp_path / "a.gif", [("t", traj, np.full(3, 0.3), np.arange(3), None)], 0.1, every=1
    )
    assert path.read_bytes()[:6] in (b"GIF89a", b"GIF87a")


def test_bench_perf_writes_named_figures(tmp_path: Path) -> None:
    target = tmp_path / "perf.json"
    code = cli.main(
        ["bench", "perf", "--json", str(target), "--sizes", "20", "--steps", "3", "--repeats", "1"]
    )
    assert code == 0
    figures = json.loads(target.read_text())
    # One repetition: each ratio is the quotient of the figures it is made of.
    assert figures["orca_vs_rvo2_ratio_20"] == pytest.approx(
        figures["orca_us_per_agent_step_20"] / figures["rvo2_us_per_agent_step_20"], rel=1e-9
    )
    for key in ("predict_us_50peds_48steps", "gvo_extrapolation_ratio_50peds"):
        assert math.isfinite(figures[key]) and figures[key] > 0, key
    assert figures["environment"]["single_threaded"] is True


@pytest.mark.parametrize(
    "bad", [["bench", "perf", "--sizes", "x"], ["bench", "perf", "--steps", "0"]]
)
def test_bench_rejects_bad_arguments(bad: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        cli.main(bad)
    assert exc.value.code == 2
    assert "error" in capsys.readouterr().err


def test_atomic_write_leaves_the_old_file_on_failure(tmp_path: Path) -> None:
    target = tmp_path / "f.json"
    io.write_json(target, {"a": 1})
    with pytest.raises(ValueError):
        io.write_json(target, {"a": float("nan")})  # NaN is not JSON: refused, not half-written
    assert json.loads(target.read_text()) == {"a": 1}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.json"]


def test_console_script_and_examples_run() -> None:
    exe = Path(sys.executable).parent / "emonav"
    r = subprocess.run([str(exe), "--help"], capture_output=True, text=True, check=True)
    assert "demo" in r.stdout and "bench" in r.stdout
    r = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "crowd_swap.py")], capture_output=True, text=True
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert "12/12 arrived" in r.stdout
