"""The pick-up table in the layout of the supplementary's Table 3, from per-trial records."""

from __future__ import annotations

import math
import statistics
from collections.abc import Sequence
from typing import Any

SYSTEM_LABELS: dict[str, str] = {"policy": "Unified policy (ours)", "ik": "Legs + IK (baseline)"}
"""Row labels of the two systems."""
SYSTEM_ORDER: tuple[str, ...] = ("policy", "ik")
"""Order of the systems inside a row group."""


def summarize(records: Sequence[dict[str, Any]]) -> dict[str, float | int | None]:
    """Rates and mean TTC of a group of trial records.

    Returns:
        ``trials``, ``success_rate``, ``ttc_s`` (mean over the successful trials; None without any),
        ``ik_failure_rate`` (None when no record carries an IK verdict), ``self_collision_rate``, and the medians
        ``base_travel_m`` and ``base_yaw_change_rad`` over the records that carry them (None without any).
    """
    n = len(records)
    if n == 0:
        return {"trials": 0, "success_rate": None, "ttc_s": None, "ik_failure_rate": None,
                "self_collision_rate": None, "base_travel_m": None, "base_yaw_change_rad": None}
    ttcs = [float(r["ttc_s"]) for r in records if r["success"]]
    ik = [bool(r["ik_failure"]) for r in records if r.get("ik_failure") is not None]
    return {
        "trials": n,
        "success_rate": sum(bool(r["success"]) for r in records) / n,
        "ttc_s": sum(ttcs) / len(ttcs) if ttcs else None,
        "ik_failure_rate": sum(ik) / len(ik) if ik else None,
        "self_collision_rate": sum(bool(r["self_collision"]) for r in records) / n,
        "base_travel_m": _median([r.get("base_travel_m") for r in records]),
        "base_yaw_change_rad": _median([r.get("base_yaw_change_rad") for r in records]),
    }


def _median(values: Sequence[Any]) -> float | None:
    """Median of the finite numbers among ``values`` (None when there are none)."""
    kept = [float(v) for v in values if v is not None and math.isfinite(float(v))]
    return statistics.median(kept) if kept else None


def _travel(metres: float | None, radians: float | None) -> str:
    return "-" if metres is None or radians is None else f"{metres:.2f} m, {radians:.2f} rad"


def _rate(value: float | int | None) -> str:
    return "-" if value is None or (isinstance(value, float) and math.isnan(value)) else f"{value:.2f}"


def _seconds(value: float | int | None) -> str:
    return "-" if value is None else f"{value:.1f} s"


def _plural(count: int, noun: str) -> str:
    return f"{count} {noun}" + ("" if count == 1 else "s")


def pickup_table(records: Sequence[dict[str, Any]]) -> str:
    """A Markdown table: one row group per difficulty (in order of appearance), one row per system.

    Each record needs ``system``, ``difficulty``, ``point`` (l, p, y), ``success``, ``ttc_s``, ``self_collision``
    and optionally ``ik_failure``, ``base_travel_m`` and ``base_yaw_change_rad`` (the last column, ours: how far
    the base went from where the trial began, and how far it turned; Table 3 has no such column).
    """
    difficulties: list[str] = []
    for r in records:
        if r["difficulty"] not in difficulties:
            difficulties.append(r["difficulty"])
    systems = [s for s in SYSTEM_ORDER if any(r["system"] == s for r in records)]
    systems += sorted({r["system"] for r in records} - set(systems))
    lines = ["| | Ground points (l, p, y) | Success rate ↑ | TTC ↓ | IK failure rate ↓ | Self-collision rate ↓ "
             "| Base travel, turn (median) |",
             "|---|---|---|---|---|---|---|"]
    for difficulty in difficulties:
        group = [r for r in records if r["difficulty"] == difficulty]
        points: list[tuple[float, float, float]] = []
        for r in group:
            p = tuple(r["point"])
            if p not in points:
                points.append(p)  # type: ignore[arg-type]
        trials = {s: sum(1 for r in group if r["system"] == s) for s in systems}
        per_point = sorted({v // max(len(points), 1) for v in trials.values() if v})
        count = f", {_plural(per_point[0], 'trial')} each" if len(per_point) == 1 else ""
        lines.append(f"| *{difficulty.capitalize()} tasks ({_plural(len(points), 'point')}{count})* | | | | | | |")
        cell = "<br>".join(f"({p[0]:.2f}, {p[1]:.2f}, {p[2]:.2f})" for p in points)
        for k, system in enumerate(systems):
            s = summarize([r for r in group if r["system"] == system])
            if not s["trials"]:
                continue
            lines.append(f"| {SYSTEM_LABELS.get(system, system)} | {cell if k == 0 else ''} | "
                         f"{_rate(s['success_rate'])} | {_seconds(s['ttc_s'])} | {_rate(s['ik_failure_rate'])} | "
                         f"{_rate(s['self_collision_rate'])} | "
                         f"{_travel(s['base_travel_m'], s['base_yaw_change_rad'])} |")
    return "\n".join(lines)


def strength_table(records: Sequence[dict[str, Any]], system: str = "policy", bins: int = 3) -> str:
    """A Markdown table of ``system``'s success by motor strength: one row per driven joint, per difficulty the
    successes over the trials whose draw of that joint's strength fell in each of ``bins`` equal slices of the drawn
    range (from the records' ``motor_strength``, ``{joint: factor}``). A joint whose weak slice fails where its
    strong slice succeeds is the one the policy cannot make up for. Empty when no record carries the draws, or when
    they are all one value (motor strength not randomized)."""
    group = [r for r in records if r["system"] == system and r.get("motor_strength")]
    if not group:
        return ""
    joints = list(group[0]["motor_strength"])
    values = [v for r in group for v in r["motor_strength"].values()]
    lo, hi = min(values), max(values)
    if hi - lo < 1e-6:
        return ""
    width = (hi - lo) / bins
    edges = [lo + k * width for k in range(bins + 1)]
    difficulties = list(dict.fromkeys(r["difficulty"] for r in group))
    slices = [f"[{edges[k]:.2f}, {edges[k + 1]:.2f}{']' if k == bins - 1 else ')'}" for k in range(bins)]
    header = "| joint | " + " | ".join(f"{d}: {s}" for d in difficulties for s in slices) + " |"
    lines = [header, "|---|" + "---|" * (len(difficulties) * bins)]
    for joint in joints:
        cells = []
        for difficulty in difficulties:
            for k in range(bins):
                chosen = [r for r in group if r["difficulty"] == difficulty
                          and min(int((r["motor_strength"][joint] - lo) / width + 1e-9), bins - 1) == k]
                cells.append(f"{sum(bool(r['success']) for r in chosen)}/{len(chosen)}")
        lines.append(f"| {joint} | " + " | ".join(cells) + " |")
    return "\n".join(lines)
