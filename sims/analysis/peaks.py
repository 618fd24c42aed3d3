"""Resonance peaks of a sweep: the critical speed of every measure with an interior maximum."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from sims.analysis.grid import combinations
from sims.analysis.metrics import PEAK_MEASURES

if TYPE_CHECKING:
    from sims.analysis.grid import SweepResult


def refine_peak(speeds: np.ndarray, values: np.ndarray) -> tuple[float, float] | None:
    """Speed and value of an interior maximum, refined by a parabola through the three points
    around the grid maximum; None if the maximum lies at an end of the range."""
    finite = np.isfinite(values)
    speeds, values = speeds[finite], values[finite]
    if len(values) < 3:
        return None
    i = int(np.argmax(values))
    if i == 0 or i == len(values) - 1:
        return None
    x0, x1, x2 = speeds[i - 1 : i + 2]
    y0, y1, y2 = values[i - 1 : i + 2]
    denominator = (x0 - x1) * (x0 - x2) * (x1 - x2)
    a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / denominator
    b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / denominator
    if a >= 0:
        return float(x1), float(y1)
    vertex = -b / (2 * a)
    vertex = min(max(vertex, x0), x2)
    c = y1 - a * x1 * x1 - b * x1
    return float(vertex), float(a * vertex * vertex + b * vertex + c)


def critical_speeds(result: SweepResult) -> list[dict[str, Any]]:
    """Per combination: the critical speed (km/h) and peak value of every measure with an
    interior maximum over speed."""
    out = []
    for values, pts in combinations(result):
        speeds = np.array([p.speed_kmh for p in pts])
        peaks = {}
        for measure in PEAK_MEASURES:
            series = np.array(
                [
                    float(result.results.get(p.key, {}).get(measure, math.nan))
                    if result.results.get(p.key, {}).get("status") == "ok"
                    else math.nan
                    for p in pts
                ]
            )
            peak = refine_peak(speeds, series)
            if peak is not None:
                peaks[measure] = {"critical_speed_kmh": peak[0], "peak": peak[1]}
        out.append({"values": values, "peaks": peaks})
    return out
