"""`emonav demo`: the main job. For now: ORCA crowds (a circle swap and a corridor of two
opposing streams) simulated and written to an output folder as a metrics table, plots and a GIF.
Later releases turn this into the robot crossing a real scene."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from emonav import io, plots
from emonav._validate import FloatArray
from emonav.scenarios import Scenario, circle_swap, corridor

TIME_STEP = 0.1  # s
MAX_STEPS = 1200  # 120 s
ARRIVAL_RADIUS = 0.1  # m


@dataclass(frozen=True)
class CrowdRun:
    """A simulated scenario and what it measured."""

    scenario: Scenario
    trajectory: FloatArray  #: (T + 1, N, 2) positions [m]
    radius: FloatArray  #: (N,) radii [m]
    arrived: int  #: people within ARRIVAL_RADIUS of their goal at the end
    duration_s: float  #: time until everyone arrived (or the step limit)
    min_gap_m: float  #: smallest surface-to-surface distance between two people
    min_wall_clearance_m: (
        float  #: smallest distance from a person's edge to an obstacle (NaN: none)
    )
    mean_speed_ms: float  #: average walking speed over the run

    def row(self) -> dict[str, float | int | str]:
        n = self.trajectory.shape[1]
        return {
            "scenario": self.scenario.name,
            "people": n,
            "arrived": self.arrived,
            "duration_s": round(self.duration_s, 2),
            "min_gap_m": round(self.min_gap_m, 4),
            "min_wall_clearance_m": (
                round(self.min_wall_clearance_m, 4)
                if np.isfinite(self.min_wall_clearance_m)
                else "-"
            ),
            "mean_speed_ms": round(self.mean_speed_ms, 3),
        }


def run(scenario: Scenario) -> CrowdRun:
    """Simulates `scenario` until everyone arrives or MAX_STEPS pass."""
    crowd = scenario.crowd(TIME_STEP)
    traj = crowd.simulate(MAX_STEPS, scenario.goals, scenario.speeds, arrival_radius=ARRIVAL_RADIUS)
    radius = crowd.radius
    # Smallest gap between any two people over the whole run, frame by frame.
    gaps = []
    for frame in traj:
        d = np.linalg.norm(frame[:, None, :] - frame[None, :, :], axis=2)
        d -= radius[:, None] + radius[None, :]
        np.fill_diagonal(d, np.inf)
        gaps.append(d.min())
    wall = float("nan")  # no obstacles
    if scenario.obstacles is not None:
        flat = traj.reshape(-1, 2)
        clearance = scenario.obstacles.distance(flat).reshape(traj.shape[:2]) - radius[None, :]
        wall = float(clearance.min())
    arrived = int((np.linalg.norm(traj[-1] - scenario.goals, axis=1) < ARRIVAL_RADIUS).sum())
    step_len = np.linalg.norm(np.diff(traj, axis=0), axis=2)
    return CrowdRun(
        scenario=scenario,
        trajectory=traj,
        radius=radius,
        arrived=arrived,
        duration_s=(len(traj) - 1) * TIME_STEP,
        min_gap_m=float(min(gaps)),
        min_wall_clearance_m=wall,
        mean_speed_ms=float(step_len.sum() / (traj.shape[1] * (len(traj) - 1) * TIME_STEP)),
    )


def format_table(rows: list[dict[str, float | int | str]]) -> str:
    """A plain-text table of dict rows with the same keys."""
    keys = list(rows[0])
    cells = [[str(r[k]) for k in keys] for r in rows]
    widths = [max(len(k), *(len(c[i]) for c in cells)) for i, k in enumerate(keys)]
    lines = ["  ".join(k.ljust(w) for k, w in zip(keys, widths, strict=True))]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)) for row in cells]
    return "\n".join(lines)


def main(out: Path, *, seed: int = 0, gif: bool = True) -> list[Path]:
    """Runs the demo into `out`; returns the files written."""
    runs = [run(circle_swap(seed=seed)), run(corridor(seed=seed))]
    written: list[Path] = []
    rows = [r.row() for r in runs]
    table = format_table(rows)
    print(table)
    written.append(io.write_text(out / "orca_metrics.txt", table + "\n"))
    written.append(io.write_json(out / "orca_metrics.json", rows))
    for r in runs:
        fig, ax = plt.subplots(figsize=(7, 6) if r.scenario.name == "circle" else (10, 4))
        plots.plot_trajectories(
            ax,
            r.trajectory,
            r.radius,
            r.scenario.group,
            r.scenario.obstacles,
            title=f"ORCA {r.scenario.name}: {r.arrived}/{r.trajectory.shape[1]} arrived in "
            f"{r.duration_s:.1f} s, min gap {r.min_gap_m:.3f} m",
        )
        written.append(plots.save_figure(fig, out / f"orca_{r.scenario.name}.png"))
    if gif:
        panels = [
            (
                f"ORCA {r.scenario.name}",
                r.trajectory,
                r.radius,
                r.scenario.group,
                r.scenario.obstacles,
            )
            for r in runs
        ]
        written.append(plots.animate_crowds(out / "orca_crowds.gif", panels, TIME_STEP))
    return written
