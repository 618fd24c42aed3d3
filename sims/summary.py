"""Summaries of a tractor run: masses, loads, seat vibration, comfort (SI units)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from sims import comfort
from sims.simulation import Recording, Simulation
from sims.vehicle_model import WHEELS


def _rms(values: np.ndarray) -> float:
    return float(np.sqrt(np.mean(values**2))) if len(values) else math.nan


def run_summary(
    sim: Simulation, recording: Recording, settle: float, tractor: int = 0
) -> dict[str, Any]:
    """The summary of one tractor's run; vibration measures over ``t >= settle`` (s)."""
    r = recording.tractor(tractor)
    window = r["t"] >= settle
    if window.sum() < 2:
        window = np.ones_like(r["t"], dtype=bool)
    static = sim.static_wheel_loads(tractor)
    out: dict[str, Any] = {
        "mass_kg": sim.mass(tractor),
        "weight_n": sim.mass(tractor) * sim.gravity,
        "static_wheel_load_n": {w: float(static[j]) for j, w in enumerate(WHEELS)},
        "duration_s": float(r["t"][-1]) if len(r["t"]) else 0.0,
        "analysis_from_s": float(settle),
        "final_speed_kmh": float(r["speed"][-1] * 3.6) if len(r["t"]) else math.nan,
        "distance_m": float(r["x"][-1] - r["x"][0]) if len(r["t"]) else 0.0,
    }
    for axis in ("ax", "ay", "az"):
        values = r[f"seat_{axis}"][window]
        out[f"seat_{axis}_rms"] = _rms(values - values.mean())
        out[f"seat_{axis}_peak"] = float(np.max(np.abs(values))) if len(values) else math.nan
    for rate in ("roll_rate", "pitch_rate", "yaw_rate"):
        out[f"{rate}_rms"] = _rms(r[rate][window] - r[rate][window].mean())
    dt = float(np.median(np.diff(r["t"]))) if len(r["t"]) > 1 else sim.dt
    if window.sum() * dt > 1.0:
        seat = comfort.seat_comfort(
            r["seat_ax"][window] - r["seat_ax"][window].mean(),
            r["seat_ay"][window] - r["seat_ay"][window].mean(),
            r["seat_az"][window] - r["seat_az"][window].mean(),
            dt,
        )
        out["iso2631"] = {k: float(v) for k, v in seat.items()}
    loads = {}
    for j, w in enumerate(WHEELS):
        fz = r[f"Fz_{w}"][window]
        loads[w] = {
            "min_n": float(fz.min()),
            "max_n": float(fz.max()),
            "dynamic_load_coefficient": float(fz.std() / static[j]),
            "lift_off_fraction": float(np.mean(fz <= 0.0)),
        }
    out["wheel_loads"] = loads
    return out
