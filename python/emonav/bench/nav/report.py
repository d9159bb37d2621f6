"""`emonav bench nav`'s report: the JSON document (docs/benchmarks.md, "JSON") and the printed
table, from what the protocol measured."""

from __future__ import annotations

import math
from typing import Any

from emonav.bench.nav.protocol import NavResults
from emonav.tem import EMOTIONS


def json_report(results: NavResults) -> dict[str, Any]:
    """The report: the scene, the label counts, per planner its aggregate (and wall-clock time),
    each planner against the baseline, every episode's metrics, and with the bound, each planner
    against it."""
    labels = results.labels
    report: dict[str, Any] = {
        "scene": results.scene,
        "episodes": results.episodes,
        "labels": {e: sum(1 for v in labels.values() if v == e) for e in EMOTIONS},
        "planners": {
            name: {**agg.to_json(), "run_seconds": results.seconds[name]}
            for name, agg in results.aggregates().items()
        },
        "paired": {name: p.to_json() for name, p in results.paired().items()},
        "per_episode": {name: results.metrics(name) for name in results.runs},
    }
    against = results.against_bound()
    if against is not None:
        report["bound"] = against.to_json()
    return report


def json_safe(obj: Any) -> Any:
    """`obj` with every NaN or infinite float made None (JSON's null: a figure that is undefined,
    e.g. a mean time where no episode succeeded), so that io.write_json takes it."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [json_safe(v) for v in obj]
    return obj


TABLE_KEYS = (
    "success_rate",
    "collisions",
    "collisions_standing",
    "comfort_intrusions",
    "reachability_intrusions",
    "mean_time_s",
    "mean_path_m",
    "min_distance_m",
)


def format_table(report: dict[str, Any]) -> str:
    """The printed table of a JSON report (json_report): a row per planner, where its comfort
    intrusions and moving collisions came from, each planner against the baseline and, with the
    bound, against it."""

    def cell(v: Any) -> str:
        return f"{v:.3g}" if isinstance(v, float) else str(v)

    rows = [["planner", *TABLE_KEYS]]
    for name, agg in report["planners"].items():
        rows.append([name, *(cell(agg[k]) for k in TABLE_KEYS)])
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    for name, agg in report["planners"].items():
        comfort, collisions = agg["comfort_intrusions"], agg["collisions"]
        c_new, c_brake = agg["comfort_appeared"], agg["comfort_braking"]
        m_new, m_brake = agg["collisions_moving_appeared"], agg["collisions_moving_braking"]
        lines.append(
            f"{name}: comfort intrusions {comfort} = {c_new} by people seen < 1 s + {c_brake} "
            f"within 1 s of braking (no feasible control) + {comfort - c_new - c_brake} planned; "
            f"moving collisions {collisions} = {m_new} + {m_brake} + "
            f"{collisions - m_new - m_brake}"
        )
    for name, p in report["paired"].items():
        lines.append(
            f"{name} vs {p['baseline']}: additional time {p['additional_time_pct']:+.1f}% "
            f"({p['both_succeeded']} episodes both finished), intrusions avoided "
            f"{p['intrusions_avoided']} (comfort {p['comfort_intrusions_avoided']})"
        )
    if "bound" in report:
        lines += _bound_lines(report["bound"])
    return "\n".join(lines)


def _bound_lines(b: dict[str, Any]) -> list[str]:
    lines = [
        f"bound (knows the future, top speed, no acceleration limit): no comfort intrusion "
        f"needed in {b['episodes_free']}/{b['episodes']} episodes"
    ]
    for name, p in b["planners"].items():
        lines.append(
            f"  {name}: {p['time_over_bound_pct']:+.1f}% time over the bound "
            f"({p['both']} episodes), comfort intrusions {p['comfort_where_avoidable']} "
            f"where avoidable ({p['comfort_where_avoidable_appeared']} by people seen < 1 s) "
            f"+ {p['comfort_where_unavoidable']} where not"
        )
    return lines
