"""Run and point metrics: one definition of every ride and wheel-load measure (SI units).

A run's ``summary.json`` (:func:`run_summary`) and a sweep point's measures
(:func:`point_metrics`, :data:`MEASURES`) are computed here, from the recorded columns of one
tractor over the analysis window ``t >= settle``:

* ``seat_{ax,ay,az}_rms``: r.m.s. of the seat acceleration about its mean (m/s^2);
* ``seat_{ax,ay,az}_peak``: the largest |seat acceleration| (m/s^2), as recorded;
* ``{roll,pitch,yaw}_rate_rms``: r.m.s. of the body rates about their mean (rad/s);
* ISO 2631-1 (:mod:`sims.analysis.comfort`) of the seat acceleration about its mean:
  ``awx_wd``, ``awy_wd``, ``awz_wk``, ``av_vector_sum`` (m/s^2), ``vdv_{x,y,z}`` (m/s^1.75);
  the same of the cab floor under the seat (``floor_a*`` columns of a suspended seat; a rigid
  seat's floor is the seat itself): ``floor_awz_wk`` (m/s^2) and the SEAT value of
  ISO 10326-1, ``seat_value`` = ``awz_wk`` on the cushion over ``floor_awz_wk`` (1 for a rigid
  seat; below 1 the seat isolates);
* ``path_length_m`` and ``displacement_m`` (:func:`travel`): how far the tractor went;
* per wheel: dynamic load coefficient ``dlc`` (std of F_z over the static load), minimum and
  maximum load (N), lift-off fraction (share of samples with F_z <= 0).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from sims.analysis import comfort
from sims.vehicle_model import WHEELS

if TYPE_CHECKING:
    from sims.simulation import Recording, Simulation

SEAT_AXES = ("ax", "ay", "az")
BODY_RATES = ("roll_rate", "pitch_rate", "yaw_rate")
#: ISO 2631 measures of the seat, in the order of :data:`MEASURES`.
COMFORT_MEASURES = ("awz_wk", "awx_wd", "awy_wd", "av_vector_sum", "vdv_z", "vdv_x", "vdv_y")
#: Shortest analysis window (s) for which the ISO 2631 measures are computed.
MIN_COMFORT_WINDOW_S = 1.0

#: Measures of a sweep point, in ``sweep.csv`` order after ``speed_kmh`` and the varied keys.
MEASURES = (
    "seat_az_rms",
    "seat_ax_rms",
    "seat_ay_rms",
    "seat_az_peak",
    "seat_ax_peak",
    "seat_ay_peak",
    "pitch_rate_rms",
    "roll_rate_rms",
    *COMFORT_MEASURES,
    "floor_awz_wk",
    "seat_value",
    *(f"dlc_{w}" for w in WHEELS),
    *(f"fz_min_{w}" for w in WHEELS),
    *(f"lift_off_{w}" for w in WHEELS),
)
#: Measures whose maximum over speed marks a resonance (minimum wheel load is not one).
PEAK_MEASURES = tuple(m for m in MEASURES if not m.startswith(("fz_min", "lift_off")))
#: A peak measure whose largest value over a sweep stays below this (in its own unit: m/s^2,
#: rad/s, m/s^1.75 or, for a dynamic load coefficient, a fraction of the static load) holds
#: no signal, only rounding noise (a symmetric run's lateral seat acceleration is about 1e-13
#: m/s^2; the least a seated person feels is about 1e-2 m/s^2).
NO_SIGNAL = 1e-6


def measure_unit(measure: str) -> str:
    """The unit of a measure of :data:`MEASURES` (plain text)."""
    if measure.startswith(("dlc_", "lift_off_")):
        return ""
    if measure.startswith("fz_min_"):
        return "N"
    if measure.endswith("_rate_rms"):
        return "rad/s"
    if measure.startswith("vdv_"):
        return "m/s^1.75"
    return "m/s^2"


def rms_about_mean(values: np.ndarray) -> float:
    """R.m.s. of ``values`` about their mean; NaN for no values."""
    if not len(values):
        return math.nan
    return float(np.sqrt(np.mean((values - values.mean()) ** 2)))


def analysis_window(t: np.ndarray, settle: float) -> np.ndarray:
    """Mask of the samples at ``t >= settle`` (s); the whole run if fewer than two are left."""
    window = t >= settle
    if window.sum() < 2:
        window = np.ones_like(t, dtype=bool)
    return window


def sample_interval(t: np.ndarray, default: float) -> float:
    """The recording's sample interval (s): the median step of ``t``, else ``default``."""
    return float(np.median(np.diff(t))) if len(t) > 1 else default


def ride_measures(
    columns: dict[str, np.ndarray], window: np.ndarray, dt: float
) -> dict[str, float]:
    """Seat and body-rate measures over ``window``; ISO 2631 ones when it spans more than
    :data:`MIN_COMFORT_WINDOW_S` (``dt`` is the sample interval, s)."""
    out: dict[str, float] = {}
    seat = {a: columns[f"seat_{a}"][window] for a in SEAT_AXES}
    for axis, values in seat.items():
        out[f"seat_{axis}_rms"] = rms_about_mean(values)
        out[f"seat_{axis}_peak"] = float(np.max(np.abs(values))) if len(values) else math.nan
    for rate in BODY_RATES:
        out[f"{rate}_rms"] = rms_about_mean(columns[rate][window])
    if window.sum() * dt > MIN_COMFORT_WINDOW_S:
        centred = {a: v - v.mean() for a, v in seat.items()}
        iso = comfort.seat_comfort(centred["ax"], centred["ay"], centred["az"], dt)
        out.update({f"iso2631.{k}": float(v) for k, v in iso.items()})
        if "floor_az" in columns:
            floor = {a: columns[f"floor_{a}"][window] for a in SEAT_AXES}
            floor = {a: v - v.mean() for a, v in floor.items()}
            floor_iso = comfort.seat_comfort(floor["ax"], floor["ay"], floor["az"], dt)
        else:  # a rigid seat: the seat sensor is on the floor
            floor_iso = iso
        out.update({f"iso2631_floor.{k}": float(v) for k, v in floor_iso.items()})
        out["seat_value"] = seat_value(iso["awz_wk"], floor_iso["awz_wk"])
    return out


def seat_value(cushion_awz: float, floor_awz: float) -> float:
    """SEAT value (ISO 10326-1): Wk-weighted r.m.s. on the cushion over that on the floor;
    NaN when the floor does not move."""
    return cushion_awz / floor_awz if floor_awz > 0.0 else math.nan


def wheel_load_measures(
    columns: dict[str, np.ndarray], window: np.ndarray, static_loads: np.ndarray
) -> dict[str, dict[str, float]]:
    """Per wheel: min and max load (N), dynamic load coefficient, lift-off fraction."""
    loads = {}
    for j, w in enumerate(WHEELS):
        fz = columns[f"Fz_{w}"][window]
        loads[w] = {
            "min_n": float(fz.min()),
            "max_n": float(fz.max()),
            "dynamic_load_coefficient": float(fz.std() / static_loads[j]),
            "lift_off_fraction": float(np.mean(fz <= 0.0)),
        }
    return loads


def point_metrics(
    columns: dict[str, np.ndarray], static_loads: np.ndarray, settle: float
) -> dict[str, float]:
    """The :data:`MEASURES` of one sweep point from its columns over ``t >= settle`` (SI)."""
    window = analysis_window(columns["t"], settle)
    ride = ride_measures(columns, window, sample_interval(columns["t"], math.nan))
    out = {m: ride.get(m, ride.get(f"iso2631.{m}", math.nan)) for m in MEASURES[:8]}
    for m in COMFORT_MEASURES:
        out[m] = ride.get(f"iso2631.{m}", math.nan)
    out["floor_awz_wk"] = ride.get("iso2631_floor.awz_wk", math.nan)
    out["seat_value"] = ride.get("seat_value", math.nan)
    for w, load in wheel_load_measures(columns, window, static_loads).items():
        out[f"dlc_{w}"] = load["dynamic_load_coefficient"]
        out[f"fz_min_{w}"] = load["min_n"]
        out[f"lift_off_{w}"] = load["lift_off_fraction"]
    return out


def travel(columns: dict[str, np.ndarray]) -> dict[str, Any]:
    """How far the chassis origin went: ``path_length_m`` along its recorded path (m, 3-D, so
    a slide down a slope counts) and ``displacement_m`` from the first to the last sample (m,
    world ``x``, ``y``, ``z`` and the ``straight_line`` distance)."""
    xyz = np.stack([columns[k] for k in ("x", "y", "z")], axis=1)
    if len(xyz) < 2:
        return {
            "path_length_m": 0.0,
            "displacement_m": {"x": 0.0, "y": 0.0, "z": 0.0, "straight_line": 0.0},
        }
    step = np.diff(xyz, axis=0)
    moved = xyz[-1] - xyz[0]
    return {
        "path_length_m": float(np.sum(np.linalg.norm(step, axis=1))),
        "displacement_m": {
            **{k: float(v) for k, v in zip("xyz", moved, strict=True)},
            "straight_line": float(np.linalg.norm(moved)),
        },
    }


def run_summary(
    sim: Simulation, recording: Recording, settle: float, tractor: int = 0
) -> dict[str, Any]:
    """The summary of one tractor's run; vibration measures over ``t >= settle`` (s)."""
    r = recording.tractor(tractor)
    window = analysis_window(r["t"], settle)
    static = sim.static_wheel_loads(tractor)
    out: dict[str, Any] = {
        "mass_kg": sim.mass(tractor),
        "weight_n": sim.mass(tractor) * sim.gravity,
        "static_wheel_load_n": {w: float(static[j]) for j, w in enumerate(WHEELS)},
        "duration_s": float(r["t"][-1]) if len(r["t"]) else 0.0,
        "analysis_from_s": float(settle),
        "final_speed_kmh": float(r["speed"][-1] * 3.6) if len(r["t"]) else math.nan,
        **travel(r),
    }
    ride = ride_measures(r, window, sample_interval(r["t"], sim.dt))
    iso = {k.split(".", 1)[1]: v for k, v in ride.items() if k.startswith("iso2631.")}
    floor = {k.split(".", 1)[1]: v for k, v in ride.items() if k.startswith("iso2631_floor.")}
    out.update({k: v for k, v in ride.items() if not k.startswith(("iso2631.", "iso2631_floor."))})
    if iso:
        out["iso2631"] = iso
        out["iso2631_floor"] = floor
    out["wheel_loads"] = wheel_load_measures(r, window, static)
    # Inflation pressures at the start (bar) and the time (s, over the whole run, not only the
    # analysis window) each wheel's load spent outside its tyre tables' load range: there the
    # tabulated parameters are extrapolated (clamped). A lifted wheel (load 0) counts.
    out["initial_pressure_bar"] = {
        w: sim.setups[tractor].initial_pressure(j) / 1e5 for j, w in enumerate(WHEELS)
    }
    out["outside_table_load_range_s"] = sim.outside_table_time(tractor)
    return out
