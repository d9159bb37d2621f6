"""Planning speed figures for `emonav bench perf`: one GVO plan among 20 and 50 pedestrians
(holonomic robot, default sampling, the hotel scene's static obstacles when the data is there),
one Navigator step among 20 and 50 pedestrians (estimation, TEM, prediction, planning; no faces),
without and with the look-ahead; one space-time search among 50 pedestrians over 8 s
(global_plan_ms_50peds);
and gvo_extrapolation_ratio_50peds, the plan time with the look beyond the horizon
(GvoParams.extrapolation, 2 s) ÷ without it, the two timed alternately in the same run. Timed
inside C++ (`_time_gvo_plans`, `_time_navigator_steps`) so Python's call overhead does not
count."""

from __future__ import annotations

from typing import Any

import numpy as np

from emonav import _core
from emonav.navigation import GvoParams


def hotel_obstacles() -> tuple[Any, str]:
    """The hotel scene's static obstacles as the C++ map, or (None, reason) without the data."""
    try:
        from emonav.datasets import load_scene

        scene = load_scene("hotel")
    except (OSError, ValueError) as exc:
        return None, f"no hotel obstacles ({exc}); timed without static obstacles"
    if scene.obstacles.is_empty:
        return None, "the hotel scene has no obstacles; timed without"
    return scene.obstacle_map()._impl, "hotel obstacles"


def planning_figures(repeats: int = 5) -> tuple[dict[str, float], str]:
    """(figures in µs, a note on the obstacles used)."""
    walls, note = hotel_obstacles()
    figures = {
        "gvo_plan_us_20peds": _core._time_gvo_plans(20, walls, repeats) * 1e6,
        "gvo_plan_us_50peds": _core._time_gvo_plans(50, walls, repeats) * 1e6,
        "navigator_step_us_20peds": _core._time_navigator_steps(20, walls, 40 * repeats) * 1e6,
        "navigator_step_us_50peds": _core._time_navigator_steps(50, walls, 40 * repeats) * 1e6,
        # The look-ahead: one space-time search among 50 over 8 s, and Navigator steps with it
        # (a search every 0.5 s, every fifth step).
        "global_plan_ms_50peds": _core._time_spacetime_plans(50, walls, repeats) * 1e3,
        "navigator_step_us_20peds_look_ahead": _core._time_navigator_steps(
            20, walls, 40 * repeats, look_ahead=True
        )
        * 1e6,
        "navigator_step_us_50peds_look_ahead": _core._time_navigator_steps(
            50, walls, 40 * repeats, look_ahead=True
        )
        * 1e6,
    }
    # What the look beyond the horizon costs: plans with and without it, interleaved in this run.
    without = GvoParams(extrapolation=0.0)
    on, off = [], []
    for _ in range(repeats):
        on.append(_core._time_gvo_plans(50, walls, 1))
        off.append(_core._time_gvo_plans(50, walls, 1, without))
    figures["gvo_extrapolation_ratio_50peds"] = float(np.median(on) / np.median(off))
    return figures, note
