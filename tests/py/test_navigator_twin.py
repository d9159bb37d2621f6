"""A rejected emonav.Navigator.step changes nothing: two navigators given the same good calls, one
of them also every kind of bad call (bad faces, a bad forecast, a bad frame, a bad robot state, a
time not after the last) before each good one — at estimation times too — answer every good call
bit for bit alike (the C++ twin: tests/cpp/test_navigator_twin.cpp)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

import emonav
from emonav.navigation import NavigatorParams, NavigatorStep

DT = 0.1  # four control cycles per estimation period (0.4 s)
IDS = np.array([11, 12, 13])


def _frame(t: float) -> np.ndarray:
    """Someone walking towards the robot's way, someone crossing it, someone standing."""
    return np.array([[6.0 - 0.9 * t, 0.4 + 0.05 * t], [3.0 + 0.1 * t, -3.0 + 1.1 * t], [5.0, 1.5]])


def _forecast(nav: emonav.Navigator, positions: np.ndarray) -> np.ndarray:
    k = np.arange(1, nav.forecast_steps + 1) * nav.params.gvo.dt
    return positions[:, None, :] + np.array([-0.5, 0.3]) * k[None, :, None]


def _state(out: NavigatorStep) -> dict[str, Any]:
    """Every output of a step, as arrays and numbers."""
    p = out.pedestrians
    plan = out.plan
    return {
        "control": np.array(out.control),
        "velocity": out.velocity,
        "preferred": out.preferred_velocity,
        "flags": np.array([out.feasible, out.braking, out.at_goal, out.goal_blocked]),
        "forecast": out.forecast,
        "path": out.path,
        "plan": np.array([plan.cost, plan.samples, plan.feasible_samples]),
        "trajectory": plan.trajectory,
        **{
            f"ped_{name}": np.asarray(getattr(p, name))
            for name in (
                "id",
                "emotion",
                "label",
                "converged",
                "face",
                "alpha",
                "tau",
                "radius",
                "speed",
                "hard",
                "soft",
                "velocity",
            )
        },
    }


def _assert_same(a: NavigatorStep, b: NavigatorStep, t: float) -> None:
    sa, sb = _state(a), _state(b)
    for key in sa:
        x, y = np.asarray(sa[key]), np.asarray(sb[key])
        assert x.shape == y.shape, f"t = {t}: {key} shape {x.shape} vs {y.shape}"
        if x.dtype.kind == "f":  # bit for bit
            assert x.tobytes() == y.tobytes(), f"t = {t}: {key} differs: {x} vs {y}"
        else:
            assert np.array_equal(x, y), f"t = {t}: {key} differs: {x} vs {y}"


def _bad_calls(
    nav: emonav.Navigator, t: float, last: float, robot: Any
) -> list[Callable[[], object]]:
    off = _frame(t) + np.array([0.7, -0.4])  # other positions than the good call's
    good_forecast = _forecast(nav, off)
    nan_forecast = good_forecast.copy()
    nan_forecast[1, 5, 0] = np.nan
    dup_ids = np.array([11, 12, 12])
    nan_frame = off.copy()
    nan_frame[2, 1] = np.nan
    huge = off.copy()
    huge[0, 0] = np.inf
    return [
        lambda: nav.step(t, IDS, off, robot, faces={99: [0.1, 0.1, 0.8]}),
        lambda: nav.step(t, IDS, off, robot, faces={12: [0.1, 0.1, 0.8], 11: [0.0, 1.5, 0.0]}),
        lambda: nav.step(t, IDS, off, robot, faces={13: [np.nan, 0.2, 0.2]}),
        lambda: nav.step(t, IDS, off, robot, faces={11: [0.5, 0.5]}),
        lambda: nav.step(t, dup_ids, off, robot),
        lambda: nav.step(t, IDS, nan_frame, robot, faces={11: [1.0, 0.0, 0.0]}),
        lambda: nav.step(t, IDS, huge, robot),
        lambda: nav.step(t, IDS, off[:2], robot),
        lambda: nav.step(last, IDS, off, robot),
        lambda: nav.step(np.nan, IDS, off, robot),
        lambda: nav.step(t, IDS, off, robot, forecast=good_forecast[:, :-1]),
        lambda: nav.step(t, IDS, off, robot, forecast=good_forecast[:2]),
        lambda: nav.step(t, IDS, off, robot, forecast=nan_forecast),
    ]


@pytest.mark.parametrize("look_ahead", [False, True], ids=["default", "look_ahead"])
def test_rejected_calls_leave_every_later_step_bit_identical(look_ahead: bool) -> None:
    params = NavigatorParams(look_ahead=look_ahead, constant_velocity_hypothesis=look_ahead)
    clean = emonav.Navigator("holonomic", params=params)
    hit = emonav.Navigator("holonomic", params=params)
    for nav in (clean, hit):
        nav.set_goal([8.0, 0.3])
    robot = emonav.robot_state([0.0, 0.0])
    model = clean.robot
    refused = 0
    for k in range(24):
        t = DT * k
        if k > 0:
            for call in _bad_calls(hit, t, DT * (k - 1), robot):
                with pytest.raises(ValueError):
                    call()
                refused += 1
        faces = {12: [0.8, 0.1, 0.1]} if k % 5 == 2 else None
        forecast = _forecast(clean, _frame(t)) if k % 3 == 1 else None
        a = clean.step(t, IDS, _frame(t), robot, faces=faces, forecast=forecast)
        b = hit.step(t, IDS, _frame(t), robot, faces=faces, forecast=forecast)
        _assert_same(a, b, t)
        robot = model.step(robot, a.control, DT)
    assert refused == 23 * 13
    assert np.hypot(*robot.position) > 0.5, "the robot went somewhere"
