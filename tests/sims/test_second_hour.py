"""A user's second hour (issue 22): ``make demo`` twice, the first run's compilation said and
kept out of the time left, folders that do not collide, no silent wrong results, outputs
checked before the work, messages that blame the right place. One test per numbered item."""

from __future__ import annotations

import csv
import json
import os
import re
import shlex
import stat
import subprocess
import sys
from pathlib import Path

import pytest
from test_first_hour import _error_line

from hohenheim import ParameterError, load_tyre
from sims.cli import main
from sims.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
TYRE_FILE = ROOT / "hohenheim" / "tyres" / "520-70R38.toml"


# --- 1. make demo runs twice in a row -----------------------------------------------------------


def test_the_demo_sweep_steps_run_twice_into_the_same_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture
) -> None:
    """The demo's two sweep steps (the only steps that keep a folder against a second run)
    with their grids cut to two points each, run twice in a row into one output root."""
    from sims.cli import demo

    monkeypatch.setattr(demo, "RUNOUT_SPEEDS_KMH", "38,42")
    monkeypatch.setattr(
        demo, "RUNOUT_SWEEP_OPTIONS", ["--settle-s", "0.3", "--window-s", "1.1", "--no-modes"]
    )
    monkeypatch.setattr(demo, "PRESSURES_BAR", (1.2,))
    monkeypatch.setattr(demo, "PRESSURE_SPEEDS_KMH", "38:42:4")
    monkeypatch.setattr(demo, "PRESSURE_OVERRIDES", ["duration_s=1.5", "settle_s=0.3"])
    argv = ["--out", str(tmp_path), "--only", "sweep", "--only", "pressure"]
    for attempt in (1, 2):
        assert demo.main(argv) == 0, (attempt, capsys.readouterr().err)
    assert (tmp_path / "pressure" / "summary.json").exists()
    assert len(list((tmp_path / "pressure" / "sweep" / "points").glob("*.json"))) == 2


# --- 2. compilation: said whenever it happens, kept out of the time left, ahead in one step ------


def test_every_burst_of_compiling_is_said_and_kept_out_of_the_time_left(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture
) -> None:
    import io
    import time

    from numba.core import event

    from sims.cli import progress

    progress.announce_compilation()
    capsys.readouterr()
    monkeypatch.setattr(progress, "BURST_GAP_S", 0.0)
    stream = io.StringIO()
    bar = progress.Progress("run", unit="s simulated", stream=stream, interval=0.0)
    for _ in range(2):  # two bursts, e.g. the rig step's and the tractor step's
        with event.trigger_event("numba:compile", data={}):
            bar(0.0, 20.0)  # a progress line while compiling
            time.sleep(0.3)
        time.sleep(0.01)
    assert capsys.readouterr().err.count(progress.COMPILING) == 2
    during = stream.getvalue().splitlines()
    assert during and all("compiling, time left after" in line for line in during)
    time.sleep(0.05)
    bar(10.0, 20.0)  # half done after >= 0.65 s wall, of which >= 0.6 s compiling
    last = stream.getvalue().splitlines()[-1]
    assert "of it compiling" not in last  # under a second of it
    left = re.search(r", (\d+) s left$", last)
    assert left is not None, last
    assert int(left.group(1)) == 0  # the work (not the compile) took well under a second


def test_compile_ahead_leaves_nothing_to_compile_for_the_demo_steps(tmp_path: Path) -> None:
    """After the demo's first step, its rig, fit and tractor steps and a terrain with relief
    compile nothing more."""
    import math

    from numba.core import event

    from hohenheim import rig
    from sims.analysis.compile_ahead import compile_ahead
    from sims.cli.demo import STEPS

    assert STEPS[0].name == "compile"
    compile_ahead()
    compiled: list[str] = []

    class Count(event.Listener):
        def on_start(self, evt: event.Event) -> None:
            compiled.append(str(evt.data.get("dispatcher")))

        def on_end(self, evt: event.Event) -> None:
            pass

    listener = Count()
    event.register("numba:compile", listener)
    try:
        tyre = load_tyre("520-70R38")
        inputs = rig.steer_ramp(tyre, 0.5, math.radians(5), math.radians(1), 20e3, 0.002, 0.02)
        rig.run(tyre, inputs)
        rig.replay_forces([tyre, tyre.with_values(**{"damping.lateral": 2000.0})], inputs)
        out = tmp_path / "run"
        assert main(["run", "runout", "--duration-s", "0.05", "--no-plots", "--out", str(out)]) == 0
        # A terrain with relief (the configurations step's): its contact grid is ready too.
        load_scenario("rough-road", ["duration_s=0.01", "settle_s=0"]).build()
    finally:
        event.unregister("numba:compile", listener)
    assert compiled == []


# --- 3. the demo and the README's examples write to folders apart ---------------------------------


def _readme_outputs() -> list[tuple[str, str]]:
    from test_readme import COMMANDS

    outputs = []
    for command in COMMANDS:
        argv = shlex.split(command)
        if "--out" in argv:
            outputs.append((argv[argv.index("--out") + 1], command))
    return outputs


def test_the_demo_and_the_readme_examples_write_to_folders_apart() -> None:
    from sims.cli.demo import DEFAULT_OUT, STEPS

    makefile = (ROOT / "Makefile").read_text()
    assert f"-m sims.cli.demo --out {DEFAULT_OUT}\n" in makefile
    demo_root = Path(DEFAULT_OUT)
    demo_folders = {demo_root / s.name for s in STEPS}
    seen: dict[Path, str] = {}
    for out, command in _readme_outputs():
        path = Path(out)
        assert demo_root not in path.parents and path != demo_root, command
        assert not any(f in path.parents or f == path for f in demo_folders), command
        if path in seen:  # the same folder twice only to resume the sweep there
            assert "--resume" in command, (command, seen[path])
        seen[path] = command


# --- 4. the same --vary key twice -----------------------------------------------------------------


def test_the_same_vary_key_twice_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    argv = ["sweep", "runout", "--speeds-kmh", "40", "--out", str(tmp_path / "s")]
    argv += ["--vary", "tyres.rear.runout_mm=1,2", "--vary", "tyres.rear.runout_mm=3"]
    assert main(argv) == 2
    line = _error_line(capsys)
    assert "--vary tyres.rear.runout_mm" in line and "twice" in line
    assert not (tmp_path / "s" / "points").exists()


# --- 7. an operating point outside the file's own tables ------------------------------------------


def test_an_operating_point_outside_the_files_tables_is_refused(tmp_path: Path) -> None:
    text = TYRE_FILE.read_text(encoding="utf-8")
    shipped = load_tyre("520-70R38")
    low, high = shipped.pressure_range()
    assert low < shipped.nominal_pressure < high and high < 3.0e5
    changed = re.sub(
        r"(\[operating_point\][^\[]*?pressure_pa\s*=\s*)[^\n#]+", r"\g<1>3.0e5 ", text, count=1
    )
    assert changed != text
    path = tmp_path / "high.toml"
    path.write_text(changed, encoding="utf-8")
    with pytest.raises(ParameterError) as err:
        load_tyre(str(path))
    message = str(err.value)
    assert str(path) in message and "[operating_point] pressure_pa = 300000" in message
    assert f"allowed {low:g} to {high:g} Pa" in message


# --- 9. a run shorter than its settling time ------------------------------------------------------


def test_a_run_shorter_than_settle_says_it_measured_the_whole_run(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    argv = ["run", "runout", "--set", "settle_s=5", "--duration-s", "0.2", "--no-plots"]
    assert main([*argv, "--out", str(tmp_path / "short")]) == 0
    assert "measured over the whole run" in capsys.readouterr().out
    summary = json.loads((tmp_path / "short" / "summary.json").read_text())
    assert summary["analysis_from_s"] == 0.0
    argv = ["run", "runout", "--set", "settle_s=0.1", "--duration-s", "0.2", "--no-plots"]
    assert main([*argv, "--out", str(tmp_path / "long")]) == 0
    assert "whole run" not in capsys.readouterr().out
    assert json.loads((tmp_path / "long" / "summary.json").read_text())["analysis_from_s"] == 0.1


@pytest.mark.parametrize(
    ("options", "named"),
    [
        (["--settle-s", "100", "--set", "duration_s=6"], "--settle-s = 100 s"),
        (["--set", "duration_s=3", "--set", "settle_s=5"], "settle_s = 5 s"),
    ],
)
def test_a_sweep_without_an_analysis_window_is_refused(
    options: list[str], named: str, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    argv = ["sweep", "runout", "--speeds-kmh", "40", "--out", str(tmp_path / "s"), *options]
    assert main(argv) == 2
    line = _error_line(capsys)
    assert named in line and "--window-s" in line


# --- 10. the rig records its pressure, and the fit reads it ---------------------------------------


def test_the_rig_records_its_pressure_and_the_fit_reads_it(tmp_path: Path) -> None:
    from hohenheim.fit import read_measurement

    out = tmp_path / "ramp"
    argv = ["rig", "steer-ramp", "--pressure-bar", "0.9", "--final-angle-deg", "1"]
    assert main([*argv, "--steer-rate-deg-s", "10", "--hold-s", "0.05", "--out", str(out)]) == 0
    with open(out / "timeseries.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert {float(r["pressure"]) for r in rows} == {0.9e5}
    assert json.loads((out / "summary.json").read_text())["pressure_pa"] == 0.9e5
    assert read_measurement(out / "timeseries.csv").pressure == 0.9e5


# --- 13. outputs checked before any work ----------------------------------------------------------


@pytest.mark.parametrize("command", ["run", "sweep", "fit", "rig", "modes"])
def test_an_output_that_is_a_file_is_named_before_any_work(
    command: str, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    afile = tmp_path / "afile"
    afile.write_text("")
    argv = {
        "run": ["run", "runout"],
        "sweep": ["sweep", "runout", "--speeds-kmh", "40"],
        "fit": ["fit", str(ROOT / "examples" / "my-measurement.csv"), "--params", "c1y"],
        "rig": ["rig", "steer-ramp"],
        "modes": ["modes", "runout"],
    }[command]
    assert main([*argv, "--out", str(afile)]) == 2
    assert _error_line(
        capsys
    ) == f"tractor-sim: error: --out {afile}: is a file, not a folder; " + ("give a folder name")


def test_an_empty_output_folder_is_refused(capsys: pytest.CaptureFixture) -> None:
    assert main(["run", "runout", "--out", ""]) == 2
    assert "--out: empty; give a folder name" in capsys.readouterr().err


# --- 14. sweep files with the permissions of any other file ---------------------------------------


def test_atomic_files_take_the_umask(tmp_path: Path) -> None:
    from sims.analysis.sweep_files import write_atomic

    old = os.umask(0o022)
    try:
        write_atomic(tmp_path / "sweep.json", "{}\n")
        (tmp_path / "plain.json").write_text("{}\n")
    finally:
        os.umask(old)
    mode = stat.S_IMODE((tmp_path / "sweep.json").stat().st_mode)
    assert mode == stat.S_IMODE((tmp_path / "plain.json").stat().st_mode) == 0o644


# --- 15. an unknown tractor among the --vary values -----------------------------------------------


def test_an_unknown_tractor_in_vary_is_an_error_up_front(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    argv = ["sweep", "runout", "--speeds-kmh", "40", "--out", str(tmp_path / "s")]
    assert main([*argv, "--vary", "tractor=standard,plow"]) == 2
    assert "plow" in _error_line(capsys)
    assert not (tmp_path / "s" / "points").exists()


# --- 18. the run's first line, the version at once, the key table's width -------------------------


def test_the_first_line_names_the_tractor_and_the_pressures() -> None:
    from sims.scenario import load_scenario

    scenario = load_scenario("runout", ["tractor=plough", "tyres.rear.pressure_bar=0.9"])
    front = load_tyre(scenario["tyres.front.file"]).nominal_pressure / 1e5
    plan = scenario.plan()
    assert "tractor plough" in plan
    assert f"tyres {front:g} bar front, 0.9 bar rear" in plan


def test_version_answers_without_importing_the_commands() -> None:
    script = (
        "import sys; from sims.cli import main; main(['--version']); print(sorted(sys.modules))"
    )
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=60, cwd=ROOT
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("tractor-sim ")
    loaded = done.stdout.splitlines()[-1]
    for heavy in ("'numba'", "'numpy'", "'mujoco'", "'hohenheim'"):
        assert heavy not in loaded, heavy


def test_the_key_table_fits_100_columns(capsys: pytest.CaptureFixture) -> None:
    from sims.cli.keys import TABLE_WIDTH

    assert main(["keys"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert max(len(line) for line in lines) <= TABLE_WIDTH == 100


# --- 5. a positive parameter's interval never crosses zero; an estimate at its bound is flagged ---


def test_the_interval_of_a_positive_parameter_is_that_of_its_logarithm() -> None:
    import numpy as np
    from scipy import stats

    from hohenheim.fit.statistics import uncertainty

    rng = np.random.default_rng(3)
    jacobian = rng.standard_normal((40, 2))
    residuals = rng.standard_normal(40)
    estimate = np.array([1e-3, 5.0])
    slopes = np.array([1.0, 1.0])  # standard errors about 0.16: above half of 1e-3
    linear = uncertainty(residuals, jacobian, estimate, slopes)
    assert linear.low[0] < 0.0  # the linear interval: negative damping
    logged = uncertainty(residuals, jacobian, estimate, slopes, np.array([True, False]))
    t = float(stats.t.ppf(0.975, logged.dof))
    assert logged.low[0] > 0.0
    assert np.log(logged.high[0] / estimate[0]) == pytest.approx(
        t * logged.std_error[0] / estimate[0]
    )
    assert logged.low[0] * logged.high[0] == pytest.approx(estimate[0] ** 2)
    assert (logged.low[1], logged.high[1]) == (linear.low[1], linear.high[1])  # not positive


def test_an_estimate_at_its_bound_is_flagged() -> None:
    """The truth of d_y at its lower bound: the estimate ends there or so near that its
    interval reaches it; flagged, with a warning."""
    import math

    from hohenheim import rig
    from hohenheim.fit import fit
    from hohenheim.fit.measurement import Measurement
    from hohenheim.params import SCHEMA as TYRE_SCHEMA

    low = TYRE_SCHEMA["damping"]["lateral"].low
    truth = load_tyre("520-70R38").with_values(**{"damping.lateral": low})
    inputs = rig.steer_ramp(truth, 2 / 3.6, math.radians(10), math.radians(8), 20e3, 0.004, 0.4)
    forces = rig.run(truth, inputs)
    channels = {c: forces[c] for c in ("F_x", "F_y")}
    data = [Measurement(Path("ramp.csv"), "horizontal", inputs.t, channels, inputs=inputs)]
    start = {"damping.lateral": 1500.0}
    result = fit(data, truth.with_values(**start), params=["d_y", "c1y"])
    (d_y,) = [e for e in result.estimates if e.name == "damping.lateral"]
    assert d_y.on_bound
    assert d_y.low > 0.0
    assert any(w.startswith("d_y (damping.lateral): ended on a bound") for w in result.warnings)


# --- 6. grossly wrong data: out of the rig's ranges, a standing wheel, a misfit -------------------


def _measurement_file(path: Path, rows: list[tuple[float, ...]]) -> Path:
    lines = ["t,v_x,v_y,omega,F_z,F_y"] + [",".join(f"{v:g}" for v in row) for row in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_data_beyond_the_rigs_ranges_or_at_standstill_are_refused(tmp_path: Path) -> None:
    from hohenheim import rig
    from hohenheim.fit import read_measurement

    moving = [(0.01 * i, 0.5, -0.02, 0.6, 20e3, 100.0 * i) for i in range(60)]
    assert read_measurement(_measurement_file(tmp_path / "ok.csv", moving)).samples == 60
    heavy = [(t, vx, vy, om, 5e6, fy) for t, vx, vy, om, _, fy in moving]
    with pytest.raises(ParameterError) as err:
        read_measurement(_measurement_file(tmp_path / "heavy.csv", heavy))
    assert "row 2, column F_z = 5e+06 N is out of range" in str(err.value)
    assert f"allowed 0 to {rig.MAX_WHEEL_LOAD:.4g} N" in str(err.value)
    standing = [(t, 0.0, 0.0, 0.0, 20e3, 8.7e3) for t, *_ in moving]
    with pytest.raises(ParameterError) as err:
        read_measurement(_measurement_file(tmp_path / "standing.csv", standing))
    assert "stands still in every row" in str(err.value)


def test_a_fit_far_above_the_noise_is_warned_about() -> None:
    from types import SimpleNamespace

    from hohenheim.fit.solve import MISFIT_NOISE, _misfits

    def channel(rms: float) -> SimpleNamespace:
        return SimpleNamespace(name="F_y", rms=rms, noise=0.00027, range=9000.0)

    good = SimpleNamespace(name="a.csv", channels=[channel(0.00027)])
    bad = SimpleNamespace(name="b.csv", channels=[channel(0.104 * 9000.0)])
    assert _misfits([good]) == []
    (warning,) = _misfits([good, bad])
    assert warning.startswith("b.csv F_y: the fit misses the data")
    assert "10.4 % of its range" in warning and MISFIT_NOISE * 0.00027 < 0.104 * 9000


# --- 8. a modal prediction per combination, labelled, or none -------------------------------------


def _resonance(values: list[float], key: str) -> tuple:
    from sims.analysis.grid import SweepResult, grid
    from sims.analysis.peaks import critical_speeds

    points = grid([float(v) for v in range(30, 52, 2)], [(key, values)])
    results = {}
    for p in points:
        centre = 36.0 + 3 * (dict(p.values)[key] if key.endswith("bar") else 0)
        value = 1.0 / abs(1 - (p.speed_kmh / centre) ** 2 + 0.2j * p.speed_kmh / centre)
        results[p.key] = {"status": "ok", "seat_az_rms": value, "dlc_rl": value}
    result = SweepResult(points, results, [key])
    return result, critical_speeds(result)


def test_a_varied_pressure_gets_a_labelled_prediction_per_combination() -> None:
    import matplotlib.pyplot as plt

    from sims.cli.sweep import changes_modes
    from sims.viz.sweep_plot import resonance_figure

    key = "tyres.rear.pressure_bar"
    assert changes_modes(key) and changes_modes("tractor")
    assert not changes_modes("tyres.rear.runout_mm")
    result, peaks = _resonance([0.8, 1.2, 1.6], key)
    for entry, bounce in zip(peaks, (38.3, 41.7, 44.3), strict=True):
        entry["predicted_critical_speeds_kmh"] = {"rear": {"bounce": bounce}}
    fig = resonance_figure(result, peaks, None, "test", 40.0)
    try:
        modal = next(leg for leg in fig.legends if "modal prediction" in leg.get_title().get_text())
        labels = [t.get_text() for t in modal.get_texts()]
        assert "[pressure_bar=0.8] rear bounce 38.3 km/h" in labels
        assert "[pressure_bar=1.6] rear bounce 44.3 km/h" in labels
        drawn = sorted(
            round(line.get_xdata()[0], 1)
            for line in fig.axes[0].lines
            if len(line.get_xdata()) == 2 and line.get_xdata()[0] == line.get_xdata()[1]
        )
        assert drawn == [38.3, 41.7, 44.3]
    finally:
        plt.close(fig)
    fig = resonance_figure(*_resonance([0.8, 1.2], key), None, "none", 40.0)
    try:
        assert all("lines" not in leg.get_title().get_text() for leg in fig.legends)
    finally:
        plt.close(fig)


def test_the_resonance_plot_is_titled_with_the_sweep_it_shows() -> None:
    """The figure's title names the sweep (the legend's heading once overwrote it)."""
    import matplotlib.pyplot as plt

    from sims.viz.sweep_plot import resonance_figure

    result, peaks = _resonance([1.2], "tyres.rear.pressure_bar")
    predicted = {"rear": {"bounce": 40.0}}
    fig = resonance_figure(result, peaks, predicted, "runout (speed_kmh=30)", 40.0)
    try:
        assert fig.get_suptitle() == "runout (speed_kmh=30): resonance"
    finally:
        plt.close(fig)


# --- 16. errors that blame the right place --------------------------------------------------------


def test_errors_name_the_option_or_the_override_that_is_wrong(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    moving = [(0.01 * i, 0.5, -0.02, 0.6, 20e3, 100.0 * i) for i in range(60)]
    data = str(_measurement_file(tmp_path / "ramp.csv", moving))
    broken = tmp_path / "broken.toml"
    broken.write_text('name = "x"\n')
    out = ["--out", str(tmp_path / "o")]
    cases = [
        (["fit", data, "--params", "c1y", "--start", "c1y=-5", *out], "--start c1y=-5: "),
        (["fit", "--predict", str(broken), data, *out], f"--predict {broken}: missing table"),
        (["sweep", "runout", "--vary", "tyre.rear.runout_mm=1,2", *out], "--vary tyre.rear"),
        (
            ["run", "runout", "--set", "tyres.rear.pressure_programme_bar=[[1, 5]]", *out],
            "runout.toml (override): tyres.rear.pressure_programme_bar = 5 bar",
        ),
        (
            ["run", "runout", "--set", "tyres.rear.pressure_programme_bar=5", *out],
            "must be a list ([[t_s, bar], ...]",
        ),
        (["rig", "steer-ramp", "--tyre", str(broken), *out], f"--tyre {broken}: missing table"),
    ]
    for argv, expected in cases:
        assert main(argv) == 2, argv
        line = _error_line(capsys)
        assert expected in line, (argv, line)
        assert line.count(str(broken)) <= 1, line
    assert main(cases[0][0]) == 2  # the start tyre's file is not blamed
    assert "520-70R38.toml" not in _error_line(capsys)


def test_a_dimensionless_table_range_prints_no_unit(tmp_path: Path) -> None:
    text = TYRE_FILE.read_text(encoding="utf-8")
    match = re.search(
        r"\[tyre_ground\.lateral_peak\].*?values\s*=\s*\[\s*\[\s*([0-9.eE+-]+)", text, re.S
    )
    assert match is not None
    path = tmp_path / "mu.toml"
    path.write_text(text[: match.start(1)] + "7.5" + text[match.end(1) :], encoding="utf-8")
    with pytest.raises(ParameterError) as err:
        load_tyre(str(path))
    assert str(err.value).endswith("is out of range; allowed 0.01 to 2")


# --- 17. files named by their folder where their names are shared ---------------------------------


def test_measurements_of_the_same_file_name_are_named_by_their_folder(tmp_path: Path) -> None:
    from sims.cli.fit import read_files

    moving = [(0.01 * i, 0.5, -0.02, 0.6, 20e3, 100.0 * i) for i in range(60)]
    for folder in ("rig5", "rig10"):
        (tmp_path / folder).mkdir()
        _measurement_file(tmp_path / folder / "timeseries.csv", moving)
    _measurement_file(tmp_path / "held.csv", moving)
    paths = [str(tmp_path / f / "timeseries.csv") for f in ("rig5", "rig10")]
    names = [m.name for m in read_files([*paths, str(tmp_path / "held.csv")])]
    assert names == ["rig5/timeseries.csv", "rig10/timeseries.csv", "held.csv"]


# --- 19. the grid sweep's legend beside the panels, not on a peak ---------------------------------


def test_the_combination_legend_covers_no_panel() -> None:
    import matplotlib.pyplot as plt

    from sims.viz.sweep_plot import resonance_figure

    result, peaks = _resonance([0.0, 2.0, 5.0], "tyres.rear.runout_mm")
    fig = resonance_figure(result, peaks, None, "grid", None)
    try:
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        assert len(fig.legends) == 2 and all(ax.get_legend() is None for ax in fig.axes)
        for legend in fig.legends:
            box = legend.get_window_extent(renderer)
            for ax in fig.axes:
                assert not box.overlaps(ax.get_window_extent(renderer))
    finally:
        plt.close(fig)


def test_a_tractor_that_would_pitch_over_is_refused_before_it_starts() -> None:
    """A 5 t implement 5 m behind the rear axle of a tractor of about 7 t with a wheelbase
    under 3 m: its moment about the rear axle exceeds the tractor's own, so the static front
    axle load (the beam on two supports) is negative."""
    from sims.errors import UserError
    from sims.scenario import load_scenario

    heavy = ["tractor.implement.mass_kg=5000", "tractor.implement.com_behind_rear_axle_m=5"]
    with pytest.raises(UserError) as err:
        load_scenario("runout", heavy).build()
    assert "static front axle load is -" in str(err.value) and "backwards" in str(err.value)


def test_a_weak_signal_at_an_edge_is_no_cut_off_resonance() -> None:
    import numpy as np

    from sims.analysis.peaks import WEAK_SIGNAL, classify_peak

    speeds = np.arange(10.0, 62.0, 2.0)
    rising = 9e-5 * speeds / speeds.max()  # a zero-runout sweep's rounding-level seat signal
    assert rising.max() < WEAK_SIGNAL
    reason = classify_peak(speeds, rising, "m/s^2")
    assert reason.startswith("no resonance: a weak signal") and "extend" not in reason
    assert "extend --speeds-kmh" in classify_peak(speeds, 0.5 * speeds / speeds.max())


def test_an_interrupted_sweep_stops_its_workers_at_once() -> None:
    """Ctrl-C reaches the sweep while its workers are busy (here: asleep for 60 s): the
    executor stops them instead of waiting for them to finish."""
    import time

    from sims.analysis.executors import LocalExecutor

    results = LocalExecutor(2).map_unordered(time.sleep, [(0.0,), (60.0,), (60.0,)])
    assert next(results) is None
    start = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        results.throw(KeyboardInterrupt)
    assert time.perf_counter() - start < 10.0
