"""``tractor-sim fit``: a file the rig wrote fits back to the parameters that produced it; the
outputs; the held-out check; bad input as one line and exit 2."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hohenheim import load_tyre
from sims.cli import main

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
#: Start values about 30 % off the shipped 520-70R38 (SI).
START = ["c1y=61.8e3", "c2y=1.248", "d_y=3510", "mu_y=0.49", "k_y=9.1"]
START += ["c1x=390e3", "c2x=0.665", "d_x=351", "mu_x=0.595", "k_x=13"]


@pytest.fixture(scope="module")
def rig_files(tmp_path_factory) -> dict[str, Path]:
    """Two runs of the shipped tyre written by ``tractor-sim rig`` (and one held out)."""
    root = tmp_path_factory.mktemp("rig")
    runs = {
        "ramp": ["steer-ramp", "--steer-rate-deg-s", "10", "--hold-s", "2"],
        "sweep": ["slip-sweep", "--duration-s", "2", "--lead-in-s", "0.5"],
        "held": ["steer-ramp", "--speed-kmh", "5", "--steer-rate-deg-s", "5", "--hold-s", "1"],
    }
    files = {}
    for name, argv in runs.items():
        assert main(["rig", *argv, "--dt", "0.005", "--out", str(root / name)]) == 0
        files[name] = root / name / "timeseries.csv"
    return files


def test_rig_files_fit_back_to_the_parameters_that_made_them(
    rig_files, tmp_path: Path, capsys
) -> None:
    out = tmp_path / "fit"
    argv = ["fit", str(rig_files["ramp"]), str(rig_files["sweep"]), "--tyre", "520-70R38"]
    argv += [f"--start={s}" for s in START] + ["--out", str(out)]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert "95 % interval" in printed and "c1y stiffness" in printed
    truth = load_tyre("520-70R38")
    fitted = load_tyre(out / "520-70R38-fitted.toml")
    for group in ("stiffness", "damping", "tyre_ground"):
        for key, value in vars(getattr(truth, group)).items():
            if isinstance(value, float):
                assert getattr(getattr(fitted, group), key) == pytest.approx(value, rel=1e-4), key
    data = json.loads((out / "fit.json").read_text())
    assert len(data["parameters"]) == 10  # the default: both directions are excited
    # both files are timeseries.csv: named by their folders (issue 22, item 17)
    assert [f["name"] for f in data["files"]] == ["ramp/timeseries.csv", "sweep/timeseries.csv"]
    assert (out / "fit.png").read_bytes().startswith(PNG_MAGIC)


def test_predict_reports_held_out_residuals(rig_files, tmp_path: Path, capsys) -> None:
    fitted = tmp_path / "fitted"
    argv = ["fit", str(rig_files["ramp"]), "--params", "lateral_c1,lateral_c2", "--out"]
    assert main([*argv, str(fitted), "--start", "c1y=70e3", "--loss", "soft_l1"]) == 0
    capsys.readouterr()
    out = tmp_path / "predict"
    tyre = fitted / "520-70R38-fitted.toml"
    assert main(["fit", "--predict", str(tyre), str(rig_files["held"]), "--out", str(out)]) == 0
    assert "r.m.s. residual" in capsys.readouterr().out
    data = json.loads((out / "predict.json").read_text())
    f_y = data["files"][0]["channels"]["F_y"]
    assert f_y["rms_N"] < 1e-3 * f_y["peak_N"]  # the same tyre made the held-out run
    assert (out / "fit.png").read_bytes().startswith(PNG_MAGIC)


def _bad(tmp_path: Path, text: str) -> str:
    path = tmp_path / "bad.csv"
    path.write_text(text)
    return str(path)


ROWS = "0,0.5,0,0.6,2e4,0\n0.002,0.5,0,0.6,2e4,10\n0.004,0.5,0,0.6,2e4,20\n"


@pytest.mark.parametrize(
    ("text", "extra", "expected"),
    [
        ("t,v_x,omega,F_z,F_y\n0,1,1,1,1\n", [], "missing column(s) v_y"),
        ("t,v_x,v_y,omega,F_z,F_y\n0,0.5,0,0.6,2e4,0\n0.004,0.5,0,0.6,2e4,1\n"
         "0.002,0.5,0,0.6,2e4,2\n", [], "time must increase"),
        ("t,v_x,v_y,omega,F_z,F_y\n0,0.5,0,0.6,2e4,0\n0.002,0.5,0,nan,2e4,1\n"
         "0.004,0.5,0,0.6,2e4,2\n", [], "column omega: 'nan' is not a finite number"),
        ("t,v_x,v_y,omega,F_z\n" + "\n".join(r.rsplit(",", 1)[0] for r in ROWS.split()), [],
         "no measured force"),
        ("t,v_x,v_y,omega,F_z,F_y\n" + ROWS.replace(",10\n", ",0\n").replace(",20\n", ",0\n"),
         [], "do not vary"),
        ("t,v_x,v_y,omega,F_z,F_y\n" + ROWS, ["--params", "c1y,stiffnes"], "unknown parameter"),
        ("t,v_x,v_y,omega,F_z,F_y\n" + ROWS, ["--params", "c1y", "--fix", "lateral_c1"],
         "cannot be fixed and fitted at once"),
        ("t,v_x,v_y,omega,F_z,F_y\n" + ROWS, ["--start", "c1y=-5"], "out of range"),
        ("t,v_x,v_y,omega,F_z,F_y\n" + ROWS, ["--weights", "1,2"], "one each"),
        ("t,deflection,F_z\n0,0.0,0\n0.01,-5,4500\n0.02,0.02,9000\n", ["--params", "c_z"],
         "row 3, column deflection = -5 m is out of range; allowed -2 to 2 m"),
        # An empty list item is refused, not dropped (--params '' fitted the default set).
        ("t,v_x,v_y,omega,F_z,F_y\n" + ROWS, ["--params", ""], "--params '': item 1 is empty"),
        ("t,v_x,v_y,omega,F_z,F_y\n" + ROWS, ["--params", "c1y,"], "item 2 is empty"),
        ("t,v_x,v_y,omega,F_z,F_y\n" + ROWS, ["--params", "c1y", "--fix", ""], "--fix '': item"),
        ("t,v_x,v_y,omega,F_z,F_y\n" + ROWS, ["--params", "c1y", "--table", ""], "--table '':"),
    ],
)  # fmt: skip
def test_bad_input_is_one_line_and_exit_2(tmp_path: Path, capsys, text, extra, expected) -> None:
    path = _bad(tmp_path, text)
    assert main(["fit", path, *extra, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("tractor-sim: error:")
    assert expected in err
