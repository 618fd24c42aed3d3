"""Plots of a tractor run (matplotlib, Agg): motion and seat, and the four tyres.

A long run is drawn as an envelope: the minimum and maximum of each signal per pixel column
(:data:`PIXEL_COLUMNS` bins over the run's time), so ``run.png`` of an hour takes as long as
that of a minute. :class:`RunPlotSink` gathers the envelope while the run goes (a
:class:`sims.simulation.ChunkSink`, constant memory); :func:`plot_run` draws recorded columns.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from sims.vehicle_model import WHEELS  # noqa: E402

COLOURS = {"fl": "tab:blue", "fr": "tab:orange", "rl": "tab:green", "rr": "tab:red"}
#: Time bins of an envelope: about the pixel columns of a plot panel (12 in at 110 dpi).
PIXEL_COLUMNS = 1200
#: Columns drawn (and gathered by :class:`RunPlotSink`).
PLOTTED = (
    "t",
    "speed",
    "x",
    "y",
    "seat_ax",
    "seat_ay",
    "seat_az",
    "yaw_rate",
    "pitch_rate",
    "roll_rate",
    *(f"{q}_{w}" for q in ("Fz", "Fx", "Fy") for w in WHEELS),
)


class Series:
    """What a panel draws of each signal: the samples (short runs) or an envelope per bin."""

    def __init__(self, t: np.ndarray, low: dict[str, np.ndarray], high: dict[str, np.ndarray]):
        self.t, self.low, self.high = t, low, high
        self.envelope = low is not high

    @classmethod
    def of(cls, columns: dict[str, np.ndarray], bins: int = PIXEL_COLUMNS) -> Series:
        """The samples of ``columns`` if they fit ``2 * bins`` points, else their envelope."""
        t = np.asarray(columns["t"])
        names = [n for n in PLOTTED if n in columns]
        if len(t) <= 2 * bins:
            values = {n: np.asarray(columns[n]) for n in names}
            return cls(t, values, values)
        edges = np.linspace(t[0], t[-1], bins + 1)
        index = np.clip(np.searchsorted(edges, t, side="right") - 1, 0, bins - 1)
        starts = np.flatnonzero(np.r_[True, index[1:] != index[:-1]])
        low = {n: np.minimum.reduceat(np.asarray(columns[n]), starts) for n in names}
        high = {n: np.maximum.reduceat(np.asarray(columns[n]), starts) for n in names}
        return cls(t[starts], low, high)

    def draw(self, ax, name: str, scale: float = 1.0, **style) -> None:
        """One signal (times ``scale``) on ``ax``: a line, or the band between min and max."""
        if self.envelope:
            ax.fill_between(
                self.t, self.low[name] * scale, self.high[name] * scale, linewidth=0.4, **style
            )
        else:
            ax.plot(self.t, self.low[name] * scale, lw=0.8, **style)


class RunPlotSink:
    """The plotted columns of tractor ``tractor`` gathered while a run of ``duration`` (s)
    goes: every recorded row while they are few, min and max per time bin after that."""

    def __init__(self, duration: float, tractor: int = 0, bins: int = PIXEL_COLUMNS) -> None:
        from sims.coupling import COLUMNS

        self.duration = max(float(duration), 1e-9)
        self.tractor = tractor
        self.bins = bins
        self.index = [COLUMNS.index(n) for n in PLOTTED]
        self.rows: list[np.ndarray] | None = []
        self.count = 0
        self.low = np.full((bins, len(PLOTTED)), np.inf)
        self.high = np.full((bins, len(PLOTTED)), -np.inf)

    def chunk(self, full: np.ndarray, recorded: np.ndarray) -> None:  # noqa: ARG002
        """A chunk of the run (its recorded rows are gathered)."""
        rows = recorded[:, self.tractor, self.index]
        if not len(rows):
            return
        self.count += len(rows)
        if self.rows is not None:
            self.rows.append(rows.copy())
            if self.count > 2 * self.bins:
                self.rows = None  # too many to draw one by one: the envelope only
        where = np.clip((rows[:, 0] / self.duration * self.bins).astype(int), 0, self.bins - 1)
        np.minimum.at(self.low, where, rows)
        np.maximum.at(self.high, where, rows)

    def series(self) -> Series:
        """What the plot draws."""
        if self.rows is not None:
            data = np.concatenate(self.rows) if self.rows else np.zeros((0, len(PLOTTED)))
            values = {n: data[:, k] for k, n in enumerate(PLOTTED)}
            return Series(values["t"], values, values)
        filled = np.isfinite(self.low[:, 0])
        low = {n: self.low[filled, k] for k, n in enumerate(PLOTTED)}
        high = {n: self.high[filled, k] for k, n in enumerate(PLOTTED)}
        return Series(low["t"], low, high)


def plot_run(columns: dict[str, np.ndarray] | Series, title: str, out_dir: Path) -> list[Path]:
    """Write ``run.png`` (motion, seat) and ``tyres.png`` (forces per wheel) of recorded
    ``columns`` (or a gathered :class:`Series`); returns the paths."""
    series = columns if isinstance(columns, Series) else Series.of(columns)
    fig, ax = plt.subplots(2, 2, figsize=(12, 7), constrained_layout=True)
    series.draw(ax[0, 0], "speed", 3.6)
    ax[0, 0].set(xlabel="t [s]", ylabel="speed [km/h]", title="Speed")
    # The path: through the samples, or the bins' last positions (x and y move slowly).
    ax[0, 1].plot(series.high["x"], series.high["y"])
    ax[0, 1].set(xlabel="x [m]", ylabel="y [m]", title="Path (rear axle)")
    ax[0, 1].axis("equal")
    for name in ("seat_ax", "seat_ay", "seat_az"):
        series.draw(ax[1, 0], name, label=name, alpha=0.7 if series.envelope else 1.0)
    ax[1, 0].set(xlabel="t [s]", ylabel="[m/s²]", title="Seat acceleration")
    ax[1, 0].legend()
    for name in ("yaw_rate", "pitch_rate", "roll_rate"):
        series.draw(ax[1, 1], name, float(np.degrees(1.0)), label=name)
    ax[1, 1].set(xlabel="t [s]", ylabel="[deg/s]", title="Rates")
    ax[1, 1].legend()
    fig.suptitle(title)
    run_png = out_dir / "run.png"
    fig.savefig(run_png, dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(3, 1, figsize=(12, 9), sharex=True, constrained_layout=True)
    for w in WHEELS:
        for k, q in enumerate(("Fz", "Fx", "Fy")):
            series.draw(ax[k], f"{q}_{w}", 1e-3, color=COLOURS[w], label=w)
    ax[0].set(ylabel="F_z [kN]", title="Wheel loads")
    ax[1].set(ylabel="F_x [kN]", title="Longitudinal tyre forces")
    ax[2].set(ylabel="F_y [kN]", xlabel="t [s]", title="Lateral tyre forces")
    ax[0].legend(ncol=4)
    fig.suptitle(title)
    tyres_png = out_dir / "tyres.png"
    fig.savefig(tyres_png, dpi=110)
    plt.close(fig)
    return [run_png, tyres_png]
