"""`emonav bench soak`: a long run of the Navigator with people coming and going, watching the
process's resident memory (RSS) and the step time, so that state kept per person ever seen shows
as growth.

The crowd is synthetic and seeded: `people` walkers at a time cross a square of `side` metres on
straight lines at 0.8–1.6 m/s, each replaced by a newcomer with a fresh id when they leave, so
that over 100,000 steps of 0.1 s thousands of ids pass. The holonomic robot shuttles between two
corners of the square. Every `block` steps the report takes the RSS and the mean step time. The
verdict compares the RSS at the end with the RSS after the first tenth of the run (the
allocator's and the caches' warm-up): flat when within ±`tolerance` and growing by at most
BYTES_PER_PERSON per newcomer over the rest of the run (the ratio alone would let 190 bytes per
person through: 2 MB of 100).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from emonav.navigation import Navigator, robot_state

#: What "flat" allows per newcomer [bytes]: state kept for everyone ever seen (the estimator's
#: finished tracks were about 190 bytes each) shows far above it, one 4 KiB page of noise in
#: 10,000 newcomers far below.
BYTES_PER_PERSON = 20.0


def rss_bytes() -> int:
    """The process's resident set size now [bytes] (Linux: /proc/self/statm)."""
    with open("/proc/self/statm", encoding="ascii") as f:
        pages = int(f.read().split()[1])
    return pages * os.sysconf("SC_PAGE_SIZE")


@dataclass
class _Walker:
    id: int
    position: np.ndarray
    velocity: np.ndarray


class _Crowd:
    """Walkers crossing a square on straight lines; one who leaves is replaced by a newcomer."""

    def __init__(self, people: int, side: float, rng: np.random.Generator) -> None:
        self.side, self.rng, self.next_id = side, rng, 0
        self.walkers = [self._newcomer(anywhere=True) for _ in range(people)]

    def _newcomer(self, *, anywhere: bool = False) -> _Walker:
        h = self.side / 2
        if anywhere:
            start = self.rng.uniform(-h, h, 2)
        else:  # on the border, heading inwards
            a = self.rng.uniform(0, 2 * np.pi)
            start = h * np.array([np.cos(a), np.sin(a)]) / max(abs(np.cos(a)), abs(np.sin(a)))
        aim = self.rng.uniform(-h / 2, h / 2, 2)
        heading = (aim - start) / max(float(np.linalg.norm(aim - start)), 1e-9)
        speed = self.rng.uniform(0.8, 1.6)
        self.next_id += 1
        return _Walker(self.next_id, start, heading * speed)

    def step(self, dt: float) -> None:
        h = self.side / 2 + 0.5
        for i, w in enumerate(self.walkers):
            w.position = w.position + w.velocity * dt
            if np.abs(w.position).max() > h:
                self.walkers[i] = self._newcomer()

    def frame(self) -> tuple[np.ndarray, np.ndarray]:
        ids = np.array([w.id for w in self.walkers], dtype=np.int64)
        return ids, np.array([w.position for w in self.walkers])


def run(
    steps: int = 100_000,
    *,
    people: int = 20,
    side: float = 16.0,
    dt: float = 0.1,
    block: int = 5000,
    seed: int = 0,
    tolerance: float = 0.05,
    progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """The soak run; returns the report (see the module's docstring)."""
    if steps < 10 * block:
        raise ValueError(f"steps must be at least 10 blocks ({10 * block}), got {steps}")
    rng = np.random.default_rng(seed)
    crowd = _Crowd(people, side, rng)
    nav = Navigator("holonomic")
    robot = nav.robot
    corners = [np.array([-side / 3, -side / 3]), np.array([side / 3, side / 3])]
    target = 1
    nav.set_goal(corners[target])
    state = robot_state(tuple(corners[0]))
    blocks: list[dict[str, float]] = []
    block_time, goals = 0.0, 0
    for k in range(steps):
        ids, xy = crowd.frame()
        t0 = time.perf_counter()
        out = nav.step(k * dt, ids, xy, state)
        block_time += time.perf_counter() - t0
        state = robot.step(state, out.control, dt)
        if out.at_goal:
            target, goals = 1 - target, goals + 1
            nav.set_goal(corners[target])
        crowd.step(dt)
        if (k + 1) % block == 0:
            blocks.append(
                {
                    "step": k + 1,
                    "rss_mib": rss_bytes() / 2**20,
                    "step_ms": 1e3 * block_time / block,
                    "people_seen": crowd.next_id,
                }
            )
            block_time = 0.0
            if progress:
                b = blocks[-1]
                progress(
                    f"soak: step {b['step']:>7}  RSS {b['rss_mib']:.1f} MiB  "
                    f"{b['step_ms']:.3f} ms/step  {b['people_seen']} people seen"
                )
    warm = blocks[len(blocks) // 10 - 1]  # after the first tenth
    growth = blocks[-1]["rss_mib"] / warm["rss_mib"] - 1.0
    newcomers = blocks[-1]["people_seen"] - warm["people_seen"]
    per_person = (blocks[-1]["rss_mib"] - warm["rss_mib"]) * 2**20 / max(newcomers, 1)
    steady = [b["step_ms"] for b in blocks[len(blocks) // 10 :]]
    return {
        "steps": steps,
        "people_at_once": people,
        "people_seen": crowd.next_id,
        "goals_reached": goals,
        "blocks": blocks,
        "rss_warm_mib": warm["rss_mib"],
        "rss_end_mib": blocks[-1]["rss_mib"],
        "rss_growth": growth,
        "bytes_per_person_seen": per_person,
        "step_ms_first": steady[0],
        "step_ms_last": steady[-1],
        "flat": abs(growth) <= tolerance and per_person <= BYTES_PER_PERSON,
        "tolerance": tolerance,
    }


def format_report(report: dict[str, Any]) -> str:
    """The verdict in a few lines."""
    verdict = "flat" if report["flat"] else "NOT flat"
    return (
        f"soak: {report['steps']} steps, {report['people_at_once']} people at once, "
        f"{report['people_seen']} seen, {report['goals_reached']} goals reached\n"
        f"RSS {report['rss_warm_mib']:.1f} MiB after the first tenth -> "
        f"{report['rss_end_mib']:.1f} MiB at the end ({100 * report['rss_growth']:+.2f} %: "
        f"{verdict} within ±{100 * report['tolerance']:.0f} %, "
        f"{report['bytes_per_person_seen']:.1f} bytes per newcomer)\n"
        f"step time {report['step_ms_first']:.3f} ms -> {report['step_ms_last']:.3f} ms"
    )
