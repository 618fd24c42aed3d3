"""Plots of sweeps: the resonance curves and the run-up (matplotlib, Agg)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

PANELS = (
    ("seat_az_rms", "seat vertical acceleration rms [m/s²]"),
    ("pitch_rate_rms", "pitch rate rms [rad/s]"),
    ("dlc_rl", "dynamic wheel-load coefficient, rear left [-]"),
    ("dlc_fl", "dynamic wheel-load coefficient, front left [-]"),
)


def _label(values: dict[str, Any]) -> str:
    return ", ".join(f"{k.split('.')[-1]}={v}" for k, v in values.items()) or "simulated"


def plot_resonance(
    result: Any, peaks: list[dict[str, Any]], predicted: dict | None, path: Path, title: str
) -> Path:
    """Measures over speed, one curve per combination, peaks marked, modal predictions."""
    from sims.analysis.grid import combinations

    fig, axes = plt.subplots(2, 2, figsize=(12, 8), constrained_layout=True)
    for (values, points), entry in zip(combinations(result), peaks, strict=True):
        speeds = np.array([p.speed_kmh for p in points])
        for ax, (measure, label) in zip(axes.flat, PANELS, strict=True):
            series = [float(result.results.get(p.key, {}).get(measure, math.nan)) for p in points]
            (line,) = ax.plot(speeds, series, marker=".", label=_label(values))
            if measure in entry["peaks"]:
                peak = entry["peaks"][measure]
                ax.plot(peak["critical_speed_kmh"], peak["peak"], "v", color=line.get_color())
            ax.set(xlabel="speed [km/h]", ylabel=label)
    styles = {"front": ":", "rear": "--"}
    for ax in axes.flat:
        if predicted:
            for axle, modes in predicted.items():
                for name, v in modes.items():
                    ax.axvline(v, ls=styles.get(axle, "-."), color="grey", lw=0.8)
                    ax.text(
                        v,
                        1.0,
                        f" {axle} {name}",
                        rotation=90,
                        va="top",
                        fontsize=7,
                        transform=ax.get_xaxis_transform(),
                        color="grey",
                    )
        ax.grid(alpha=0.3)
    axes.flat[0].legend(fontsize=8)
    fig.suptitle(f"{title}: resonance (▼ simulated peak; grey lines: modal prediction)")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_runup(rows: list[dict[str, float]], peaks: dict, path: Path, title: str) -> Path:
    """Windowed measures over the run-up speed."""
    speeds = [r["speed_kmh"] for r in rows]
    fig, axes = plt.subplots(2, 2, figsize=(12, 8), constrained_layout=True)
    for ax, (measure, label) in zip(axes.flat, PANELS, strict=True):
        ax.plot(speeds, [r[measure] for r in rows])
        if measure in peaks:
            ax.plot(peaks[measure]["critical_speed_kmh"], peaks[measure]["peak"], "v")
        ax.set(xlabel="speed [km/h]", ylabel=label)
        ax.grid(alpha=0.3)
    fig.suptitle(f"{title}: run-up (2 s windows)")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
