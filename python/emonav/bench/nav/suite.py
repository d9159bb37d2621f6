"""`emonav bench nav --suite dev` (or `--scene eth,hotel,…`): the same protocol on several scenes,
and the figures over all of them.

Each scene's report is `json_report`'s, unchanged. The suite adds, per scene and over the suite,
each planner's ratios against the baseline (`Ratios`), and two summaries over the scenes:

- the **total** pools every episode of every scene, as if they were one scene: counts are sums,
  ratios are ratios of sums (Σ comfort intrusions ÷ the baseline's Σ), the additional time is
  Σ time ÷ the baseline's Σ time − 1 over the episodes both finished, the time over the bound
  Σ time ÷ Σ bound − 1 over the episodes where an intrusion-free path exists and the planner
  finished; the same functions as a scene's figures (protocol.aggregate, paired, bound_report),
  on the concatenated episodes;
- the **mean over scenes** weighs every scene alike: each figure the mean of the scenes' values,
  over the scenes where it is defined (a ratio to a baseline with no intrusion is not).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from emonav.bench.nav.protocol import EpisodeMetrics, aggregate, bound_report, paired


@dataclass(frozen=True)
class Ratios:
    """One planner against the baseline on the same episodes (None: undefined — for the
    baseline itself, a ratio to zero, or no episode to compare on)."""

    episodes: int
    success_rate: float
    comfort_intrusions: int
    collisions: int  #: while the robot moves
    comfort_ratio: float | None  #: Σ comfort intrusions ÷ the baseline's
    collisions_ratio: float | None  #: Σ moving collisions ÷ the baseline's
    additional_time_pct: float | None  #: over the baseline, the episodes both finished
    time_over_bound_pct: float | None  #: over the omniscient bound (with --bound)

    def to_json(self) -> dict[str, float | int | None]:
        return asdict(self)


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def _ratio(a: int, b: int) -> float | None:
    return a / b if b > 0 else None


def ratios(
    per_episode: dict[str, list[EpisodeMetrics]],
    baseline: str,
    arrival_s: list[float | None] | None = None,
) -> dict[str, Ratios]:
    """Each planner's Ratios from its per-episode metrics (the report's "per_episode") against
    the baseline's on the same episodes; `arrival_s`: the omniscient bound per episode (None: no
    intrusion-free path), for the time over the bound."""
    base = per_episode[baseline]
    against = None
    if arrival_s is not None:
        times = np.array([np.nan if t is None else t for t in arrival_s], dtype=float)
        against = bound_report(times, per_episode).planners
    out: dict[str, Ratios] = {}
    for name, metrics in per_episode.items():
        agg = aggregate(metrics)
        is_base = name == baseline
        extra = None if is_base else paired(base, metrics, baseline=baseline)
        out[name] = Ratios(
            episodes=agg.episodes,
            success_rate=agg.success_rate,
            comfort_intrusions=agg.comfort_intrusions,
            collisions=agg.collisions,
            comfort_ratio=None
            if is_base
            else _ratio(agg.comfort_intrusions, aggregate(base).comfort_intrusions),
            collisions_ratio=None
            if is_base
            else _ratio(agg.collisions, aggregate(base).collisions),
            additional_time_pct=None if extra is None else _finite(extra.additional_time_pct),
            time_over_bound_pct=None
            if against is None
            else _finite(against[name].time_over_bound_pct),
        )
    return out


def _arrivals(report: dict[str, Any]) -> list[float | None] | None:
    return report["bound"]["arrival_s"] if "bound" in report else None


def scene_ratios(report: dict[str, Any], baseline: str) -> dict[str, Ratios]:
    """A scene's Ratios from its JSON report (json_report)."""
    return ratios(report["per_episode"], baseline, _arrivals(report))


def total(reports: dict[str, dict[str, Any]], baseline: str) -> dict[str, Any]:
    """The suite's total: every scene's episodes pooled (see the module's docstring): the
    planners' aggregates, each against the baseline (paired), against the bound (when every
    scene has it) and the Ratios, computed on the concatenated per-episode metrics."""
    names = list(next(iter(reports.values()))["per_episode"])
    pooled = {n: [m for r in reports.values() for m in r["per_episode"][n]] for n in names}
    with_bound = all("bound" in r for r in reports.values())
    arrivals = (
        [t for r in reports.values() for t in r["bound"]["arrival_s"]] if with_bound else None
    )
    base = pooled[baseline]
    out: dict[str, Any] = {
        "scenes": len(reports),
        "episodes": len(base),
        "planners": {n: aggregate(ms).to_json() for n, ms in pooled.items()},
        "paired": {
            n: paired(base, ms, baseline=baseline).to_json()
            for n, ms in pooled.items()
            if n != baseline
        },
        "ratios": {n: r.to_json() for n, r in ratios(pooled, baseline, arrivals).items()},
    }
    if arrivals is not None:
        times = np.array([np.nan if t is None else t for t in arrivals], dtype=float)
        b = bound_report(times, pooled).to_json()
        del b["arrival_s"]  # each scene's report has its own
        out["bound"] = b
    return out


def mean_over_scenes(per_scene: dict[str, dict[str, Ratios]]) -> dict[str, dict[str, Any]]:
    """Each planner's Ratios fields averaged over the scenes, every scene weighing alike (a
    field over the scenes where it is defined; None where it is nowhere), with the number of
    scenes each mean is over."""
    scenes = list(per_scene.values())
    out: dict[str, dict[str, Any]] = {}
    for name in scenes[0]:
        row: dict[str, Any] = {}
        for key, first in scenes[0][name].to_json().items():
            if key == "episodes":
                continue
            values = [v for s in scenes if (v := s[name].to_json()[key]) is not None]
            row[key] = float(np.mean(values)) if values else None
            if first is None or len(values) != len(scenes):
                row[f"{key}_scenes"] = len(values)
        out[name] = row
    return out


def suite_report(reports: dict[str, dict[str, Any]], baseline: str, **about: Any) -> dict[str, Any]:
    """The suite's JSON document: `about` (planners, episodes, seed, …), each scene's report with
    its "ratios", the total and the mean over scenes."""
    per_scene = {name: scene_ratios(r, baseline) for name, r in reports.items()}
    return {
        **about,
        "baseline": baseline,
        "scenes": list(reports),
        "per_scene": {
            name: {**r, "ratios": {n: x.to_json() for n, x in per_scene[name].items()}}
            for name, r in reports.items()
        },
        "total": total(reports, baseline),
        "mean_over_scenes": mean_over_scenes(per_scene),
    }


RATIO_COLUMNS = (
    ("success", "success_rate"),
    ("comfort", "comfort_intrusions"),
    ("collisions", "collisions"),
    ("comfort ÷ base", "comfort_ratio"),
    ("collisions ÷ base", "collisions_ratio"),
    ("time vs base", "additional_time_pct"),
    ("time over bound", "time_over_bound_pct"),
)


def _cell(key: str, value: Any) -> str:
    if value is None:
        return "—"
    if key.endswith("_pct"):
        return f"{value:+.1f}%"
    if isinstance(value, int):  # a count; its mean over scenes is a float
        return str(value)
    return f"{value:.2f}"


def format_suite(report: dict[str, Any]) -> str:
    """The suite's summary table (suite_report's document): per scene and planner its success,
    comfort intrusions, moving collisions and ratios against the baseline; then the total (all
    episodes pooled) and the mean over scenes."""
    base = report["baseline"]
    header = ["scene", "planner", *(c.replace("base", base) for c, _ in RATIO_COLUMNS)]
    rows = [header]
    blocks: list[tuple[str, dict[str, dict[str, Any]]]] = [
        (name, r["ratios"]) for name, r in report["per_scene"].items()
    ]
    blocks += [("total", report["total"]["ratios"]), ("mean/scene", report["mean_over_scenes"])]
    for label, by_planner in blocks:
        for k, (planner, row) in enumerate(by_planner.items()):
            rows.append(
                [
                    label if k == 0 else "",
                    planner,
                    *(_cell(key, row[key]) for _, key in RATIO_COLUMNS),
                ]
            )
    widths = [max(len(r[i]) for r in rows) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    episodes = report["total"]["episodes"]
    lines.insert(
        0,
        f"suite: {len(report['scenes'])} scenes, {episodes} episodes in all; ratios against "
        f"{base} on the same episodes (total: all episodes pooled, ratios of sums; mean/scene: "
        "each scene alike)",
    )
    return "\n".join(lines)
