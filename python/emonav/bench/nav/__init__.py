"""`emonav bench nav`: planners on the same episodes of a real scene, measured the same way.

Every planner runs the same episodes (generated from the seed, or loaded with --episodes-file);
intrusions are judged with each pedestrian's evaluation label — estimated once per scene from the
whole recorded track (EnKF-EM + TEM) and shared by every planner. Counts in the JSON are totals
over the episodes; times and paths are means over the successful episodes.

`protocol` runs the planners and computes the figures (typed: Aggregate, Paired, BoundReport),
`report` turns them into the JSON report and the printed table, `figures` draws them, `speed`
times the simulator; `suite` sums several scenes' reports up (`bench nav --suite dev`), `front`
sweeps a knob (`bench front`); the command lines are in emonav.bench.nav_cli and front_cli.
"""

from __future__ import annotations

from typing import Any

from emonav.bench.nav.figures import SUMMARY_KEYS, write_front_plot, write_plots
from emonav.bench.nav.protocol import (
    AgainstBound,
    Aggregate,
    BoundReport,
    EpisodeMetrics,
    NavResults,
    Paired,
    PlannerRuns,
    aggregate,
    bound,
    bound_report,
    evaluation_labels,
    paired,
    run_planners,
)
from emonav.bench.nav.report import format_table, json_report, json_safe
from emonav.bench.nav.speed import replay_steps_per_s
from emonav.datasets import Scene
from emonav.navigation import NavigatorParams
from emonav.replay import Episode, RobotConfig

__all__ = [
    "SUMMARY_KEYS",
    "AgainstBound",
    "Aggregate",
    "BoundReport",
    "EpisodeMetrics",
    "NavResults",
    "Paired",
    "PlannerRuns",
    "aggregate",
    "bound",
    "bound_report",
    "evaluation_labels",
    "format_table",
    "json_report",
    "json_safe",
    "paired",
    "replay_steps_per_s",
    "run",
    "run_planners",
    "write_front_plot",
    "write_plots",
]


def run(
    scene: Scene,
    episodes: list[Episode],
    planners: list[str],
    *,
    baseline: str | None = None,
    robot: RobotConfig | None = None,
    labels: dict[int, str] | None = None,
    progress: bool = True,
    navigator: NavigatorParams | None = None,
    with_bound: bool = False,
    perceived: Scene | None = None,
) -> tuple[dict[str, Any], dict[str, PlannerRuns]]:
    """Runs the planners (protocol.run_planners, which says what each argument does); returns
    (the JSON report, per-planner per-episode results)."""
    results = run_planners(
        scene, episodes, planners, baseline=baseline, robot=robot, labels=labels,
        progress=progress, navigator=navigator, with_bound=with_bound, perceived=perceived,
    )  # fmt: skip
    return json_report(results), results.runs
