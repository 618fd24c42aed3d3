"""The spring forces a step leaves in its outputs and the next step reuses (``OUT_SPRING_*``,
``hohenheim.kernel._held_force``), and the spring rate held for deflections below 1 um
(``_held_rate``): the same numbers as computing them afresh, to the bit.

Oracle: the same wheel stepped with its output row cleared before every step, so nothing is
held and every force is ``c1*|f|^c2`` of the step's own deflection."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hohenheim import combined_slip, kernel, load_tyre
from hohenheim.model import pack_params

DT = 0.002  # s
#: The output columns a step writes every time: all but the rate held for small deflections (and
#: its c1, c2), written only when computed (three columns after each axis's force block).
HELD_RATE = [kernel.OUT_SPRING_FX + 4 + k for k in range(3)]
HELD_RATE += [kernel.OUT_SPRING_FY + 4 + k for k in range(3)]
SHOWN = [c for c in range(kernel.N_OUTPUTS) if c not in HELD_RATE]


def _drive(n: int) -> list[tuple[float, float, float, float]]:
    """(v_x m/s, v_y m/s, omega rad/s, F_z N) per step: rolling with some slip and a steered
    slip angle (straight, no lateral deflection, at first and from 1.3 to 1.5 s, across the
    change of the springs at 1.4 s), then braked beyond the grip, the load falling (the grip
    shrinking under the force), and rolling freely to a stop."""
    rows = []
    for i in range(n):
        t = i * DT
        v_x = 3.0 if t < 2.0 else max(0.0, 3.0 - 4.0 * (t - 2.0))
        v_y = 0.0 if t < 0.3 or 1.3 < t < 1.5 else 0.1 * math.sin(3.0 * t)  # straight: f_y ~ 0
        omega = v_x / 0.8 * (1.02 if t < 1.2 or t > 1.6 else 0.4)  # braked from 1.2 to 1.6 s
        load = 20e3 if t < 1.4 else 20e3 * max(0.3, 1.0 - 2.0 * (t - 1.4))
        rows.append((v_x, v_y, omega, load))
    return rows


@pytest.mark.parametrize("form", [f.name for f in combined_slip.FORMS])
def test_held_spring_forces_give_the_numbers_of_forces_computed_afresh(form: str) -> None:
    tyre = load_tyre("520-70R38").with_values(**{"tyre_ground.combined_slip": form})
    params, tables = pack_params([tyre])
    p_held, p_fresh = params[0].copy(), params[0].copy()
    table = tables[0]
    held_state, fresh_state = np.zeros(kernel.N_STATES), np.zeros(kernel.N_STATES)
    held_out, fresh_out = np.zeros(kernel.N_OUTPUTS), np.zeros(kernel.N_OUTPUTS)
    reused = limited = 0
    for i, (v_x, v_y, omega, load) in enumerate(_drive(1600)):
        if i == 700:  # the spring changes between steps: what was held no longer holds
            for p in (p_held, p_fresh):
                p[kernel.P_C1X] *= 1.1
                p[kernel.P_C2Y] *= 0.98
        f_x = held_state[kernel.S_FX]
        if f_x != 0.0 and f_x == held_out[kernel.OUT_SPRING_FX + 1]:
            reused += 1
        fresh_out[:] = 0.0
        for p, state, out in ((p_held, held_state, held_out), (p_fresh, fresh_state, fresh_out)):
            kernel.wheel_step(p, table, v_x, v_y, omega, load, 1.0, state, DT, out)
        assert held_state.tobytes() == fresh_state.tobytes(), f"step {i}"
        assert held_out[SHOWN].tobytes() == fresh_out[SHOWN].tobytes(), f"step {i}"
        limited += held_out[kernel.OUT_SPRING_FX + 1] == 0.0 and held_state[kernel.S_FX] != 0.0
    assert reused > 1000  # the held forces were used on most steps
    assert limited > 10  # and the grip bound was reached, where nothing is held
