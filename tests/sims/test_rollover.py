"""Slopes across the tractor: placement on the slope, and a rollover that stops the run."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sims.scenario import load_scenario
from sims.simulation import SimulationError


def _on_cross_slope(percent: float, friction: float = 1.0):
    overrides = [
        "terrain.grade_percent=0",
        f"terrain.cross_grade_percent={percent}",
        f"terrain.friction_scale={friction}",
    ]
    return load_scenario("parked-slope", overrides).build()


def test_the_tractor_starts_aligned_with_a_cross_slope() -> None:
    sim = _on_cross_slope(30.0)
    r = sim.run(0.01).tractor(0)
    assert r["roll"][0] == pytest.approx(math.atan(0.30), abs=2e-3)
    loads = np.array([r[f"Fz_{w}"][0] for w in ("fl", "fr", "rl", "rr")])
    assert np.all(loads > 0)


def test_a_rollover_stops_the_run_naming_it_and_keeping_the_data() -> None:
    # 45 deg across the slope is beyond the tipping angle atan((track/2)/h_cog) of about
    # 43.5 deg, and with doubled friction the tyres hold instead of sliding: it tips over.
    sim = _on_cross_slope(100.0, friction=2.0)
    with pytest.raises(SimulationError, match="rolled over") as failure:
        sim.run(10.0)
    recording = failure.value.recording.tractor(0)
    assert 0.1 < recording["t"][-1] < 10.0
    assert abs(recording["roll"][-1]) > math.radians(80.0)
    assert recording["Fz_fl"][-1] == 0.0 or recording["Fz_fr"][-1] == 0.0
