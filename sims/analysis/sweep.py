"""Speed sweeps: one steady run per point, batched, on an executor, written as they finish.

A sweep is a grid: driving speeds times the product of ``--vary`` dimensions (scenario keys with
lists of values). Every point is one steady run of the scenario: settling first, then an
analysis window, from which :func:`point_metrics` takes the ride and wheel-load measures.

Scale: points that share the terrain and the time settings run as one batch, many tractors in
one MjModel, so one physics step and one tyre-kernel call serve them all. Batches go to local
processes (``jobs``) or to a Dask cluster (``scheduler``). A tractor's numbers do not depend on
its batch: all tractors sit at the same world coordinates (no contacts between them) and each
drives its own copy of the terrain, so a point is the same whether it ran alone, in a batch of
32, serially or on Dask.

Nothing is lost: each finished point is written at once (atomically) to ``DIR/points/``, and
``DIR/sweep.csv`` is rewritten (atomically) after every batch. A batch that fails is re-run point
by point, so one failing point is recorded with its error while the others finish. ``resume``
skips points already written.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

from sims.analysis.executors import DaskExecutor, LocalExecutor
from sims.analysis.grid import Point, SweepResult
from sims.analysis.metrics import point_metrics
from sims.analysis.sweep_files import write_atomic, write_csv
from sims.errors import UserError

#: Most tractors in one model.
MAX_BATCH = 32


def _batch_signature(scenario: Any) -> str:
    """What points must share to run in one model: terrain and time settings."""
    v = scenario.values
    shared = {
        "terrain": v["terrain"],
        "timestep_s": v[""]["timestep_s"],
        "duration_s": v[""]["duration_s"],
        "footprint_samples": v[""]["footprint_samples"],
    }
    return json.dumps(shared, sort_keys=True, default=str)


def run_points(
    scenario_ref: str, base_overrides: list[str], points: list[Point]
) -> list[dict[str, Any]]:
    """Run points that share a batch signature in one model; one result dict per point.

    If the batch fails (a point turns non-finite), the points are re-run one by one so that
    only the failing point carries the error.
    """
    from sims.scenario import load_scenario
    from sims.simulation import Simulation

    def failed(err: Exception) -> dict[str, Any]:
        return {"status": "failed", "error": str(err)}

    base = load_scenario(scenario_ref, base_overrides)
    results: list[dict[str, Any] | None] = [None] * len(points)
    scenarios = {}  # point index -> its scenario, for the points that can run
    for i, point in enumerate(points):
        try:
            scenarios[i] = base.with_overrides(point.overrides)
        except UserError as err:
            results[i] = failed(err)
    ground = None
    if scenarios:
        if len({_batch_signature(s) for s in scenarios.values()}) != 1:
            raise UserError("run_points: the points of one batch must share terrain and timing")
        try:
            ground = next(iter(scenarios.values())).terrain(check=False)
        except UserError as err:
            for i in scenarios:
                results[i] = failed(err)
            scenarios = {}
    for i in list(scenarios):
        try:  # the shared terrain must be long enough for every point's run
            scenarios[i].check_reach(ground)
        except UserError as err:
            results[i] = failed(err)
            del scenarios[i]
    if scenarios:
        runnable = list(scenarios)
        first = scenarios[runnable[0]]
        try:
            sim = Simulation(
                [scenarios[i].setup() for i in runnable],
                ground,
                timestep=first["timestep_s"],
                footprint_samples=first["footprint_samples"],
            )
            recording = sim.run(first.duration, record_every=first["record_every"])
            for k, i in enumerate(runnable):
                metrics = point_metrics(
                    recording.tractor(k), sim.static_wheel_loads(k), first.settle
                )
                results[i] = {"status": "ok", "error": "", **metrics}
        except UserError as err:
            if len(runnable) == 1:
                results[runnable[0]] = failed(err)
            else:  # re-run one by one, so only the failing point carries the error
                for i in runnable:
                    results[i] = run_points(scenario_ref, base_overrides, [points[i]])[0]
    return [
        {"key": p.key, "point": _point_record(p), **r} for p, r in zip(points, results, strict=True)
    ]


def _point_record(point: Point) -> dict[str, Any]:
    return {"speed_kmh": point.speed_kmh, "values": [list(kv) for kv in point.values]}


def plan_batches(
    scenario_ref: str, base_overrides: list[str], points: list[Point], jobs: int, batch: int | None
) -> list[list[Point]]:
    """Group points by batch signature, then split each group into batches of at most
    ``batch`` tractors (default: spread evenly over ``jobs``, at most :data:`MAX_BATCH`)."""
    from sims.scenario import load_scenario

    base = load_scenario(scenario_ref, base_overrides)
    groups: dict[str, list[Point]] = {}
    for point in points:
        try:
            signature = _batch_signature(base.with_overrides(point.overrides))
        except UserError:
            signature = "invalid:" + point.key
        groups.setdefault(signature, []).append(point)
    size = batch or max(1, min(MAX_BATCH, math.ceil(len(points) / max(jobs, 1))))
    return [
        members[i : i + size] for members in groups.values() for i in range(0, len(members), size)
    ]


def run_sweep(
    scenario_ref: str,
    base_overrides: list[str],
    points: list[Point],
    out: Path,
    jobs: int = 1,
    scheduler: str | None = None,
    batch: int | None = None,
    resume: bool = False,
    progress: Callable[[float, float], None] | None = None,
) -> SweepResult:
    """Run (or resume) a sweep into ``out``; returns all results."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "points").mkdir(exist_ok=True)
    varied = [k for k, _ in points[0].values] if points else []
    config = {
        "scenario": scenario_ref,
        "overrides": base_overrides,
        "points": [p.key for p in points],
    }
    config_path = out / "sweep.json"
    if config_path.exists() and resume:
        previous = json.loads(config_path.read_text())
        if previous.get("scenario") != scenario_ref or previous.get("overrides") != base_overrides:
            raise UserError(
                f"{out}: holds a sweep of {previous.get('scenario')!r} with other overrides; "
                "use another --out or drop --resume"
            )
    write_atomic(config_path, json.dumps(config, indent=2) + "\n")
    results: dict[str, dict[str, Any]] = {}
    if resume:
        for point in points:
            path = out / "points" / point.file_name
            if path.exists():
                stored = json.loads(path.read_text())
                if stored.get("key") == point.key and stored.get("status") == "ok":
                    results[point.key] = stored
    else:
        for stale in (out / "points").glob("*.json"):
            stale.unlink()
    todo = [p for p in points if p.key not in results]
    batches = plan_batches(scenario_ref, base_overrides, todo, jobs, batch)
    executor = DaskExecutor(scheduler) if scheduler else LocalExecutor(jobs)
    done = len(points) - len(todo)
    if progress is not None:
        progress(done, len(points))
    by_key = {p.key: p for p in points}
    try:
        tasks = [(scenario_ref, base_overrides, b) for b in batches]
        for batch_results in executor.map_unordered(run_points, tasks):
            for result in batch_results:
                point = by_key[result["key"]]
                write_atomic(out / "points" / point.file_name, json.dumps(result) + "\n")
                results[point.key] = result
            done += len(batch_results)
            write_csv(out / "sweep.csv", points, results, varied)
            if progress is not None:
                progress(done, len(points))
    finally:
        if isinstance(executor, DaskExecutor):
            executor.close()
    write_csv(out / "sweep.csv", points, results, varied)
    return SweepResult(points, results, varied)
