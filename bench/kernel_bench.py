"""Tyre kernel time per step: numba-compiled ``step_wheels`` versus the same equations as
plain Python (``step_wheels.py_func`` inside :func:`hohenheim.kernel.plain_python`).

Inputs are realistic rolling states (10-40 km/h, a few percent slip, small slip angles,
15-30 kN loads, both shipped tyres), with the deflections settled first. Both variants are
measured side by side: batches interleaved over the repeats, medians reported.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

import numpy as np

from hohenheim import kernel, load_tyre, pack_params
from sims.standard_tyres import FRONT_TYRE, REAR_TYRE

TITLE = "tyre kernel: step_wheels per physics step, numba vs plain Python"
DT = 0.002  # s
WHEEL_COUNTS = (4, 128)
REPEATS = 15
BATCH_SECONDS = 0.02  # target duration of one timed batch


def rolling_problem(n: int, seed: int = 0) -> tuple[np.ndarray, ...]:
    """Packed ``params, tables, inputs, state, out`` for ``n`` wheels rolling on a road."""
    rng = np.random.default_rng(seed)
    tyres = [load_tyre(REAR_TYRE), load_tyre(FRONT_TYRE)]
    params, tables = pack_params([tyres[i % 2] for i in range(n)])
    speed = rng.uniform(10.0, 40.0, n) / 3.6  # m/s
    slip = rng.uniform(-0.03, 0.08, n)
    angle = np.radians(rng.uniform(-3.0, 3.0, n))
    inputs = np.zeros((n, kernel.N_INPUTS))
    inputs[:, kernel.IN_VX] = speed * np.cos(angle)
    inputs[:, kernel.IN_VY] = -speed * np.sin(angle)
    surface = np.where(slip >= 0, inputs[:, kernel.IN_VX] / (1 - slip), speed * (1 + slip))
    inputs[:, kernel.IN_OMEGA] = surface / params[:, kernel.P_ROLLING_RADIUS]
    inputs[:, kernel.IN_FZ] = rng.uniform(15e3, 30e3, n)
    inputs[:, kernel.IN_FRICTION] = 1.0
    state = np.zeros((n, kernel.N_STATES))
    out = np.zeros((n, kernel.N_OUTPUTS))
    for _ in range(1000):  # settle the deflections (2 s)
        kernel.step_wheels(params, tables, inputs, state, DT, out)
    return params, tables, inputs, state, out


def _batch(step: Callable[..., None], problem: tuple[np.ndarray, ...], steps: int) -> float:
    """Seconds per step over ``steps`` calls."""
    params, tables, inputs, state, out = problem
    start = time.perf_counter()
    for _ in range(steps):
        step(params, tables, inputs, state, DT, out)
    return (time.perf_counter() - start) / steps


def _compiled(problem: tuple[np.ndarray, ...], steps: int) -> float:
    return _batch(kernel.step_wheels, problem, steps)


#: The uncompiled body of step_wheels (inside plain_python() the module name points to it).
_STEP_WHEELS_PY = kernel.step_wheels.py_func


def _python(problem: tuple[np.ndarray, ...], steps: int) -> float:
    with kernel.plain_python():
        return _batch(_STEP_WHEELS_PY, problem, steps)


def run() -> None:
    """Print the table of times (us per step) and ratios."""
    variants = {"numba": _compiled, "python": _python}
    problems = {n: rolling_problem(n) for n in WHEEL_COUNTS}
    # Calibrate batch sizes (also warms up both paths).
    steps: dict[tuple[str, int], int] = {}
    for n, problem in problems.items():
        for name, fn in variants.items():
            per_step = fn(problem, 3)
            steps[(name, n)] = max(3, int(BATCH_SECONDS / max(per_step, 1e-8)))
    # Each variant gets its own copy of the state, so both see the same settled inputs.
    own = {
        (name, n): tuple(a.copy() for a in problems[n]) for name in variants for n in WHEEL_COUNTS
    }
    samples: dict[tuple[str, int], list[float]] = {key: [] for key in own}
    for _ in range(REPEATS):
        for n in WHEEL_COUNTS:
            for name, fn in variants.items():
                samples[(name, n)].append(fn(own[(name, n)], steps[(name, n)]))
    median = {key: statistics.median(v) * 1e6 for key, v in samples.items()}  # us

    print(f"dt {DT} s, {REPEATS} interleaved repeats of ~{1e3 * BATCH_SECONDS:.0f} ms batches")
    print(
        f"{'wheels':>6}  {'numba us/step':>13}  {'python us/step':>14}  {'python/numba':>12}  "
        f"{'numba us/wheel':>14}  {'python us/wheel':>15}"
    )
    for n in WHEEL_COUNTS:
        c, p = median[("numba", n)], median[("python", n)]
        print(f"{n:>6}  {c:>13.2f}  {p:>14.1f}  {p / c:>12.0f}  {c / n:>14.3f}  {p / n:>15.2f}")
    lo, hi = WHEEL_COUNTS[0], WHEEL_COUNTS[-1]
    for name in variants:
        ratio = median[(name, hi)] / median[(name, lo)]
        print(f"{name}: {hi}-wheel / {lo}-wheel time = {ratio:.1f} (wheel ratio {hi / lo:.0f})")
