"""Plots of sweeps: the resonance curves and the run-up (matplotlib, Agg)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

from sims.analysis.grid import combination_label
from sims.outputs import save_figure

PANELS = (
    ("seat_az_rms", "seat vertical acceleration rms [m/s²]"),
    ("pitch_rate_rms", "pitch rate rms [rad/s]"),
    ("dlc_rl", "dynamic wheel-load coefficient, rear left [-]"),
    ("dlc_fl", "dynamic wheel-load coefficient, front left [-]"),
)


#: Colour of each predicted mode; line style of each axle with runout.
MODE_COLOURS = {"bounce": "#7b3294", "pitch": "#d95f02", "roll": "#1b9e77"}
AXLE_STYLES = {"front": ":", "rear": "--"}


def _label(values: dict[str, Any]) -> str:
    return combination_label(values, short=True, empty="simulated")


def _prediction_handles(
    axes: Any,
    predicted: dict,
    speed_range: tuple[float, float],
    colour: str | None = None,
    prefix: str = "",
) -> list[Line2D]:
    """Draw the predicted critical speeds inside the swept range as vertical lines (one colour
    per mode, or ``colour`` for all: a combination's; one style per axle) and return legend
    handles for all of them, labelled ``prefix`` first."""
    low, high = speed_range
    margin = 0.02 * max(high - low, 1.0)
    handles = []
    for axle, modes in predicted.items():
        for name, v in modes.items():
            style = {
                "color": colour or MODE_COLOURS.get(name, "grey"),
                "ls": AXLE_STYLES.get(axle, "-."),
                "lw": 1.2,
            }
            inside = low - margin <= v <= high + margin
            if inside:
                for ax in axes.flat:
                    ax.axvline(v, **style)
            text = f"{prefix}{axle} {name} {v:.1f} km/h" + (
                "" if inside else " (outside the range)"
            )
            handles.append(Line2D([], [], label=text, **style, alpha=1.0 if inside else 0.35))
    return handles


def plot_resonance(
    result: Any,
    peaks: list[dict[str, Any]],
    predicted: dict | None,
    path: Path,
    title: str,
    predicted_at_kmh: float | None = None,
) -> Path:
    """Write :func:`resonance_figure` to ``path``; returns it."""
    fig = resonance_figure(result, peaks, predicted, title, predicted_at_kmh)
    save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path


def resonance_figure(
    result: Any,
    peaks: list[dict[str, Any]],
    predicted: dict | None,
    title: str,
    predicted_at_kmh: float | None = None,
) -> plt.Figure:
    """Measures over speed, one curve per combination, peaks marked (a panel of one curve
    whose measure has no critical speed says why), and the critical speeds the modal
    analysis linearised at ``predicted_at_kmh`` predicts, in a legend below the panels: one
    set (``predicted``) valid for every combination, or each combination's own (its entry's
    ``predicted_critical_speeds_kmh`` in ``peaks``), in its colour."""
    from sims.analysis.grid import combinations

    fig, axes = plt.subplots(2, 2, figsize=(12, 8.5), layout="constrained")
    speeds_all = [p.speed_kmh for p in result.points]
    single = len(peaks) == 1
    colours: list[tuple[dict[str, Any], str]] = []
    for (values, points), entry in zip(combinations(result), peaks, strict=True):
        speeds = np.array([p.speed_kmh for p in points])
        for ax, (measure, label) in zip(axes.flat, PANELS, strict=True):
            series = [float(result.results.get(p.key, {}).get(measure, math.nan)) for p in points]
            (line,) = ax.plot(speeds, series, marker=".", label=_label(values), zorder=3)
            if measure in entry["peaks"]:
                peak = entry["peaks"][measure]
                ax.plot(
                    peak["critical_speed_kmh"],
                    peak["peak"],
                    "v",
                    color=line.get_color(),
                    markersize=9,
                    markeredgecolor="black",
                    zorder=4,
                )
            elif single and measure in entry.get("no_critical_speed", {}):
                reason = entry["no_critical_speed"][measure].split(":")[0]
                ax.set_title(f"no critical speed: {reason}", fontsize=9, color="dimgrey")
            ax.set(xlabel="speed [km/h]", ylabel=label)
        colours.append((entry, line.get_color()))
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    handles = [
        Line2D([], [], ls="", marker="v", color="black", label="simulated peak (critical speed)")
    ]
    span = (min(speeds_all), max(speeds_all)) if speeds_all else None
    if predicted and span:
        handles += _prediction_handles(axes, predicted, span)
    own = [(e, c) for e, c in colours if e.get("predicted_critical_speeds_kmh")]
    for entry, colour in own if span and not predicted else []:
        prefix = f"[{_label(entry['values'])}] "
        handles += _prediction_handles(
            axes, entry["predicted_critical_speeds_kmh"], span, colour, prefix
        )
    if not single:  # beside the panels, where it covers no curve or peak
        curves = axes.flat[0].get_legend_handles_labels()
        fig.legend(*curves, loc="outside right upper", fontsize=8, title="combination")
    legend_title = "▼ simulated peak"
    if predicted or own:
        heading = "modal prediction" + (", each combination's in its colour" if own else "")
        if predicted_at_kmh is not None:
            heading += f" (linearised at {predicted_at_kmh:g} km/h)"
        legend_title += f"; lines: {heading}; dotted front, dashed rear runout"
    fig.legend(
        handles=handles,
        loc="outside lower center",
        ncol=4,
        fontsize=8,
        title=legend_title,
        title_fontsize=8,
    )
    fig.suptitle(f"{title}: resonance")
    return fig


def plot_runup(rows: list[dict[str, float]], peaks: dict, path: Path, title: str) -> Path:
    """Windowed measures over the run-up speed."""
    speeds = [r["speed_kmh"] for r in rows]
    fig, axes = plt.subplots(2, 2, figsize=(12, 8), layout="constrained")
    for ax, (measure, label) in zip(axes.flat, PANELS, strict=True):
        ax.plot(speeds, [r[measure] for r in rows])
        if measure in peaks:
            ax.plot(peaks[measure]["critical_speed_kmh"], peaks[measure]["peak"], "v")
        ax.set(xlabel="speed [km/h]", ylabel=label)
        ax.grid(alpha=0.3)
    fig.suptitle(f"{title}: run-up (2 s windows)")
    save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path
