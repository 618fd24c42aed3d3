"""A new user's first hour (issue 9): files as spreadsheets and editors write them, a closed
pipe, unwritable outputs, messages that name what is wrong, paths relative to the scenario file,
values checked against their quantity's range, the key list, the help. One test per class."""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from hohenheim import ParameterError, load_tyre, rig
from hohenheim.params import SCHEMA as TYRE_SCHEMA
from sims.cli import build_parser, main
from sims.errors import UserError
from sims.scenario import SCHEMA, load_scenario, parse_override, scenario_from_dict

TYRE_FILE = Path(__file__).resolve().parents[2] / "hohenheim" / "tyres" / "520-70R38.toml"
MEASUREMENT = "t,v_x,v_y,omega,F_z\n0,0.5,0,0.6,20000\n0.01,0.5,0,0.6,20000\n0.02,0.5,0,0.6,20000\n"
PROFILE = "distance,left,right\n0,0,0\n50,0.01,0.01\n100,0,0\n"
#: Not UTF-8: random bytes, and Latin-1 text (an editor's "für").
NOT_UTF8 = {
    "random": bytes([0x80, 0xFF, 0xFE, 0x00, 0x9C, 0xC3]) * 8,
    "latin1": "# für den Test\nspeed_kmh = 30\n".encode("latin-1"),
}


def _error_line(capsys: pytest.CaptureFixture) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("tractor-sim: error: ")
    return lines[0]


# --- files: not UTF-8 is an error naming the file; a byte-order mark is accepted -----------------


@pytest.mark.parametrize("content", list(NOT_UTF8), ids=list(NOT_UTF8))
@pytest.mark.parametrize("kind", ["scenario", "tyre", "measurement", "fit", "profile"])
def test_a_file_that_is_not_utf8_is_a_one_line_error(
    kind: str, content: str, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    bad = tmp_path / {"scenario": "s.toml", "tyre": "t.toml"}.get(kind, "m.csv")
    bad.write_bytes(NOT_UTF8[content])
    out = str(tmp_path / "out")
    if kind == "scenario":
        argv = ["run", str(bad), "--out", out]
    elif kind == "tyre":
        argv = ["rig", "steer-ramp", "--tyre", str(bad), "--out", out]
    elif kind == "measurement":
        argv = ["rig", "csv", str(bad), "--out", out]
    elif kind == "fit":
        argv = ["fit", str(bad), "--out", out]
    else:
        argv = ["run", "bump", "--set", "terrain.type=profile"]
        argv += ["--set", f"terrain.profile_file={bad}", "--out", out]
    assert main(argv) == 2
    line = _error_line(capsys)
    assert str(bad) in line and "not UTF-8" in line


def test_a_byte_order_mark_is_accepted_in_toml_and_csv(tmp_path: Path) -> None:
    bom = "\ufeff"
    scenario = tmp_path / "s.toml"
    scenario.write_text(bom + "speed_kmh = 12\n", encoding="utf-8")
    assert load_scenario(scenario)["speed_kmh"] == 12
    tyre = tmp_path / "t.toml"
    tyre.write_text(bom + TYRE_FILE.read_text(encoding="utf-8"), encoding="utf-8")
    assert load_tyre(tyre).stiffness.vertical == load_tyre("520-70R38").stiffness.vertical
    measurement = tmp_path / "m.csv"
    measurement.write_text(bom + MEASUREMENT, encoding="utf-8")
    assert list(rig.read_measurement(measurement).t) == [0.0, 0.01, 0.02]
    profile = tmp_path / "p.csv"
    profile.write_text(bom + PROFILE, encoding="utf-8")
    ground = load_scenario("bump", ["terrain.type=profile", f"terrain.profile_file={profile}"])
    assert ground.terrain(check=False).x_extent[1] >= 100.0


# --- output: a closed pipe is quiet; an unwritable output is named before the work ---------------


def test_a_closed_pipe_is_quiet_and_the_files_are_still_written(tmp_path: Path) -> None:
    """``tractor-sim run ... | head -1``: the reader leaves after the first line."""
    out = tmp_path / "o"
    command = [sys.executable, "-m", "sims", "run", "runout", "--duration-s", "0.3"]
    command += ["--no-plots", "--out", str(out)]
    for _ in range(2):  # the race between the reader closing and the writer writing
        with subprocess.Popen(
            command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=tmp_path
        ) as process:
            assert process.stdout is not None and process.stderr is not None
            first = process.stdout.readline()
            process.stdout.close()  # what `head -1` does
            err = process.stderr.read().decode()
            code = process.wait(timeout=120)
        assert first.startswith(b"runout: 0.3 s at 40 km/h")
        assert code == 0, err
        assert "Broken pipe" not in err and "Traceback" not in err and "Exception" not in err
        assert (out / "timeseries.csv").is_file() and (out / "summary.json").is_file()


def test_an_unwritable_output_is_named_before_rendering_and_before_the_run(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    video = blocker / "x.mp4"  # a folder that is a file: nothing can be written there
    assert main(["render", "runout", "--out", str(video), "--duration-s", "0.2"]) == 2
    assert str(video) in _error_line(capsys)
    out = tmp_path / "run"
    argv = ["run", "runout", "--duration-s", "0.2", "--no-plots", "--out", str(out)]
    assert main([*argv, "--video", str(video)]) == 2
    line = _error_line(capsys)
    assert "--video" in line and str(video) in line
    assert not out.exists()  # checked before the run (issue 23, 10): no work lost to it


# --- messages name exactly what is wrong ---------------------------------------------------


def test_an_unknown_subsection_is_named(tmp_path: Path) -> None:
    with pytest.raises(UserError, match=r"unknown section \[tyres\.middle\].*\[tyres\.rear\]"):
        scenario_from_dict({"tyres": {"middle": {"file": "520-70R38"}}}, "f.toml")


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("=30", r"no key before '='"),
        ("driver=3", r"\[driver\] is a section.*driver\.steer_angle_deg"),
        ("tyres=3", r"\[tyres\] is a section.*tyres\.rear\.runout_mm"),
        ("tyres.rear.runot_mm=3", r"did you mean tyres\.rear\.runout_mm"),
        ("speed_kmh=", r"no value"),
    ],
    ids=["no-key", "section", "parent-section", "misspelt", "no-value"],
)
def test_a_bad_override_says_what_is_missing_or_meant(text: str, expected: str) -> None:
    with pytest.raises(UserError, match=expected):
        parse_override(text)


def test_a_dimensionless_range_prints_no_unit(tmp_path: Path) -> None:
    bad = tmp_path / "t.toml"
    bad.write_text(TYRE_FILE.read_text().replace("longitudinal_c2 = 0.95", "longitudinal_c2 = 0"))
    with pytest.raises(ParameterError) as caught:
        load_tyre(bad)
    message = str(caught.value)
    assert "allowed 0.5 to 1.5 (c2x" in message
    assert TYRE_SCHEMA["stiffness"]["vertical"].range_text() == "1000 to 1e+08 N/m"


def test_a_short_csv_row_names_the_missing_columns(tmp_path: Path) -> None:
    measurement = tmp_path / "m.csv"
    measurement.write_text(MEASUREMENT + "0.03,0.5,0\n")
    with pytest.raises(ParameterError, match=r"row 5 has 3 value.*missing: omega, F_z"):
        rig.read_measurement(measurement)
    profile = tmp_path / "p.csv"
    profile.write_text(PROFILE + "120,0\n")
    with pytest.raises(UserError, match=r"line 5.*missing: right"):
        load_scenario("bump", ["terrain.type=profile", f"terrain.profile_file={profile}"]).terrain()


# --- paths relative to the scenario file; an empty file says what it will do ---------------------


def test_relative_paths_in_a_scenario_are_read_from_its_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    folder = tmp_path / "project" / "scenarios"
    folder.mkdir(parents=True)
    (folder / "tyres").mkdir()
    tyre_text = TYRE_FILE.read_text().replace('name = "520-70R38"', 'name = "my-rear"')
    (folder / "tyres" / "rear.toml").write_text(tyre_text)
    (folder / "track.csv").write_text(PROFILE)
    scenario = folder / "s.toml"
    scenario.write_text(
        'speed_kmh = 10\nduration_s = 2\n[tyres.rear]\nfile = "tyres/rear.toml"\n'
        '[terrain]\ntype = "profile"\nprofile_file = "track.csv"\n'
    )
    monkeypatch.chdir(tmp_path)  # elsewhere: the paths must not depend on the working folder
    loaded = load_scenario(Path("project/scenarios/s.toml"))
    assert {t.name for t in loaded.tyres()[2:]} == {"my-rear"}
    assert loaded.terrain().x_extent[1] >= 100.0
    # a shipped tyre's name stays a name; a --set path is the command line's (working folder)
    assert load_scenario(scenario)["tyres.front.file"] == "420-70R28"
    with pytest.raises(UserError, match="tyres.rear.file"):
        load_scenario(scenario, ["tyres.rear.file=tyres/rear.toml"]).tyres()


def test_an_empty_scenario_runs_and_its_first_line_says_what_it_does(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    empty = tmp_path / "empty.toml"
    empty.write_text("")
    scenario = load_scenario(empty)
    plan = scenario.plan()
    bar = [load_tyre(scenario[f"tyres.{a}.file"]).nominal_pressure / 1e5 for a in ("front", "rear")]
    assert plan == (
        "empty: 20 s at 0 km/h (standing), tractor standard, "
        f"tyres {bar[0]:g} bar front, {bar[1]:g} bar rear, straight, on flat ground"
    )
    assert (
        main(["run", str(empty), "--duration-s", "0.2", "--no-plots", "--out", str(tmp_path)]) == 0
    )
    assert capsys.readouterr().out.splitlines()[0] == plan.replace("20 s", "0.2 s")


# --- every value against its quantity's range (one source) ---------------------------------------


def test_a_speed_profile_is_checked_against_the_speed_range() -> None:
    speed = SCHEMA[""]["speed_kmh"]
    assert load_scenario("runout", [f"driver.speed_profile_kmh=[[1, {speed.high}]]"])
    for bad, words in (
        (f"[[1, {speed.high + 1:g}]]", rf"allowed {speed.low:g} to {speed.high:g} km/h"),
        (f"[[1, {speed.low - 1:g}]]", "out of range"),
        ("[[2, 10], [1, 20]]", "times must increase"),
        ("[[1]]", r"\[t_s, v_kmh\]"),
    ):
        with pytest.raises(UserError, match=words):
            load_scenario("runout", [f"driver.speed_profile_kmh={bad}"])


def test_a_measurement_is_checked_against_the_rigs_ranges(tmp_path: Path) -> None:
    assert rig.MAX_SPEED_KMH == SCHEMA[""]["speed_kmh"].high  # one source of the top speed
    for column, value in (("v_x", "1e6"), ("v_y", "-40"), ("omega", "1e4"), ("F_z", "3e5")):
        rows = MEASUREMENT.splitlines()
        header = rows[0].split(",")
        cells = rows[2].split(",")
        cells[header.index(column)] = value
        rows[2] = ",".join(cells)
        path = tmp_path / f"{column}.csv"
        path.write_text("\n".join(rows) + "\n")
        with pytest.raises(ParameterError, match=rf"row 3, column {column} = .* out of range"):
            rig.read_measurement(path)


# --- the key list and the help --------------------------------------------------------------------


def test_keys_lists_every_key_with_default_unit_and_meaning(capsys: pytest.CaptureFixture) -> None:
    assert main(["keys"]) == 0
    listing = capsys.readouterr().out
    lines: dict[str, str] = {}  # a key's line with its meaning (indented below it) joined
    key = ""
    for line in listing.splitlines():
        if line.startswith("    ") and key:
            lines[key] += " " + line.strip()
        elif line.strip():
            key = line.split()[0]
            lines[key] = line
    for section, keys in SCHEMA.items():
        for key, spec in keys.items():
            dotted = f"{section}.{key}" if section else key
            assert dotted in lines, dotted
            assert spec.meaning and spec.meaning in lines[dotted], dotted
    assert "km/h" in lines["speed_kmh"] and "-40 to 80" in lines["speed_kmh"]
    # A key without a default of its own says whose value it takes.
    assert "(preset's)" in lines["terrain.soil.cone_index_kpa"]
    assert "(tyre file's)" in lines["tyres.rear.pressure_bar"]
    assert "(tractor's)" not in "".join(v for k, v in lines.items() if k.startswith("terrain."))
    with pytest.raises(SystemExit) as done:
        build_parser().parse_args(["run", "--list-keys"])
    assert done.value.code == 0
    assert capsys.readouterr().out == listing


def _parsers(parser: argparse.ArgumentParser, name: str = "tractor-sim"):
    yield name, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub_name, sub in action.choices.items():
                yield from _parsers(sub, f"{name} {sub_name}")


REST = re.compile(r"``|:(?:data|mod|class|func|meth|attr):`|`[^`\s]+`_")


def test_help_is_plain_text_and_describes_every_option() -> None:
    parsers = list(_parsers(build_parser()))
    assert {"tractor-sim run", "tractor-sim keys", "tractor-sim rig csv"} <= {n for n, _ in parsers}
    for name, parser in parsers:
        text = parser.format_help()
        assert not REST.search(text), f"{name} --help shows reST: {REST.search(text)}"
        assert "(default: None)" not in text and text.count("(default: 4 relaxation") <= 1
        for action in parser._actions:
            if action.option_strings and action.dest != "help":
                assert action.help, f"{name} {action.option_strings[0]} has no help"
    render = dict(parsers)["tractor-sim render"].format_help()
    assert "passive viewer" not in render and "interactive viewer" not in render


def test_version(capsys: pytest.CaptureFixture) -> None:
    import sims

    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"tractor-sim {sims.__version__}"


# --- the first run says it is compiling, once, and only on a cold cache --------------------------


def test_compiling_is_announced_once_on_a_cold_cache_only(tmp_path: Path) -> None:
    (tmp_path / "kernels.py").write_text(
        textwrap.dedent(
            """
            from numba import njit

            @njit(cache=True)
            def one(x):
                return x + 1

            @njit(cache=True)
            def two(x):
                return one(x) * 2
            """
        )
    )
    script = textwrap.dedent(
        """
        import multiprocessing
        from sims.cli.progress import announce_compilation
        announce_compilation()
        announce_compilation()
        import kernels
        # two forked workers compile at once (a sweep's --jobs 2), then the parent itself
        workers = [multiprocessing.get_context("fork").Process(target=kernels.two, args=(1,))
                   for _ in range(2)]
        for w in workers:
            w.start()
        for w in workers:
            w.join()
            assert w.exitcode == 0
        assert kernels.two(1) == 4
        """
    )
    env = {"NUMBA_CACHE_DIR": str(tmp_path / "cache"), "PYTHONPATH": f"{tmp_path}:{_root()}"}

    def stderr() -> str:
        done = subprocess.run(
            [sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=120
        )
        assert done.returncode == 0, done.stderr
        return done.stderr

    from sims.cli.progress import COMPILING

    assert stderr().count(COMPILING) == 1  # cold: compiled in three processes, said once
    assert COMPILING not in stderr()  # warm: loaded from the cache, nothing said


def _root() -> str:
    return str(Path(__file__).resolve().parents[2])


def test_plain_unwraps_rest_but_keeps_arithmetic() -> None:
    from sims.cli.help import plain

    text = ":class:`~sims.errors.UserError`, :data:`sims.coupling.COLUMNS`, ``tractor-sim run``"
    assert plain(text) == "UserError, sims.coupling.COLUMNS, tractor-sim run"
    assert plain("v = 2*pi*r_dyn*f, **bold**") == "v = 2*pi*r_dyn*f, bold"
