"""The coupled tractor at a 2 ms step on one core, against MuJoCo alone, measured side by side.

Variants (interleaved over the repeats, medians reported):

- ``coupled``: ``Simulation.step`` (mj_step1, tyre forces into xfrc_applied, drivers, mj_step2,
  checks), compiled loop, the shipped tyres with their tables over load and pressure;
- ``coupled, constant tyres``: the same with every tyre parameter constant (the tables
  dropped), so the cost of the interpolation shows beside it;
- ``bare mj_step``: MuJoCo's ``mj_step`` of the same model, tyre forces off (state copied from
  the coupled run before each batch), called in a compiled loop (MuJoCo's own cost) and from a
  Python loop;
- ``cylinder contacts``: the same tractor standing on MuJoCo's own cylinder-plane contacts
  (no tyre model), ``mj_step`` from Python.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from dataclasses import replace

import mujoco
import numpy as np
from numba import njit

from sims.mjc import call_model_data, data_address, function_address, model_address, step_addresses
from sims.simulation import Simulation, TractorSetup
from sims.vehicle_model import build_model

TITLE = "coupled tractor: real-time factor and cost against bare MuJoCo (dt = 2 ms, 1 core)"
REPEATS = 9
STEPS = 2000
DT = 0.002


@njit(cache=True)
def _bare_loop(step: np.uint64, model: np.uint64, data: np.uint64, n: int) -> None:
    for _ in range(n):
        call_model_data(step, model, data)


def measure(variants: dict[str, Callable[[], float]], repeats: int = REPEATS) -> dict[str, float]:
    """Median seconds per step of each variant, batches interleaved."""
    for fn in variants.values():
        fn()  # warm up
    samples: dict[str, list[float]] = {name: [] for name in variants}
    for _ in range(repeats):
        for name, fn in variants.items():
            samples[name].append(fn())
    return {name: statistics.median(v) for name, v in samples.items()}


def coupled_variants(n_tractors: int, steps: int) -> dict[str, Callable[[], float]]:
    """The coupled and bare-MuJoCo variants for a model of ``n_tractors``."""
    sim = Simulation([TractorSetup.standard(speed=40 / 3.6)] * n_tractors)
    sim.run(1.0)
    bare = mujoco.MjData(sim.model)
    address = function_address("mj_step") or 0

    def copy_state() -> None:
        bare.qpos[:] = sim.data.qpos
        bare.qvel[:] = sim.data.qvel
        bare.ctrl[:] = sim.data.ctrl
        bare.xfrc_applied[:] = 0.0

    def coupled() -> float:
        start = time.perf_counter()
        sim.step(steps)
        return (time.perf_counter() - start) / steps

    def bare_compiled() -> float:
        copy_state()
        start = time.perf_counter()
        _bare_loop(
            np.uint64(address),
            np.uint64(model_address(sim.model)),
            np.uint64(data_address(bare)),
            steps,
        )
        return (time.perf_counter() - start) / steps

    def bare_python() -> float:
        copy_state()
        m, d = sim.model, bare
        start = time.perf_counter()
        for _ in range(steps):
            mujoco.mj_step(m, d)
        return (time.perf_counter() - start) / steps

    standard = TractorSetup.standard(speed=40 / 3.6)
    constant = replace(standard, tyres=tuple(t.without_tables() for t in standard.tyres))
    plain = Simulation([constant] * n_tractors)
    plain.run(1.0)

    def coupled_constant() -> float:
        start = time.perf_counter()
        plain.step(steps)
        return (time.perf_counter() - start) / steps

    variants = {
        "coupled": coupled,
        "coupled, constant tyres": coupled_constant,
        "bare mj_step (compiled loop)": bare_compiled,
    }
    variants["bare mj_step (Python loop)"] = bare_python
    if not address or step_addresses() is None or model_address(sim.model) is None:
        del variants["bare mj_step (compiled loop)"]
    return variants


def contact_variant(steps: int) -> Callable[[], float]:
    """The tractor standing on MuJoCo's cylinder-plane contacts."""
    model = build_model(1, with_wheel_contacts=True)
    data = mujoco.MjData(model)
    for _ in range(1000):  # settle on the contacts
        mujoco.mj_step(model, data)

    def run() -> float:
        start = time.perf_counter()
        for _ in range(steps):
            mujoco.mj_step(model, data)
        return (time.perf_counter() - start) / steps

    return run


def run() -> None:
    """Print the single-tractor table."""
    variants = coupled_variants(1, STEPS)
    variants["cylinder contacts (mj_step)"] = contact_variant(STEPS)
    times = measure(variants)
    coupled = times["coupled"]
    print(f"{'variant':<32} {'us/step':>8} {'real-time factor':>17} {'coupled / variant':>18}")
    for name, t in times.items():
        print(f"{name:<32} {t * 1e6:>8.2f} {DT / t:>17.0f} {coupled / t:>18.2f}")
    print("goals: real-time factor >= 300; coupled / bare mj_step <= 1.5; faster than contacts")
