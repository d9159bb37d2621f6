"""`emonav bench front`: the comfort-for-time trade curve of one NavigatorParams knob.

The swept planner (default `proxemic`) runs the same episodes once per value of the knob (a
scalar NavigatorParams field; `caution` by default); the baselines (default gvo, straight, orca)
run once, with the same overrides but not the knob. Each point is the planner's comfort
intrusions (total over the episodes) against its additional time over the first baseline (%, the
episodes both finished), with its time over the omniscient bound. The reference's own point is its
time against the baseline's on the episodes where an intrusion-free path exists and the baseline
finished, at zero comfort intrusions (it has none there). The paper's point: Bera et al. 2019
report +11.89 % additional time for their emotion-aware planner over plain GVO on seq_hotel.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from emonav.bench.nav.protocol import NavResults, PlannerRuns, bound, run_planners
from emonav.datasets import Scene
from emonav.navigation import NavigatorParams
from emonav.replay import Episode, RobotConfig

#: The paper's reported point (Bera et al., IROS 2019, Table IV: seq_hotel).
PAPER_POINT: dict[str, Any] = {
    "label": "Bera et al. 2019, hotel",
    "scene": "hotel",
    "additional_time_pct": 11.89,
}


def point_name(planner: str, knob: str, value: float) -> str:
    """The swept planner's name at one knob value, as the runs and the table name it."""
    return f"{planner} {knob}={value:g}"


def run_front(
    scene: Scene,
    episodes: list[Episode],
    labels: dict[int, str],
    *,
    planner: str,
    knob: str,
    params: list[NavigatorParams],
    values: list[float],
    baselines: list[str],
    base_params: NavigatorParams | None = None,
    robot: RobotConfig | None = None,
    with_bound: bool = True,
    progress: bool = True,
) -> NavResults:
    """The baselines once (with `base_params`), then `planner` once per knob value (`params[k]`
    the NavigatorParams of `values[k]`), on the same episodes; the bound once when asked. One
    NavResults holding every run, the first baseline its baseline."""
    times = bound(scene, episodes, labels, robot=robot) if with_bound else None
    first = run_planners(
        scene, episodes, baselines, labels=labels, robot=robot, navigator=base_params,
        progress=progress,
    )  # fmt: skip
    runs: dict[str, PlannerRuns] = dict(first.runs)
    seconds = dict(first.seconds)
    for value, p in zip(values, params, strict=True):
        r = run_planners(
            scene, episodes, [planner], labels=labels, robot=robot, navigator=p,
            progress=progress,
        )  # fmt: skip
        name = point_name(planner, knob, value)
        runs[name], seconds[name] = r.runs[planner], r.seconds[planner]
    return NavResults(scene.name, len(episodes), labels, baselines[0], runs, seconds, times)


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def _point(results: NavResults, name: str) -> dict[str, Any]:
    agg = results.aggregates()[name]
    row: dict[str, Any] = {
        "planner": name,
        "success_rate": agg.success_rate,
        "comfort_intrusions": agg.comfort_intrusions,
        "collisions": agg.collisions,
        "additional_time_pct": 0.0 if name == results.baseline else None,
        "both_succeeded": None,
        "comfort_intrusions_avoided": 0 if name == results.baseline else None,
        "time_over_bound_pct": None,
        "run_seconds": results.seconds[name],
    }
    if name != results.baseline:
        p = results.paired()[name]
        row["additional_time_pct"] = _finite(p.additional_time_pct)
        row["both_succeeded"] = p.both_succeeded
        row["comfort_intrusions_avoided"] = p.comfort_intrusions_avoided
    against = results.against_bound()
    if against is not None:
        row["time_over_bound_pct"] = _finite(against.planners[name].time_over_bound_pct)
    return row


def _reference(results: NavResults) -> dict[str, Any] | None:
    """The omniscient reference's point: its time against the baseline's where it has a path
    and the baseline finished, with the count of episodes that is."""
    if results.bound_s is None:
        return None
    times = results.bound_s
    base = results.metrics(results.baseline)
    both = [k for k, m in enumerate(base) if np.isfinite(times[k]) and m["success"]]
    tb = float(sum(base[k]["time_s"] for k in both))
    tr = float(sum(times[k] for k in both))
    return {
        "episodes_free": int(np.isfinite(times).sum()),
        "episodes": len(times),
        "both": len(both),
        "additional_time_pct": 100.0 * (tr - tb) / tb if tb > 0 else None,
        "comfort_intrusions": 0,  # where it has a path: none, by construction
    }


def front_report(
    results: NavResults, *, planner: str, knob: str, values: list[float]
) -> dict[str, Any]:
    """The front's JSON document (docs/benchmarks.md, "Front"): a point per knob value (in the
    order given), the baselines, the reference, the paper's point, and per point whether it
    dominates the paper's (no more additional time, and comfort intrusions avoided)."""
    paper = PAPER_POINT["additional_time_pct"]
    points = []
    for value in values:
        row = {"value": value, **_point(results, point_name(planner, knob, value))}
        t = row["additional_time_pct"]
        row["dominates_paper"] = bool(
            t is not None and t <= paper and row["comfort_intrusions_avoided"] > 0
        )
        points.append(row)
    swept = {point_name(planner, knob, v) for v in values}
    return {
        "scene": results.scene,
        "episodes": results.episodes,
        "planner": planner,
        "knob": knob,
        "values": values,
        "baseline": results.baseline,
        "points": points,
        "baselines": {n: _point(results, n) for n in results.runs if n not in swept},
        "bound": _reference(results),
        "paper": PAPER_POINT,
        "dominates_paper": any(p["dominates_paper"] for p in points),
    }


def format_front(report: dict[str, Any]) -> str:
    """The printed table of the front: a row per knob value, then the baselines."""
    base = report["baseline"]
    header = ["point", "success", "comfort", "collisions", f"time vs {base}", "time over bound"]
    rows = [header]

    def pct(x: float | None) -> str:
        return "—" if x is None else f"{x:+.1f}%"

    for p in [*report["points"], *report["baselines"].values()]:
        rows.append(
            [p["planner"], f"{p['success_rate']:.2f}", str(p["comfort_intrusions"]),
             str(p["collisions"]), pct(p["additional_time_pct"]), pct(p["time_over_bound_pct"])]
        )  # fmt: skip
    widths = [max(len(r[i]) for r in rows) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    ref = report["bound"]
    if ref is not None:
        lines.append(
            f"omniscient reference: intrusion-free in {ref['episodes_free']}/{ref['episodes']} "
            f"episodes; {pct(ref['additional_time_pct'])} time vs {base} on the {ref['both']} "
            f"of them {base} finished"
        )
    paper = report["paper"]
    verdict = "some" if report["dominates_paper"] else "no"
    lines.append(
        f"{paper['label']}: {paper['additional_time_pct']:+.2f}% time; {verdict} point of the "
        f"front has at most that and avoids comfort intrusions"
    )
    return "\n".join(lines)
