"""Sweeps at scale: a batch of 32 tractors in one model on one core, and a 26-point sweep.

- aggregate real-time factor of 32 coupled tractors in one MjModel (one mj_step and one tyre
  kernel call serve them all) against a bare ``mj_step`` of the same batched model (tyre forces
  off), measured side by side;
- the wall time of a 26-point speed sweep (10..60 km/h, 30 s simulated per point) on this
  machine's cores (``run_sweep`` with local processes), cold (first, including the workers'
  start) and warm;
- the same sweep as the whole command, ``python -m sims sweep runout ...`` in a new process
  (start-up, the modal prediction, the summary and the plot included), against the warm sweep
  timed beside it: the goal is the command within 1.5x of the sweep itself. The command's own
  ``--timings`` say where its time went, and the CPU time of all its processes over the cores
  gives the least ratio any overlap of its phases could reach on this machine (information).
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench.goals import Goal
from bench.tractor_bench import (
    BARE,
    COUPLED,
    DT,
    coupled_variants,
    measure,
    print_times,
    ratio_goals,
)
from sims.analysis.grid import grid
from sims.analysis.sweep import run_sweep
from sims.cli.arguments import parse_speeds
from sims.cli.timings import cpu_seconds
from sims.machine import cores

TITLE = "batched tractors and sweeps"
BATCH = 32
STEPS = 300


def run() -> list[Goal]:
    """Print the batch table and the sweep wall time; returns the batch's goals."""
    times = measure(coupled_variants(BATCH, STEPS))
    print(f"{BATCH} tractors in one model, dt = {DT} s, one core")
    print_times(times, BATCH)
    print(
        f"(information: aggregate real-time factor {BATCH * DT / times[COUPLED]:.0f}; bare "
        f"mj_step of this model alone caps it near {BATCH * DT / times.get(BARE, 1e9):.0f})"
    )
    goals = ratio_goals(times, f"{BATCH} tractors", 1.3, 1.02)

    jobs = cores()  # the cores the floor below divides by
    points = grid(parse_speeds(SPEEDS), [])
    overrides = ["duration_s=30", "settle_s=5"]
    walls: dict[str, list[float]] = {"cold": [], "warm": [], "command": []}
    cpu: dict[str, list[float]] = {"cold": [], "warm": [], "command": []}
    report: list[str] = []
    for label in ("cold", "warm", "command", "warm", "command"):
        with tempfile.TemporaryDirectory() as tmp:
            start, cpu_start = time.perf_counter(), cpu_seconds()
            if label == "command":
                report = _sweep_command(overrides, jobs, Path(tmp) / "sweep")
            else:
                run_sweep("runout", overrides, points, Path(tmp), jobs=jobs)
            walls[label].append(time.perf_counter() - start)
            cpu[label].append(cpu_seconds() - cpu_start)
    simulated = len(points) * 30.0
    for label, text in (("cold", "sweep (cold)"), ("warm", "sweep (warm)")):
        wall = min(walls[label])
        print(
            f"{text}: {len(points)} points x 30 s on {jobs} processes: {wall:.1f} s wall, "
            f"{simulated / wall:.0f} s simulated per s (information)"
        )
    command, warm = min(walls["command"]), min(walls["warm"])
    print(f"the same as a command, whole process: {command:.1f} s wall (best of 2)")
    print("where the command's time went (its --timings, the last run):")
    for line in report:
        print(line)
    command_cpu, warm_cpu = min(cpu["command"]), min(cpu["warm"])
    floor = command_cpu / cores() / warm
    print(
        f"CPU time, all processes: the command {command_cpu:.2f} s, the sweep itself "
        f"{warm_cpu:.2f} s; on {cores()} core(s) the command cannot take less than "
        f"{floor:.2f} x the sweep's wall time, however its phases overlap (information)"
    )
    goals.append(Goal("sweep command, whole process / the sweep itself", command / warm, 1.5))
    return goals


#: The sweep's speeds (km/h, the command line's form).
SPEEDS = "10:60:2"


def _sweep_command(overrides: list[str], jobs: int, out: Path) -> list[str]:
    """``python -m sims sweep runout --timings`` over :data:`SPEEDS` into ``out``, in a new
    process; returns the lines of its timings."""
    sets = [word for o in overrides for word in ("--set", o)]
    words = ["sweep", "runout", "--speeds-kmh", SPEEDS, "--jobs", str(jobs), "--out", str(out)]
    done = subprocess.run(
        [sys.executable, "-m", "sims", *words, *sets, "--timings"],
        check=True,
        capture_output=True,
        text=True,
    )
    lines = done.stdout.splitlines()
    start = next((i for i, line in enumerate(lines) if line.startswith("  timings:")), len(lines))
    return lines[start:]
