"""Sweeps at scale: a batch of 32 tractors in one model on one core, and a 26-point sweep.

- aggregate real-time factor of 32 coupled tractors in one MjModel (one mj_step and one tyre
  kernel call serve them all) against a bare ``mj_step`` of the same batched model (tyre forces
  off), measured side by side;
- the wall time of a 26-point speed sweep (10..60 km/h, 30 s simulated per point) on this
  machine's cores (``run_sweep`` with local processes), cold (first, including the workers'
  start) and warm.
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

from bench.tractor_bench import DT, coupled_variants, measure
from sims.analysis.grid import grid
from sims.analysis.sweep import run_sweep
from sims.cli.arguments import parse_speeds

TITLE = "batched tractors and sweeps"
BATCH = 32
STEPS = 300


def run() -> None:
    """Print the batch table and the sweep wall time."""
    times = measure(coupled_variants(BATCH, STEPS))
    coupled = times["coupled"]
    print(f"{BATCH} tractors in one model, dt = {DT} s, one core")
    print(f"{'variant':<32} {'us/step':>9} {'aggregate RTF':>14} {'coupled / variant':>18}")
    for name, t in times.items():
        print(f"{name:<32} {t * 1e6:>9.1f} {BATCH * DT / t:>14.0f} {coupled / t:>18.2f}")
    print("goals: aggregate real-time factor >= 800; coupled / bare mj_step <= 1.15")

    jobs = os.cpu_count() or 1
    points = grid(parse_speeds("10:60:2"), [])
    overrides = ["duration_s=30", "settle_s=5"]
    for label in ("cold", "warm"):
        with tempfile.TemporaryDirectory() as tmp:
            start = time.perf_counter()
            run_sweep("runout", overrides, points, Path(tmp), jobs=jobs)
            wall = time.perf_counter() - start
        simulated = len(points) * 30.0
        print(
            f"sweep ({label}): {len(points)} points x 30 s on {jobs} processes: {wall:.1f} s wall, "
            f"{simulated / wall:.0f} s simulated per s (goal: under 10 s)"
        )
