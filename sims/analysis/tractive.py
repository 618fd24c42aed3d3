"""The tractive performance of a drawbar sweep: pull and tractive efficiency over slip.

A drawbar sweep varies the pull (``--vary drawbar_pull_n=...``) and perhaps the tractor or a
tyre pressure; each point's measures (:data:`sims.analysis.metrics.TRACTION_MEASURES`) give
one point of the tractor's tractive performance: its travel reduction (slip), drawbar pull and
tractive efficiency. The points of each combination of the other varied values (and the
speed) form one curve, ordered by slip, with the point of the highest tractive efficiency.
"""

from __future__ import annotations

import math
from typing import Any

from sims.analysis.grid import SweepResult

#: The varied key of the pull itself: its values make the points of one curve.
PULL_KEY = "drawbar_pull_n"


def is_drawbar_sweep(result: SweepResult) -> bool:
    """True where some finished point pulled on its drawbar."""
    return any(
        r.get("status") == "ok" and float(r.get("drawbar_pull_n", 0.0) or 0.0) > 0.0
        for r in result.results.values()
    )


def tractive_curves(result: SweepResult) -> list[dict[str, Any]]:
    """One curve per combination of the speed and the varied values other than the pull:
    ``values`` (those values), ``points`` (dicts of ``slip``, ``pull_n``, ``efficiency``,
    ``drawbar_power_w``, ordered by slip; failed points left out) and ``best`` (the point of
    the highest tractive efficiency, None without one)."""
    curves: dict[tuple[float, str], list[dict[str, float]]] = {}
    labels: dict[tuple[float, str], dict[str, Any]] = {}
    for point in result.points:
        r = result.results.get(point.key, {})
        if r.get("status") != "ok":
            continue
        others = tuple((k, v) for k, v in point.values if k != PULL_KEY)
        key = (point.speed_kmh, repr(others))  # hashable where a value is a list
        labels[key] = {"speed_kmh": point.speed_kmh, **dict(others)}
        curves.setdefault(key, []).append(
            {
                "slip": float(r.get("travel_reduction", math.nan)),
                "pull_n": float(r.get("drawbar_pull_n", math.nan)),
                "efficiency": float(r.get("tractive_efficiency", math.nan)),
                "drawbar_power_w": float(r.get("drawbar_power_w", math.nan)),
            }
        )
    out = []
    for key, points in curves.items():
        points.sort(key=lambda p: (math.isnan(p["slip"]), p["slip"]))
        rated = [p for p in points if math.isfinite(p["efficiency"])]
        best = max(rated, key=lambda p: p["efficiency"]) if rated else None
        out.append({"values": labels[key], "points": points, "best": best})
    return out
