"""Synthetic measurements for the fit tests: rig runs of a known tyre, with Gaussian noise of a
given fraction of each force's range (the oracle: the parameters that produced the data)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from hohenheim import TyreParams, rig
from hohenheim.fit.measurement import Measurement
from hohenheim.fit.parameters import SYMBOLS, value_of

KMH = 1 / 3.6
LOAD = 20e3  # N


def steer_ramp(
    tyre: TyreParams, kmh: float, rate_deg_s: float, duration: float, dt: float, final_deg=8.0
) -> rig.RigInputs:
    """A pulled wheel ramped to ``final_deg`` at ``rate_deg_s``, held until ``duration`` s."""
    hold = duration - final_deg / rate_deg_s
    return rig.steer_ramp(
        tyre, kmh * KMH, math.radians(rate_deg_s), math.radians(final_deg), LOAD, dt, hold=hold
    )


def slip_sweep(tyre: TyreParams, duration: float, dt: float, sweep: float = 5.0) -> rig.RigInputs:
    """4 deg slip angle, slip -60 % to +60 % in ``sweep`` s after the rest of ``duration``."""
    return rig.slip_sweep(
        tyre, 2 * KMH, math.radians(4), -0.6, 0.6, sweep, LOAD, dt, lead_in=duration - sweep
    )


def measure(
    truth: TyreParams,
    inputs: rig.RigInputs,
    name: str,
    noise: float = 0.0,
    rng: np.random.Generator | None = None,
) -> Measurement:
    """The rig's forces of ``truth`` plus noise (``noise`` times each force's range)."""
    forces = rig.run(truth, inputs)
    channels = {}
    for channel in ("F_x", "F_y"):
        y = forces[channel].copy()
        if noise and np.ptp(y) > 0:
            assert rng is not None
            y += noise * np.ptp(y) * rng.standard_normal(len(y))
        channels[channel] = y
    return Measurement(Path(name), "horizontal", inputs.t, channels, inputs=inputs)


def perturbed(truth: TyreParams, symbols: list[str], factor: float = 0.3) -> dict[str, float]:
    """Start values ``factor`` off the truth, alternately above and below."""
    return {
        SYMBOLS[s]: value_of(truth, SYMBOLS[s]) * (1 + factor if i % 2 == 0 else 1 - factor)
        for i, s in enumerate(symbols)
    }
