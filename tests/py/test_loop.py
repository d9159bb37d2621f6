"""The control loop (emonav.robot_link.run_navigation) on a simulated link and clock: reaching
the goal outside the comfort distance, stopping on every way out, dropping bad tracker rows,
checking its arguments and its LoopOptions."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from emonav.navigation import COMFORT_DISTANCE, Navigator
from emonav.robot_link import (
    LoopOptions,
    NavigationSummary,
    RobotLinkError,
    SimulatedClock,
    SimulatedLink,
    run_navigation,
)


def standing_pedestrian(t: float) -> tuple[list[int], list[list[float]]]:
    return [7], [[3.0, 0.3]]


def simulated(clock: SimulatedClock, **changes: Any) -> LoopOptions:
    """The loop on the simulated clock (its time and its sleep), with `changes`."""
    return LoopOptions(clock=clock, sleep=clock.sleep, **changes)


def test_run_navigation_reaches_the_goal_keeping_the_comfort_distance() -> None:
    clock = SimulatedClock()
    nav = Navigator("holonomic")
    kept: list[float] = []
    distances: list[float] = []

    def record(t: float, state: Any, step: Any) -> None:
        kept.append(float(step.pedestrians.hard[0]))
        distances.append(nav.robot.distance_to_body(state, (3.0, 0.3)))

    with SimulatedLink(start=(0.0, 0.0), clock=clock) as link:
        summary = run_navigation(
            link,
            nav,
            standing_pedestrian,
            (6.0, 0.0),
            LoopOptions(clock=clock, sleep=clock.sleep, max_time=60.0, on_step=record),
        )
        assert isinstance(summary, NavigationSummary)
        assert summary.reached and summary.reason == "goal" and summary.dropped == 0
        assert summary.final_state is not None
        assert math.dist(summary.final_state.position, (6.0, 0.0)) <= 0.3
        assert 0 < summary.time < 60.0 and summary.steps == len(kept)
        # The robot went round the pedestrian, never inside the comfort disc it kept.
        assert summary.min_pedestrian_distance == pytest.approx(min(distances))
        assert min(kept) >= COMFORT_DISTANCE["happy"]
        assert all(d >= k - 1e-6 for d, k in zip(distances, kept, strict=True))
        assert link.last_command == (0.0, 0.0, 0.0) and not link.stopped
        clock.sleep(2.0)
        assert link.true_state.velocity == pytest.approx((0.0, 0.0), abs=1e-12)
    assert not link.watchdog_running


def test_run_navigation_stops_and_reraises_when_the_tracker_fails() -> None:
    clock = SimulatedClock()
    calls = 0

    def tracker(t: float) -> tuple[list[int], list[list[float]]]:
        nonlocal calls
        calls += 1
        if calls == 5:
            raise OSError("camera unplugged")
        return standing_pedestrian(t)

    link = SimulatedLink(clock=clock)
    with pytest.raises(OSError, match="camera unplugged"):
        run_navigation(link, Navigator(), tracker, (6.0, 0.0), simulated(clock))
    assert link.last_command == (0.0, 0.0, 0.0) and not link.watchdog_running
    clock.sleep(2.0)
    assert link.true_state.velocity == pytest.approx((0.0, 0.0), abs=1e-12)


def test_run_navigation_stops_on_keyboard_interrupt_and_on_timeout() -> None:
    clock = SimulatedClock()

    def interrupted(t: float) -> tuple[list[int], list[list[float]]]:
        if t >= 0.95:  # the 11th cycle (t sums ten 0.1 s periods)
            raise KeyboardInterrupt
        return standing_pedestrian(t)

    link = SimulatedLink(clock=clock)
    s = run_navigation(link, Navigator(), interrupted, (6.0, 0.0), simulated(clock))
    assert s.reason == "interrupted" and not s.reached and s.steps == 10
    assert link.last_command == (0.0, 0.0, 0.0)

    link2 = SimulatedLink(clock=clock)
    s2 = run_navigation(
        link2,
        Navigator(),
        standing_pedestrian,
        (6.0, 0.0),
        simulated(clock, max_time=1),
    )
    assert s2.reason == "timeout" and not s2.reached and s2.time >= 1.0
    assert s2.blocked_steps == 0
    assert link2.last_command == (0.0, 0.0, 0.0)

    # Someone stands 0.3 m from the goal the whole time: the robot waits outside their comfort
    # disc and the run ends "blocked", stopped.
    def at_the_goal(t: float) -> tuple[list[int], list[list[float]]]:
        return [3], [[6.3, 0.0]]

    link3 = SimulatedLink(clock=clock)
    nav = Navigator()
    s3 = run_navigation(link3, nav, at_the_goal, (6.0, 0.0), simulated(clock, max_time=20))
    assert s3.reason == "blocked" and not s3.reached and s3.blocked_steps == s3.steps
    assert s3.final_state is not None and s3.min_pedestrian_distance >= COMFORT_DISTANCE["sad"]
    assert link3.last_command == (0.0, 0.0, 0.0)


def test_run_navigation_raises_when_the_link_drops() -> None:
    clock = SimulatedClock()
    link = SimulatedLink(clock=clock)

    def tracker(t: float) -> tuple[list[int], list[list[float]]]:
        if t >= 0.5:
            link.disconnect()
        return standing_pedestrian(t)

    with pytest.raises(RobotLinkError, match=r"reading the state failed.*disconnected"):
        run_navigation(link, Navigator(), tracker, (6.0, 0.0), simulated(clock))
    assert link.stopped and not link.stop_confirmed  # the stop could not be sent either
    with pytest.raises(RobotLinkError, match="call reset"):
        run_navigation(link, Navigator(), tracker, (6.0, 0.0), simulated(clock))


def test_run_navigation_drops_a_pedestrian_with_a_non_finite_position() -> None:
    clock = SimulatedClock()

    def tracker(t: float) -> tuple[Any, Any, Any]:
        return np.array([7, 8]), np.array([[3.0, 1.5], [np.nan, 0.0]]), {8: (0.0, 0.9, 0.1)}

    with SimulatedLink(clock=clock) as link:
        s = run_navigation(link, Navigator(), tracker, (6.0, 0.0), simulated(clock))
    assert s.reached and s.dropped == s.steps > 0


def test_run_navigation_checks_its_arguments() -> None:
    clock = SimulatedClock()
    link = SimulatedLink(clock=clock, command_timeout=0.3)
    with pytest.raises(ValueError, match=r"period \(0.3 s\) must be shorter.*command_timeout"):
        run_navigation(link, Navigator(), standing_pedestrian, (6.0, 0.0), LoopOptions(period=0.3))
    with pytest.raises(ValueError, match=r"max_time must be finite and > 0, got -1\.0"):
        run_navigation(link, Navigator(), standing_pedestrian, (6.0, 0.0), LoopOptions(max_time=-1))
    with pytest.raises(ValueError, match=r"options must be a LoopOptions, got \{'period': 0\.1\}"):
        run_navigation(link, Navigator(), standing_pedestrian, (6.0, 0.0), {"period": 0.1})  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="must be holonomic, got 'unicycle'"):
        run_navigation(link, Navigator("unicycle"), standing_pedestrian, (6.0, 0.0))
    with pytest.raises(ValueError, match="tracker must return"):
        run_navigation(link, Navigator(), lambda t: [7], (6.0, 0.0), simulated(clock))
    assert link.last_command == (0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="goal is not finite"):
        run_navigation(link, Navigator(), standing_pedestrian, (math.nan, 0.0))
