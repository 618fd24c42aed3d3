"""Recordings streamed to disk (sims.recording, sims.csv_text) and the measures taken as the run
goes (sims.analysis.metrics.RunMeasures): formats, crash safety, exact decimated comfort."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from sims import recording
from sims.analysis.comfort import weighting_magnitude
from sims.analysis.metrics import RunMeasures, point_metrics, run_summary
from sims.cli import main
from sims.columns import COLUMNS, UNITS
from sims.csv_text import rows_text
from sims.errors import UserError
from sims.recording import IncompleteRunWarning, Recording, open_writer
from sims.scenario import load_scenario

ROOT = Path(__file__).parents[2]


def _leaves(tree: object, prefix: str = "") -> dict[str, float]:
    """The numbers of a nested summary, by dotted key."""
    if isinstance(tree, dict):
        out: dict[str, float] = {}
        for key, value in tree.items():
            out.update(_leaves(value, f"{prefix}{key}."))
        return out
    if isinstance(tree, int | float) and not isinstance(tree, bool):
        return {prefix[:-1]: float(tree)}
    return {}


# ------------------------------------------------------------------- the CSV text
def test_csv_text_prints_what_printf_prints() -> None:
    rng = np.random.default_rng(3)
    values = np.concatenate(
        [
            rng.standard_normal(20000) * 10.0 ** rng.uniform(-300, 300, 20000),
            rng.standard_normal(20000) * 10.0 ** rng.uniform(-6, 10, 20000),
            np.round(rng.standard_normal(5000), 3),
            [0.0, -0.0, np.nan, np.inf, -np.inf, 1e9, 999999999.5, 9.9999999996, 1e-5, 1e-4],
            [123456789.0, 1234567890.0, 5e-324, 1.7976931348623157e308, 100.0, -3.25e-7, 0.5, 1e8],
        ]
    )
    lines = rows_text(values.reshape(-1, 6)).decode().splitlines()
    printed = [",".join(f"{v:.9g}" for v in row) for row in values.reshape(-1, 6)]
    assert lines == printed


# --------------------------------------------------------------- formats and units
@pytest.fixture(scope="module")
def recorded(tmp_path_factory) -> tuple[Recording, Path, Path]:
    """A 3 s runout kept in memory and streamed to CSV and Parquet in the same run."""
    folder = tmp_path_factory.mktemp("formats")
    scenario = load_scenario("runout", ["duration_s=3"])
    sim = scenario.build()
    csv_path, parquet_path = folder / "timeseries.csv", folder / "timeseries.parquet"
    writers = [open_writer(p, COLUMNS, UNITS) for p in (csv_path, parquet_path)]
    kept = sim.run(scenario.duration, sinks=writers)
    for writer in writers:
        writer.close()
    (folder / "summary.json").write_text("{}")
    return kept, csv_path, parquet_path


def test_csv_and_parquet_hold_the_recorded_values(recorded) -> None:
    kept, csv_path, parquet_path = recorded
    csv, parquet = Recording.load(csv_path), Recording.load(parquet_path)
    assert csv.columns == parquet.columns == COLUMNS
    assert len(kept) == len(csv) == len(parquet) == 1500
    assert np.array_equal(parquet.data, kept.data)  # bitwise
    np.testing.assert_allclose(csv.data, kept.data, rtol=5e-9, atol=1e-300)
    assert csv.complete and parquet.complete


def test_parquet_metadata_gives_every_column_its_unit(recorded) -> None:
    _, _, parquet_path = recorded
    import pyarrow.parquet as pq

    schema = pq.read_schema(parquet_path)
    units = {f.name: f.metadata[b"unit"].decode() for f in schema}
    assert set(units) == set(COLUMNS)
    assert units["t"] == "s" and units["seat_az"] == "m/s^2" and units["Fz_rl"] == "N"
    assert units["slip_rl"] == "" and units["omega_fl"] == "rad/s"
    assert Recording.load(parquet_path).units == units


def test_the_file_name_or_the_format_argument_chooses_the_format(tmp_path: Path) -> None:
    rows = np.arange(6.0).reshape(3, 2)
    with open_writer(tmp_path / "a.parquet", ("t", "x")) as w:
        w.write(rows)
    with open_writer(tmp_path / "b.data", ("t", "x"), format="parquet") as w:
        w.write(rows)
    assert (tmp_path / "a.parquet").read_bytes()[:4] == b"PAR1"
    assert (tmp_path / "b.data").read_bytes()[:4] == b"PAR1"
    with open_writer(tmp_path / "c.csv", ("t", "x")) as w:
        w.write(rows)
    assert (tmp_path / "c.csv").read_text() == "t,x\n0,1\n2,3\n4,5\n"
    with pytest.raises(UserError, match="allowed csv, parquet"):
        open_writer(tmp_path / "d", ("t",), format="xlsx")


def test_to_pandas_where_pandas_is_installed(recorded) -> None:
    kept, csv_path, _ = recorded
    try:
        import pandas  # noqa: F401
    except ImportError:
        with pytest.raises(UserError, match="pandas"):
            Recording.load(csv_path).to_pandas()
        return
    frame = Recording.load(csv_path).to_pandas()
    assert list(frame.columns) == list(COLUMNS) and len(frame) == len(kept)


@pytest.mark.parametrize("kind", ["csv", "parquet"])
def test_a_background_writer_writes_the_same_file_as_one_in_the_caller(tmp_path, kind) -> None:
    """Chunks of a run formatted on the writer's thread (``tractor-sim run`` where a core is
    spare) give the bytes the caller's own writing gives, chunk order kept."""
    scenario = load_scenario("runout", ["duration_s=3"])
    paths = []
    for background in (False, True):
        sim = scenario.build()
        path = tmp_path / f"{background}" / f"timeseries.{kind}"
        with open_writer(path, COLUMNS, UNITS, background=background) as writer:
            sim.run(scenario.duration, sinks=[writer], keep=False, chunk=0.25)
        paths.append(path)
    assert writer.rows == 1500
    assert paths[0].read_bytes() == paths[1].read_bytes()


# ------------------------------------------- Parquet written aside as the run goes
def _chunks(n: int, rows: int = 300, columns: int = 3) -> list[np.ndarray]:
    rng = np.random.default_rng(7)
    return [rng.normal(size=(rows, columns)) for _ in range(n)]


def _stream(path: Path, chunks: list[np.ndarray], background: bool = False):
    writer = open_writer(path, ("t", "x", "y"), {"t": "s"}, background=background)
    for rows in chunks:
        writer.write(rows)
    return writer


def test_parquet_is_written_aside_a_row_group_at_a_time_and_equals_the_converted_stream(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """While the rows stream, the Parquet file grows aside, a row group at a time; published,
    it is byte for byte the file a conversion of the partial stream at the end gives (the
    path taken where there is no file aside), and nothing else is left beside it."""
    monkeypatch.setattr(recording, "ROW_GROUP_ROWS", 1000)
    chunks = _chunks(12)  # 3600 rows: three row groups of 1200, and no rest
    aside_path = tmp_path / "aside" / "timeseries.parquet"
    writer = _stream(aside_path, chunks[:4])
    building = recording.building_path(aside_path)
    group = 1200 * 3 * 8  # bytes of the values of one row group (random: they do not shrink)
    first = building.stat().st_size
    assert group < first < 1.5 * group  # the first row group is on disk, not the footer yet
    for rows in chunks[4:8]:
        writer.write(rows)
    assert group < building.stat().st_size - first < 1.5 * group  # and the second
    for rows in chunks[8:]:
        writer.write(rows)
    writer.close()
    converted_path = tmp_path / "converted" / "timeseries.parquet"
    writer = _stream(converted_path, chunks)
    writer.finish()
    recording.building_path(converted_path).unlink()  # as where the aside was dropped
    writer.publish()
    assert aside_path.read_bytes() == converted_path.read_bytes()
    for folder in (aside_path.parent, converted_path.parent):
        assert [p.name for p in folder.iterdir()] == ["timeseries.parquet"]
    import pyarrow.parquet as pq

    assert pq.ParquetFile(aside_path).metadata.num_row_groups == 3
    rec = Recording.load(aside_path)
    np.testing.assert_array_equal(rec.data[:, 0, :], np.concatenate(chunks))
    assert rec.units["t"] == "s"


def test_a_write_interrupted_between_the_two_parquet_streams_publishes_the_stream(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Ctrl-C after a batch reached the partial stream but not the file aside: the two differ,
    so the file aside is dropped and the published file is the stream's, that batch too."""
    path = tmp_path / "timeseries.parquet"
    writer = _stream(path, _chunks(2))
    add = recording._RowGroups.add

    def interrupted(self: object, batch: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(recording._RowGroups, "add", interrupted)
    with pytest.raises(KeyboardInterrupt):
        writer.write(np.full((5, 3), 9.0))
    monkeypatch.setattr(recording._RowGroups, "add", add)
    writer.finish()
    assert not recording.building_path(path).exists()
    writer.publish()
    rec = Recording.load(path)
    assert len(rec) == 605 and rec.data[-1, 0, 0] == 9.0


def test_a_killed_parquet_run_s_file_aside_goes_with_the_next_run_and_an_error_leaves_none(
    tmp_path: Path,
) -> None:
    """A killed run leaves its file aside (hidden, beside the partial stream): the next writer
    of that path removes it, and ``tractor-sim run`` counts it among the recording's names. A
    writer left with an error keeps only the partial stream, which reads back."""
    path = tmp_path / "timeseries.parquet"
    building = recording.building_path(path)
    assert building.name.startswith(".") and building.name in recording.recording_names()
    killed = _stream(path, _chunks(1))
    assert building.exists()
    killed._file.close()  # as a kill: nothing finished
    with pytest.raises(RuntimeError), _stream(path, _chunks(2)):
        assert building.exists()  # this writer's own
        raise RuntimeError("the run failed")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["timeseries.parquet.partial"]
    with pytest.warns(IncompleteRunWarning):
        assert len(Recording.load(path)) == 600


# ------------------------------------------------------------------ crash safety
def test_a_run_that_did_not_finish_says_so(tmp_path: Path) -> None:
    writer = open_writer(tmp_path / "timeseries.csv", ("t", "x"))
    writer.write(np.ones((4, 2)))  # not closed: only the partial file
    with pytest.warns(IncompleteRunWarning, match="did not finish"):
        rec = Recording.load(tmp_path / "timeseries.csv")
    assert not rec.complete and len(rec) == 4
    writer.close()
    (tmp_path / "summary.json").write_text('{"completed": true}')
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rec = Recording.load(tmp_path / "timeseries.csv")
    assert rec.complete and rec.summary == {"completed": True}


def test_a_ctrl_c_as_a_chunk_goes_to_the_writer_thread_counts_what_the_file_holds(
    tmp_path: Path,
) -> None:
    """Ctrl-C lands in the caller just after a chunk was handed to the background writer:
    the chunk still reaches the file, and the count (the summary's ``rows``) says so."""
    writer = open_writer(tmp_path / "timeseries.csv", ("t", "x"), background=True)
    writer.write(np.zeros((3, 2)))
    hand_over = writer._worker.submit

    def interrupted(*args: object) -> None:
        hand_over(*args)
        raise KeyboardInterrupt

    writer._worker.submit = interrupted
    with pytest.raises(KeyboardInterrupt):
        writer.write(np.ones((4, 2)))
    writer.finish()
    with pytest.warns(IncompleteRunWarning):
        rec = Recording.load(tmp_path / "timeseries.csv")
    assert len(rec) == writer.rows == 7


def test_torn_files_read_up_to_their_last_finished_chunk(tmp_path: Path) -> None:
    """A kill while a chunk is written leaves a torn end: the rows before it still read."""
    csv = open_writer(tmp_path / "timeseries.csv", ("t", "x"))
    parquet = open_writer(tmp_path / "p" / "timeseries.parquet", ("t", "x"), background=True)
    for k in range(3):
        for w in (csv, parquet):
            w.write(np.full((5, 2), float(k)))
    parquet._wait()  # the background writer's last chunk is on disk
    # No close (the process was killed): a torn line / a torn Arrow message at the end.
    csv._file.write(b"3,0.12")
    csv._file.flush()
    parquet._file.write(b"\xff\xff\xff\xff\x10\x00")
    parquet._file.flush()
    assert not (tmp_path / "p" / "timeseries.parquet").exists()
    with pytest.warns(IncompleteRunWarning):
        from_csv = Recording.load(tmp_path / "timeseries.csv")
    with pytest.warns(IncompleteRunWarning, match="partial"):
        from_parquet = Recording.load(tmp_path / "p" / "timeseries.parquet")
    for rec in (from_csv, from_parquet):
        assert len(rec) == 15 and rec.data[-1, 0, 0] == 2.0


#: A long run streaming its recording as ``tractor-sim run`` does, printing the simulated time
#: after each chunk (once the sinks have it).
KILLED_RUN = """
import sys
from sims.columns import COLUMNS, UNITS
from sims.recording import open_writer
from sims.scenario import load_scenario
scenario = load_scenario("runout", ["duration_s=600"])
sim = scenario.build()
writer = open_writer(sys.argv[1], COLUMNS, UNITS)
sim.run(600.0, sinks=[writer], keep=False, progress=lambda done, total: print(done, flush=True))
"""


def test_a_killed_run_leaves_a_readable_file_with_all_but_the_last_second(tmp_path) -> None:
    """SIGKILL once the run reports 30 s simulated: the file holds at least the first 29 s."""
    path = tmp_path / "timeseries.csv"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    process = subprocess.Popen(
        [sys.executable, "-c", KILLED_RUN, str(path)], stdout=subprocess.PIPE, env=env
    )
    simulated = 0.0
    try:
        for line in process.stdout:
            simulated = float(line)
            if simulated >= 30.0:
                break
    finally:
        process.send_signal(signal.SIGKILL)
        process.wait()
    assert simulated >= 30.0
    with pytest.warns(IncompleteRunWarning):
        rec = Recording.load(path)
    t = rec.tractor(0)["t"]
    assert t[-1] >= 29.0
    assert np.all(np.diff(t) > 0) and np.all(np.isfinite(rec.data))


# --------------------------------------------------------- measures at full rate
def test_decimated_recordings_give_the_full_rate_measures() -> None:
    """The run's measures are taken at full rate as it goes: recording every 100th step
    (or 1000th) changes none of them; after the run, a full-rate recording gives the same."""
    scenario = load_scenario("runout", ["duration_s=6", "settle_s=2"])
    sim = scenario.build()
    full = sim.run(scenario.duration)
    offline = _leaves(run_summary(sim, full, scenario.settle))
    assert "iso2631.awz_wk" in offline
    for every in (100, 1000):
        sim = scenario.build()
        measures = RunMeasures(scenario.settle, sim.dt, sim.static_wheel_loads())
        kept = sim.run(scenario.duration, record_every=every, sinks=[measures])
        assert len(kept) == 3000 // every
        streamed = _leaves(measures.summary(sim))
        assert streamed.keys() == offline.keys()
        for key, value in offline.items():
            assert streamed[key] == pytest.approx(value, rel=1e-9, abs=1e-12), key


@pytest.mark.parametrize("every", [100, 1000])
def test_run_with_record_every_writes_exact_comfort_figures(tmp_path, every: int) -> None:
    import json

    assert main(["run", "runout", "--duration-s", "4", "--no-plots", "--out", str(tmp_path)]) == 0
    full = json.loads((tmp_path / "summary.json").read_text())
    out = tmp_path / "sparse"
    args = ["run", "runout", "--duration-s", "4", "--no-plots", "--out", str(out)]
    assert main([*args, "--set", f"record_every={every}"]) == 0
    sparse = json.loads((out / "summary.json").read_text())
    assert sparse["iso2631"] == full["iso2631"]
    assert sparse["rows"] == 2000 // every


def test_a_sines_weighted_rms_does_not_depend_on_where_the_window_starts() -> None:
    """ISO 2631: the filters run over the whole record, the window after the settling time:
    the 0.4 Hz high-pass's start-up transient stays out of the evaluated period."""
    dt, f, amplitude = 0.002, 4.0, 1.5
    t = np.arange(1, int(20.0 / dt) + 1) * dt
    columns = {name: np.zeros_like(t) for name in COLUMNS}
    columns["t"] = t
    columns["seat_az"] = amplitude * np.sin(2 * np.pi * f * t)
    columns["seat_ax"] = amplitude * np.sin(2 * np.pi * f * t)
    static = np.ones(4)
    expected_z = amplitude * weighting_magnitude("Wk", f) / math.sqrt(2.0)
    expected_x = amplitude * weighting_magnitude("Wd", f) / math.sqrt(2.0)
    for settle in (2.0, 4.5, 7.5, 10.0):  # whole periods in every window
        measures = point_metrics(columns, static, settle)
        assert measures["awz_wk"] == pytest.approx(expected_z, rel=0.005)
        assert measures["awx_wd"] == pytest.approx(expected_x, rel=0.005)
    first, last = point_metrics(columns, static, 2.0), point_metrics(columns, static, 10.0)
    assert first["awz_wk"] == pytest.approx(last["awz_wk"], rel=2e-4)
    assert first["awx_wd"] == pytest.approx(last["awx_wd"], rel=2e-4)


# ---------------------------------------------------------------- long-run plots
def test_long_runs_are_drawn_as_an_envelope_per_pixel_column() -> None:
    from sims.viz.run_plot import PIXEL_COLUMNS, RunPlotSink, Series

    n = 50 * PIXEL_COLUMNS
    t = np.arange(1, n + 1) * 0.002
    rng = np.random.default_rng(0)
    columns = {name: rng.standard_normal(n) for name in COLUMNS}
    columns["t"] = t
    series = Series.of(columns)
    assert series.envelope and len(series.t) == PIXEL_COLUMNS
    assert series.low["seat_az"].min() == columns["seat_az"].min()
    assert series.high["Fz_rl"].max() == columns["Fz_rl"].max()
    # The same envelope gathered chunk by chunk while a run goes.
    sink = RunPlotSink(duration=t[-1])
    rows = np.column_stack([columns[c] for c in COLUMNS])[:, None, :]
    for start in range(0, n, 500):
        sink.chunk(rows[start : start + 500], rows[start : start + 500])
    gathered = sink.series()
    assert gathered.envelope and len(gathered.t) <= PIXEL_COLUMNS
    assert gathered.low["seat_az"].min() == columns["seat_az"].min()
    assert gathered.high["seat_az"].max() == columns["seat_az"].max()
    short = Series.of({k: v[:1000] for k, v in columns.items()})
    assert not short.envelope and len(short.t) == 1000
