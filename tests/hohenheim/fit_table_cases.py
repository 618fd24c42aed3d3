"""Synthetic measurements at several wheel loads and inflation pressures for the table fit: a
tyre with known tables of the vertical stiffness and the lateral peak friction over 3 loads and
2 pressures (the oracle: the node values that produced the data).

Horizontal files are rig runs of the true tyre (a pulled wheel steered into saturation) at each
load and pressure. Vertical files are written from the load law itself, independently of the
kernel: the spring load ``F_s = c_z(F_s, p)*dz`` solved by bisection on the true table,
plus ``d_z*d(dz)/dt`` with the analytical rate.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from hohenheim import TyreParams, load_tyre, rig

HERE = Path(__file__).parent
KMH = 1 / 3.6
LOADS = (10e3, 20e3, 30e3)  # N
PRESSURES = (0.8e5, 1.6e5)  # Pa
#: True node values [pressure][load].
C_Z = ((380e3, 400e3, 420e3), (520e3, 545e3, 570e3))  # N/m
MU_Y = ((0.76, 0.72, 0.68), (0.72, 0.68, 0.64))
DT = 0.005  # s


POINT = "[operating_point]\npressure_pa = 1.2e5\nload_n = 20e3\n"


def _rows(values) -> str:
    return "[" + ", ".join("[" + ", ".join(f"{v!r}" for v in row) + "]" for row in values) + "]"


def truth_text() -> str:
    """The true tyre file: the constant 520/70 R38 with c_z and mu_y tabulated."""
    text = (HERE / "constant-520-70R38.toml").read_text()
    text = text.replace("lateral_peak = 0.70 ", "# lateral_peak: tabulated below ")
    text = text.replace("vertical = 450e3 ", "# vertical: tabulated below ")
    axes = f"load_n = {list(LOADS)!r}\npressure_pa = {list(PRESSURES)!r}\n"
    return (
        text.replace("\n[geometry]", f"\n{POINT}\n[geometry]")
        + f"\n[tyre_ground.lateral_peak]\n{axes}values = {_rows(MU_Y)}\n"
        + f"\n[stiffness.vertical]\n{axes}values = {_rows(C_Z)}\n"
    )


def truth_tyre(directory: Path) -> TyreParams:
    """The true tyre, written to ``directory/truth.toml`` and loaded from there."""
    path = directory / "truth.toml"
    path.write_text(truth_text())
    return load_tyre(path)


def _spring_load(tyre: TyreParams, deflection: np.ndarray, pressure: float) -> np.ndarray:
    """``F`` with ``F = c_z(F, p)*dz`` by bisection (the load-deflection curve rises)."""
    low = np.zeros_like(deflection)
    high = np.full_like(deflection, 1e6)
    for _ in range(80):
        mid = 0.5 * (low + high)
        c = np.array([tyre.value("stiffness.vertical", f, pressure) for f in mid])
        too_low = c * deflection > mid
        low = np.where(too_low, mid, low)
        high = np.where(too_low, high, mid)
    return 0.5 * (low + high)


def write_vertical(
    tyre: TyreParams, path: Path, load: float, pressure: float, column: bool, noise: float, rng
) -> Path:
    """A vertical test about the static deflection of ``load`` (N): +-10 % load, 1 Hz, 1 s."""
    at = pressure
    t = np.arange(0.0, 1.0 + 0.5 * DT, DT)
    static = load / tyre.value("stiffness.vertical", load, at)
    amplitude = 0.1 * static
    omega = 2 * math.pi
    deflection = static + amplitude * np.sin(omega * t)
    rate = amplitude * omega * np.cos(omega * t)
    f_z = _spring_load(tyre, deflection, at) + tyre.damping.vertical * rate
    f_z = f_z + noise * np.ptp(f_z) * rng.standard_normal(len(t))
    columns = {"t": t, "deflection": deflection, "F_z": f_z}
    if column:
        columns["pressure"] = np.full_like(t, pressure)
    _write(path, columns)
    return path


def write_horizontal(
    tyre: TyreParams, path: Path, load: float, pressure: float, column: bool, noise: float, rng
) -> Path:
    """A pulled wheel at ``load`` (N) steered at 20 deg/s to 15 deg (into saturation) at 3
    km/h, held to 2 s."""
    at = pressure
    inputs = rig.steer_ramp(
        tyre, 3 * KMH, math.radians(20.0), math.radians(15.0), load, DT, hold=2.0 - 0.75
    )
    result = rig.run(tyre, inputs, pressure=at)
    f_y = result["F_y"] + noise * np.ptp(result["F_y"]) * rng.standard_normal(len(inputs.t))
    columns = {
        "t": inputs.t,
        "v_x": inputs.v_x,
        "v_y": inputs.v_y,
        "omega": inputs.omega,
        "F_z": inputs.wheel_load,
        "F_y": f_y,
    }
    if column:
        columns["pressure"] = np.full_like(inputs.t, pressure)
    _write(path, columns)
    return path


def _write(path: Path, columns: dict[str, np.ndarray]) -> None:
    data = np.column_stack(list(columns.values()))
    np.savetxt(path, data, delimiter=",", header=",".join(columns), comments="", fmt="%.17g")


def write_files(
    tyre: TyreParams, directory: Path, noise: float = 0.0, seed: int = 12, with_column=True
) -> list[Path]:
    """One horizontal and one vertical file at each load and pressure (12 files). With
    ``with_column`` the pressure is a column; else the file's name says it (``...-0.8bar``)
    and the caller gives it."""
    rng = np.random.default_rng(seed)
    paths = []
    for pressure in PRESSURES:
        for load in LOADS:
            stem = f"{load / 1e3:g}kN-{pressure / 1e5:g}bar"
            for kind, write in (("ramp", write_horizontal), ("vertical", write_vertical)):
                path = directory / f"{kind}-{stem}.csv"
                paths.append(write(tyre, path, load, pressure, with_column, noise, rng))
    return paths
