"""Plots of a tractor run (matplotlib, Agg): motion and seat, and the four tyres."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from sims.vehicle_model import WHEELS  # noqa: E402

COLOURS = {"fl": "tab:blue", "fr": "tab:orange", "rl": "tab:green", "rr": "tab:red"}


def plot_run(columns: dict[str, np.ndarray], title: str, out_dir: Path) -> list[Path]:
    """Write ``run.png`` (motion, seat) and ``tyres.png`` (forces per wheel); returns paths."""
    t = columns["t"]
    fig, ax = plt.subplots(2, 2, figsize=(12, 7), constrained_layout=True)
    ax[0, 0].plot(t, columns["speed"] * 3.6)
    ax[0, 0].set(xlabel="t [s]", ylabel="speed [km/h]", title="Speed")
    ax[0, 1].plot(columns["x"], columns["y"])
    ax[0, 1].set(xlabel="x [m]", ylabel="y [m]", title="Path (rear axle)")
    ax[0, 1].axis("equal")
    for name in ("seat_ax", "seat_ay", "seat_az"):
        ax[1, 0].plot(t, columns[name], label=name, lw=0.8)
    ax[1, 0].set(xlabel="t [s]", ylabel="[m/s²]", title="Seat acceleration")
    ax[1, 0].legend()
    for name, scale in (("yaw_rate", 1.0), ("pitch_rate", 1.0), ("roll_rate", 1.0)):
        ax[1, 1].plot(t, np.degrees(columns[name]) * scale, label=name, lw=0.8)
    ax[1, 1].set(xlabel="t [s]", ylabel="[deg/s]", title="Rates")
    ax[1, 1].legend()
    fig.suptitle(title)
    run_png = out_dir / "run.png"
    fig.savefig(run_png, dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(3, 1, figsize=(12, 9), sharex=True, constrained_layout=True)
    for w in WHEELS:
        ax[0].plot(t, columns[f"Fz_{w}"] / 1e3, color=COLOURS[w], label=w, lw=0.8)
        ax[1].plot(t, columns[f"Fx_{w}"] / 1e3, color=COLOURS[w], label=w, lw=0.8)
        ax[2].plot(t, columns[f"Fy_{w}"] / 1e3, color=COLOURS[w], label=w, lw=0.8)
    ax[0].set(ylabel="F_z [kN]", title="Wheel loads")
    ax[1].set(ylabel="F_x [kN]", title="Longitudinal tyre forces")
    ax[2].set(ylabel="F_y [kN]", xlabel="t [s]", title="Lateral tyre forces")
    ax[0].legend(ncol=4)
    fig.suptitle(title)
    tyres_png = out_dir / "tyres.png"
    fig.savefig(tyres_png, dpi=110)
    plt.close(fig)
    return [run_png, tyres_png]
