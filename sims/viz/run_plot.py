"""Plots of a tractor run (matplotlib, Agg): motion and seat, and the four tyres.

Titles say what ran (:func:`run_title`: speed, duration, terrain, the ``--set`` overrides), not
the scenario file's fixed description. A signal that varies less than its axis's least span
(:data:`LEAST_SPAN`, e.g. the rounding noise of a lateral force in a straight run) is drawn
on an axis of that span, flat, instead of being blown up to fill the panel. Left wheels are
drawn solid, right wheels dashed, so that a pair with equal forces still shows both colours;
legends sit outside the traces.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from sims.vehicle_model import WHEELS  # noqa: E402

if TYPE_CHECKING:
    from sims.scenario import Scenario
    from sims.tractor_config import Seat

COLOURS = {"fl": "tab:blue", "fr": "tab:orange", "rl": "tab:green", "rr": "tab:red"}
#: Left wheels solid, right wheels dashed (equal forces left and right stay visible).
LINE_STYLES = {"fl": "-", "fr": (0, (5, 3)), "rl": "-", "rr": (0, (5, 3))}
#: Least span of a value axis, in the plotted unit (kN, m/s^2, deg/s, km/h, m).
LEAST_SPAN = {"kN": 0.1, "m/s^2": 0.1, "deg/s": 0.1, "km/h": 0.1, "m": 1.0}


def run_title(scenario: Scenario, overrides: Sequence[str] = ()) -> str:
    """What ran: ``"runout: 30 km/h for 20 s on flat ground"`` and, on a second line, the
    overrides (or, without any, the scenario's description)."""
    profile = scenario["driver.speed_profile_kmh"]
    speed = f"{scenario['speed_kmh']:g} km/h"
    if profile:
        speed += f", then a speed profile to {float(profile[-1][1]):g} km/h"
    terrain = scenario["terrain.type"]
    grade = scenario["terrain.grade_percent"], scenario["terrain.cross_grade_percent"]
    ground = f"{terrain} ground" if terrain == "flat" else f"{terrain} terrain"
    if any(grade):
        ground += f" ({grade[0]:g} % grade, {grade[1]:g} % cross grade)"
    title = f"{scenario.name}: {speed} for {scenario.duration:g} s on {ground}"
    second = ", ".join(overrides) if overrides else scenario["description"]
    return f"{title}\n{second}" if second else title


def floor_span(ax: plt.Axes, series: Sequence[np.ndarray], least: float) -> None:
    """Give ``ax`` a value axis of at least ``least`` around ``series`` (same unit)."""
    values = np.concatenate([np.asarray(s, dtype=float).ravel() for s in series])
    values = values[np.isfinite(values)]
    if not len(values):
        return
    low, high = float(values.min()), float(values.max())
    if high - low < least:
        middle = 0.5 * (low + high)
        middle = 0.0 if abs(middle) < least else middle
        ax.set_ylim(middle - 0.6 * least, middle + 0.6 * least)
    ax.ticklabel_format(axis="y", useOffset=False)


def _legend_outside(ax: plt.Axes) -> None:
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, fontsize=9)


def run_figure(columns: dict[str, np.ndarray], title: str) -> plt.Figure:
    """Speed, path, seat acceleration and body rates over time (a new figure)."""
    t = columns["t"]
    fig, ax = plt.subplots(2, 2, figsize=(13, 7), layout="constrained")
    ax[0, 0].plot(t, columns["speed"] * 3.6)
    ax[0, 0].set(xlabel="t [s]", ylabel="speed [km/h]", title="Speed")
    floor_span(ax[0, 0], [columns["speed"] * 3.6], LEAST_SPAN["km/h"])
    ax[0, 1].plot(columns["x"], columns["y"])
    ax[0, 1].set(xlabel="x [m]", ylabel="y [m]", title="Path (rear axle)")
    ax[0, 1].axis("equal")
    seat = ("seat_ax", "seat_ay", "seat_az")
    for name, style in zip(seat, ("-", (0, (5, 3)), "-"), strict=True):
        ax[1, 0].plot(t, columns[name], label=name, lw=0.8, ls=style)
    ax[1, 0].set(xlabel="t [s]", ylabel="[m/s²]", title="Seat acceleration")
    floor_span(ax[1, 0], [columns[n] for n in seat], LEAST_SPAN["m/s^2"])
    _legend_outside(ax[1, 0])
    rates = ("yaw_rate", "pitch_rate", "roll_rate")
    for name, style in zip(rates, ("-", "-", (0, (5, 3))), strict=True):
        ax[1, 1].plot(t, np.degrees(columns[name]), label=name, lw=0.8, ls=style)
    ax[1, 1].set(xlabel="t [s]", ylabel="[deg/s]", title="Rates")
    floor_span(ax[1, 1], [np.degrees(columns[n]) for n in rates], LEAST_SPAN["deg/s"])
    _legend_outside(ax[1, 1])
    fig.suptitle(title)
    return fig


def tyre_figure(columns: dict[str, np.ndarray], title: str) -> plt.Figure:
    """Wheel loads, longitudinal and lateral tyre forces of the four wheels (a new figure)."""
    t = columns["t"]
    fig, ax = plt.subplots(3, 1, figsize=(12, 9), sharex=True, layout="constrained")
    panels = (
        ("Fz", "F_z [kN]", "Wheel loads"),
        ("Fx", "F_x [kN]", "Longitudinal tyre forces"),
        ("Fy", "F_y [kN]", "Lateral tyre forces"),
    )
    for axis, (quantity, label, name) in zip(ax, panels, strict=True):
        series = [columns[f"{quantity}_{w}"] / 1e3 for w in WHEELS]
        for w, values in zip(WHEELS, series, strict=True):
            axis.plot(t, values, color=COLOURS[w], ls=LINE_STYLES[w], label=w, lw=0.9)
        axis.set(ylabel=label, title=name)
        floor_span(axis, series, LEAST_SPAN["kN"])
    ax[2].set(xlabel="t [s]")
    handles, labels = ax[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside right upper", title="wheel")
    fig.suptitle(title)
    return fig


def plot_run(
    columns: dict[str, np.ndarray],
    title: str,
    out_dir: Path,
    seat: Seat | None = None,
    settle: float = 0.0,
) -> list[Path]:
    """Write ``run.png`` (motion, seat) and ``tyres.png`` (forces per wheel); with a suspended
    ``seat`` (and the floor columns recorded) also ``seat_transmissibility.png`` (the run's
    cushion/floor estimate over ``t >= settle`` s beside the 1-DOF formula); returns paths."""
    paths = []
    for figure, name in ((run_figure, "run.png"), (tyre_figure, "tyres.png")):
        fig = figure(columns, title)
        fig.savefig(out_dir / name, dpi=110)
        plt.close(fig)
        paths.append(out_dir / name)
    if seat is not None and "floor_az" in columns:
        from sims.analysis.seat import run_transmissibility
        from sims.viz.configuration_plot import plot_seat_transmissibility

        t = columns["t"]
        window = t >= settle
        if window.sum() > 16:
            dt = float(np.median(np.diff(t)))
            run = run_transmissibility(columns["floor_az"][window], columns["seat_az"][window], dt)
            path = out_dir / "seat_transmissibility.png"
            paths.append(plot_seat_transmissibility(seat, path, run=run))
    return paths
