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

import hashlib
import itertools
import json
import math
import os
import tempfile
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sims import comfort
from sims.errors import UserError
from sims.vehicle_model import WHEELS

#: Measures of a point, in ``sweep.csv`` order after ``speed_kmh`` and the varied keys.
MEASURES = (
    "seat_az_rms",
    "seat_ax_rms",
    "seat_ay_rms",
    "seat_az_peak",
    "seat_ax_peak",
    "seat_ay_peak",
    "pitch_rate_rms",
    "roll_rate_rms",
    "awz_wk",
    "awx_wd",
    "awy_wd",
    "av_vector_sum",
    "vdv_z",
    "vdv_x",
    "vdv_y",
    *(f"dlc_{w}" for w in WHEELS),
    *(f"fz_min_{w}" for w in WHEELS),
    *(f"lift_off_{w}" for w in WHEELS),
)
#: Measures whose maximum over speed marks a resonance (minimum wheel load is not one).
PEAK_MEASURES = tuple(m for m in MEASURES if not m.startswith(("fz_min", "lift_off")))
#: Most tractors in one model.
MAX_BATCH = 32


@dataclass(frozen=True)
class Point:
    """One sweep point: the speed (km/h) and the varied scenario values."""

    speed_kmh: float
    values: tuple[tuple[str, Any], ...] = ()

    @property
    def overrides(self) -> dict[str, Any]:
        """Scenario overrides of this point (file units)."""
        return {"speed_kmh": self.speed_kmh, **dict(self.values)}

    @property
    def key(self) -> str:
        """A stable, readable identity of the point."""
        parts = [f"speed_kmh={self.speed_kmh:g}"] + [f"{k}={v!r}" for k, v in self.values]
        return ",".join(parts)

    @property
    def file_name(self) -> str:
        """The point's result file name under ``points/``."""
        return hashlib.sha1(self.key.encode()).hexdigest()[:16] + ".json"


def parse_speeds(text: str) -> list[float]:
    """``"10:60:2"`` (start:stop:step, inclusive; ``"10:60"`` steps by 1) or ``"10,20,35"``
    -> speeds in km/h."""
    try:
        if ":" in text:
            parts = [float(x) for x in text.split(":")]
            if len(parts) == 2:
                parts.append(1.0)
            start, stop, step = parts
            if step <= 0 or stop < start:
                raise ValueError
            count = int(math.floor((stop - start) / step + 1e-9)) + 1
            speeds = [round(start + i * step, 9) for i in range(count)]
        else:
            speeds = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise UserError(
            f"--speeds-kmh {text!r}: expected START:STOP:STEP (STEP > 0, STOP >= START) or a "
            "comma-separated list, in km/h"
        ) from None
    if not speeds or len(speeds) > 10_000:
        raise UserError(f"--speeds-kmh {text!r}: needs 1 to 10000 speeds")
    for v in speeds:
        if not -40.0 <= v <= 80.0:
            raise UserError(f"--speeds-kmh: {v:g} km/h is out of range; allowed -40 to 80")
    return speeds


def parse_vary(text: str) -> tuple[str, list[Any]]:
    """``"tyres.rear.runout_mm=0,2,5"`` -> (key, values), values read as TOML scalars."""
    from sims.scenario import parse_override

    if "=" not in text:
        raise UserError(f"--vary {text!r}: expected KEY=V1,V2,...")
    key, raw = text.split("=", 1)
    values = []
    for item in raw.split(","):
        section, name, value = parse_override(f"{key.strip()}={item.strip()}")
        values.append(value)
    dotted = f"{section}.{name}" if section else name
    if dotted == "speed_kmh":
        raise UserError("--vary speed_kmh: use --speeds-kmh for the speed")
    return dotted, values


def grid(speeds: Sequence[float], varies: Sequence[tuple[str, list[Any]]]) -> list[Point]:
    """All points: the product of the varied values (outer) and the speeds (inner)."""
    keys = [k for k, _ in varies]
    combos = itertools.product(*(values for _, values in varies)) if varies else [()]
    return [
        Point(float(v), tuple(zip(keys, combo, strict=True))) for combo in combos for v in speeds
    ]


def _rms(values: np.ndarray) -> float:
    return float(np.sqrt(np.mean((values - values.mean()) ** 2)))


def point_metrics(
    columns: dict[str, np.ndarray], static_loads: np.ndarray, settle: float
) -> dict[str, float]:
    """The measures of one point from its recorded columns over ``t >= settle`` (SI)."""
    window = columns["t"] >= settle
    dt = float(np.median(np.diff(columns["t"])))
    out: dict[str, float] = {}
    seat = {a: columns[f"seat_{a}"][window] for a in ("ax", "ay", "az")}
    for a, values in seat.items():
        out[f"seat_{a}_rms"] = _rms(values)
        out[f"seat_{a}_peak"] = float(np.max(np.abs(values - values.mean())))
    out["pitch_rate_rms"] = _rms(columns["pitch_rate"][window])
    out["roll_rate_rms"] = _rms(columns["roll_rate"][window])
    centred = {a: v - v.mean() for a, v in seat.items()}
    out["awz_wk"] = comfort.weighted_rms(centred["az"], dt, "Wk")
    out["awx_wd"] = comfort.weighted_rms(centred["ax"], dt, "Wd")
    out["awy_wd"] = comfort.weighted_rms(centred["ay"], dt, "Wd")
    out["av_vector_sum"] = comfort.vector_sum(out["awx_wd"], out["awy_wd"], out["awz_wk"])
    out["vdv_z"] = comfort.vdv(centred["az"], dt, "Wk")
    out["vdv_x"] = comfort.vdv(centred["ax"], dt, "Wd")
    out["vdv_y"] = comfort.vdv(centred["ay"], dt, "Wd")
    for j, w in enumerate(WHEELS):
        fz = columns[f"Fz_{w}"][window]
        out[f"dlc_{w}"] = float(fz.std() / static_loads[j])
        out[f"fz_min_{w}"] = float(fz.min())
        out[f"lift_off_{w}"] = float(np.mean(fz <= 0.0))
    return out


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


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` via a temporary file and a rename (never half-written)."""
    handle, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def csv_columns(varied: Sequence[str]) -> list[str]:
    """Columns of ``sweep.csv``."""
    return ["speed_kmh", *varied, "status", *MEASURES, "error"]


def _format(value: Any) -> str:
    if isinstance(value, float):
        return "nan" if not math.isfinite(value) else f"{value:.9g}"
    text = str(value)
    return '"' + text.replace('"', "'") + '"' if ("," in text or '"' in text) else text


def write_csv(
    path: Path, points: list[Point], results: dict[str, dict[str, Any]], varied: list[str]
) -> None:
    """``sweep.csv``: one row per finished point, in grid order."""
    lines = [",".join(csv_columns(varied))]
    for point in points:
        result = results.get(point.key)
        if result is None:
            continue
        values = dict(point.values)
        row = [_format(point.speed_kmh), *(_format(values[k]) for k in varied), result["status"]]
        row += [_format(float(result.get(m, math.nan))) for m in MEASURES]
        row.append(_format(result.get("error", "")))
        lines.append(",".join(row))
    write_atomic(path, "\n".join(lines) + "\n")


def read_csv(path: Path) -> list[dict[str, str]]:
    """Rows of a ``sweep.csv`` as dicts of strings."""
    import csv

    with path.open(newline="") as f:
        return list(csv.DictReader(f))


class LocalExecutor:
    """Batches on local processes (``jobs > 1``) or in this process (``jobs == 1``)."""

    def __init__(self, jobs: int) -> None:
        self.jobs = jobs

    def map_unordered(self, fn: Callable, tasks: list[tuple]) -> Iterable[Any]:
        """Yield ``fn(*task)`` results as they finish."""
        if self.jobs <= 1 or len(tasks) <= 1:
            for task in tasks:
                yield fn(*task)
            return
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor, as_completed

        methods = multiprocessing.get_all_start_methods()
        context = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
        with ProcessPoolExecutor(max_workers=self.jobs, mp_context=context) as pool:
            futures = [pool.submit(fn, *task) for task in tasks]
            for future in as_completed(futures):
                yield future.result()


class DaskExecutor:
    """Batches on a Dask distributed cluster at ``scheduler`` (``tcp://HOST:PORT``)."""

    def __init__(self, scheduler: str) -> None:
        try:
            from distributed import Client
        except ImportError:
            raise UserError(
                "--scheduler needs Dask: pip install 'tractor-sim[dask]' (dask[distributed])"
            ) from None
        try:
            self.client = Client(scheduler, timeout="10s")
        except OSError as err:
            raise UserError(f"--scheduler {scheduler}: cannot connect ({err})") from None

    def map_unordered(self, fn: Callable, tasks: list[tuple]) -> Iterable[Any]:
        """Yield ``fn(*task)`` results as they finish on the cluster."""
        from distributed import as_completed

        futures = [self.client.submit(fn, *task, pure=False) for task in tasks]
        for future in as_completed(futures):
            yield future.result()

    def close(self) -> None:
        """Disconnect from the cluster."""
        self.client.close()


@dataclass
class SweepResult:
    """What a sweep produced: its points and their result dicts (by point key)."""

    points: list[Point]
    results: dict[str, dict[str, Any]]
    varied: list[str]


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


def refine_peak(speeds: np.ndarray, values: np.ndarray) -> tuple[float, float] | None:
    """Speed and value of an interior maximum, refined by a parabola through the three points
    around the grid maximum; None if the maximum lies at an end of the range."""
    finite = np.isfinite(values)
    speeds, values = speeds[finite], values[finite]
    if len(values) < 3:
        return None
    i = int(np.argmax(values))
    if i == 0 or i == len(values) - 1:
        return None
    x0, x1, x2 = speeds[i - 1 : i + 2]
    y0, y1, y2 = values[i - 1 : i + 2]
    denominator = (x0 - x1) * (x0 - x2) * (x1 - x2)
    a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / denominator
    b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / denominator
    if a >= 0:
        return float(x1), float(y1)
    vertex = -b / (2 * a)
    vertex = min(max(vertex, x0), x2)
    c = y1 - a * x1 * x1 - b * x1
    return float(vertex), float(a * vertex * vertex + b * vertex + c)


def combinations(result: SweepResult) -> list[tuple[dict[str, Any], list[Point]]]:
    """The varied-value combinations, each with its points in speed order."""
    combos: dict[tuple, list[Point]] = {}
    for point in result.points:
        combos.setdefault(point.values, []).append(point)
    return [
        (dict(values), sorted(pts, key=lambda p: p.speed_kmh)) for values, pts in combos.items()
    ]


def critical_speeds(result: SweepResult) -> list[dict[str, Any]]:
    """Per combination: the critical speed (km/h) and peak value of every measure with an
    interior maximum over speed."""
    out = []
    for values, pts in combinations(result):
        speeds = np.array([p.speed_kmh for p in pts])
        peaks = {}
        for measure in PEAK_MEASURES:
            series = np.array(
                [
                    float(result.results.get(p.key, {}).get(measure, math.nan))
                    if result.results.get(p.key, {}).get("status") == "ok"
                    else math.nan
                    for p in pts
                ]
            )
            peak = refine_peak(speeds, series)
            if peak is not None:
                peaks[measure] = {"critical_speed_kmh": peak[0], "peak": peak[1]}
        out.append({"values": values, "peaks": peaks})
    return out
