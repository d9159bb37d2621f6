"""`emonav run` and the control loop's safety: the rehearsal over libqi (emonav pepper-sim in a
subprocess, always ended), a killed emulator mid-run, a stale or garbage tracker, a slow
planner cycle; a hung robot call and a clock jump (issue #22)."""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from emonav.cli import main
from emonav.navigation import Navigator
from emonav.robot_link import RobotLinkError, SimulatedLink, run_navigation
from emonav.robot_link.run import LiveTracker, RunLog, StaleTrackerError, run_robot


def crowd_file(path: Path) -> Path:
    """A small Social-GAN crowd (frame, id, x, y every 10 frames = 0.4 s): one person crossing
    the robot's line at 0.5 m/s, one standing beside it, one walking the other way."""
    rows = []
    for k in range(0, 120):
        f, t = 10 * k, 0.4 * k
        rows.append((f, 1, 2.0, 4.0 - 0.5 * t))
        rows.append((f, 2, 1.2, 1.4))
        rows.append((f, 3, 6.0 - 0.4 * t, -1.6))
    path.write_text("".join(f"{f}\t{i}\t{x:.3f}\t{y:.3f}\n" for f, i, x, y in rows))
    return path


def read_log(path: Path) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    lines = [json.loads(x) for x in path.read_text().splitlines()]
    return lines[:-1], lines[-1]["end"]


def test_rehearsal_reaches_the_goal_over_libqi_without_collision(
    tmp_path: Path, capsys: Any
) -> None:
    from emonav.naoqi import EmulatorProcess

    scene = crowd_file(tmp_path / "crowd.txt")
    log = tmp_path / "run.jsonl"
    with EmulatorProcess(["--scene", str(scene), "--start", "0,0"]) as sim:
        code = main(
            [
                "run",
                "--robot",
                sim.url,
                "--tracks",
                "sim",
                "--goal",
                "4,0",
                "--max-time",
                "40",
                "--log",
                str(log),
            ]
        )
        out = capsys.readouterr().out
        import qi

        session = qi.Session()
        session.connect(sim.url)
        stats = session.service("EmonavSim").getStats()
        pose = session.service("EmonavSim").truePose()
        session.close()
    assert code == 0, out
    assert "run: goal" in out and "loop rate:" in out and "navigator" in out
    cycles, end = read_log(log)
    assert end["reason"] == "goal" and end["reached"] and end["stop_reason"] is None
    assert math.dist(pose[:2], (4.0, 0.0)) <= 0.35
    assert stats["collisions"] == 0 and stats["min_distance"] > 0.25
    assert stats["target"] == [0.0, 0.0, 0.0]  # stopped at the goal
    assert len(cycles) == end["cycles"] > 50
    first = cycles[0]
    assert set(first) >= {"t", "state", "command", "people", "labels", "stage_ms"}
    assert {p[0] for p in first["people"]} == {1, 2, 3}
    assert set(first["labels"].values()) <= {"happy", "angry", "sad", "neutral"}


def test_killing_the_emulator_mid_run_stops_run_with_the_reason_logged(
    tmp_path: Path, capsys: Any
) -> None:
    from emonav.naoqi import EmulatorProcess

    scene = crowd_file(tmp_path / "crowd.txt")
    log = tmp_path / "run.jsonl"
    with EmulatorProcess(["--scene", str(scene), "--die-after", "1.0"]) as sim:
        t0 = time.monotonic()
        code = main(
            [
                "run",
                "--robot",
                sim.url,
                "--tracks",
                "sim",
                "--goal",
                "4,0",
                "--max-time",
                "30",
                "--log",
                str(log),
            ]
        )
        assert time.monotonic() - t0 < 10
        assert not sim.alive
    out = capsys.readouterr().out
    assert code == 1
    cycles, end = read_log(log)
    assert not end["reached"] and end["stop_reason"] is not None
    assert not end["stop_confirmed"]  # the robot is gone: the stop could not be confirmed
    # Whichever call met the dead emulator first (the link's read, or the crowd's), in libqi's
    # words for a session that died: a failed call, not connected, or closed.
    assert any(w in end["reason"] for w in ("failed", "not connected", "Session closed"))
    assert "run: " in out
    assert 5 <= len(cycles) <= 20  # about a second of cycles at 10 Hz


def test_run_refuses_bad_arguments(capsys: Any, tmp_path: Path) -> None:
    assert main(["run", "--robot", "pepper.local", "--tracks", "sim", "--goal", "1,0"]) == 2
    assert "--robot must be tcp://HOST:PORT or sim, got 'pepper.local'" in capsys.readouterr().err
    assert (
        main(["run", "--robot", "sim", "--tracks", "sim", "--goal", "1,0", "--max-time", "-1"]) == 2
    )
    assert "--max-time must be finite and > 0 s, got -1.0" in capsys.readouterr().err
    assert main(["run", "--robot", "sim", "--tracks", "sim", "--goal", "1,0",
                 "--stale-after", "0"]) == 2  # fmt: skip
    assert "--stale-after must be in (0, 10] s, got 0.0" in capsys.readouterr().err
    assert (
        main(
            [
                "run",
                "--robot",
                "sim",
                "--tracks",
                "sim",
                "--goal",
                "1,0",
                "--log",
                str(tmp_path / "no" / "run.jsonl"),
            ]
        )
        == 2
    )
    assert "no folder" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["run", "--robot", "sim", "--tracks", "sim", "--goal", "1"])
    assert "--goal must be X,Y" in capsys.readouterr().err
    assert main(["pepper-sim", "--listen", "nowhere"]) == 2
    assert "--listen must look like tcp://" in capsys.readouterr().err


# -- the loop's safety without the network (SimulatedLink) ----------------------------------


def test_a_stale_tracker_stops_the_robot_and_says_why() -> None:
    link = SimulatedLink(command_timeout=0.3)
    start = time.monotonic()

    def poll() -> tuple[float, Any, Any]:
        return start, np.array([1]), np.array([[3.0, 2.0]])  # one frame, never a new one

    summary, reason, _ = run_robot(link, LiveTracker(poll), (6.0, 0.0), max_time=5.0)
    assert summary is None and reason.startswith(
        "StaleTrackerError: stale tracker: no frame for 0.5"
    )
    assert time.monotonic() - start < 1.0
    assert link.true_control == (0.0, 0.0)
    with pytest.raises(StaleTrackerError, match="no frame at all"):
        LiveTracker(lambda: None, stale_after=0.0)(0.0)


@pytest.mark.parametrize(
    "garbage",
    [
        [7],
        ("ids", "positions"),
        (np.array([1, 2]), np.array([[0.0, 1.0]])),
        ([1], [[0.0, 1.0, 2.0]]),
    ],
)
def test_a_tracker_returning_garbage_stops_the_robot(garbage: Any, tmp_path: Path) -> None:
    link = SimulatedLink(command_timeout=0.3)
    calls = 0

    def tracker(t: float) -> Any:
        nonlocal calls
        calls += 1
        return ([1], [[3.0, 2.0]]) if calls < 4 else garbage

    summary, reason, log = run_robot(
        link, tracker, (6.0, 0.0), max_time=5.0, log=RunLog(tmp_path / "g.jsonl")
    )
    assert summary is None and reason.startswith("ValueError")
    assert link.true_control == (0.0, 0.0) and log.cycles == 3
    _, end = read_log(tmp_path / "g.jsonl")
    assert end["reason"] == reason and not end["reached"]


def test_a_slow_planner_cycle_beyond_the_watchdog_stops_the_robot() -> None:
    link = SimulatedLink(command_timeout=0.3)
    seen: dict[str, Any] = {}

    class SlowNavigator(Navigator):
        calls = 0

        def step(self, *args: Any, **kwargs: Any) -> Any:
            SlowNavigator.calls += 1
            if SlowNavigator.calls == 5:
                time.sleep(0.5)  # a planner cycle longer than the command timeout
                seen["control_during"] = link.true_control
                seen["stopped_during"] = link.stopped
            return super().step(*args, **kwargs)

    with pytest.raises(RobotLinkError, match=r"watchdog: no command for 0\.3"):
        run_navigation(link, SlowNavigator(), lambda t: ([1], [[3.0, 2.0]]), (6.0, 0.0))
    assert seen == {"control_during": (0.0, 0.0), "stopped_during": True}


def test_a_hung_state_read_does_not_keep_the_simulated_base_moving() -> None:
    link = SimulatedLink(command_timeout=0.3)
    link.start_watchdog()
    link.send_velocity(0.5, 0.0)
    sent = time.monotonic()
    link.hang_reads(1.0)
    stopped_at: list[float] = []

    def watch() -> None:
        while link.true_control != (0.0, 0.0):
            time.sleep(0.002)
        stopped_at.append(time.monotonic())

    import threading

    w = threading.Thread(target=watch)
    w.start()
    link.read_state()  # hangs a second, holding the link's lock
    w.join()
    assert stopped_at[0] - sent <= 0.4  # the base was told to stop at the timeout
    assert link.stopped and "watchdog" in str(link.stop_reason)
    link.close()
