"""Measurement files for the fit: a rig-written file is one; bad files are one-line errors
naming the file and what is wrong."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hohenheim import ParameterError, load_tyre, rig
from hohenheim.fit import read_measurement
from hohenheim.fit.parameters import default_names, excited_channels

HEADER = "t,v_x,v_y,omega,F_z,F_y"


def write(path: Path, header: str, rows: list[str]) -> Path:
    path.write_text("\n".join([header, *rows]) + "\n")
    return path


def good_rows(n: int = 5) -> list[str]:
    return [f"{0.002 * i:g},0.5,-0.01,0.625,20000,{100.0 * i:g}" for i in range(n)]


def test_a_file_the_rig_wrote_is_a_horizontal_measurement(tmp_path: Path) -> None:
    tyre = load_tyre("520-70R38")
    inputs = rig.slip_sweep(tyre, 0.6, np.radians(4), -0.3, 0.3, 1.0, 20e3, 0.005)
    result = rig.run(tyre, inputs)
    result.write_csv(tmp_path / "timeseries.csv")
    m = read_measurement(tmp_path / "timeseries.csv")
    assert m.kind == "horizontal"
    assert set(m.channels) == {"F_x", "F_y"}
    assert m.samples == len(inputs.t)
    np.testing.assert_allclose(m.channels["F_y"], result["F_y"], rtol=1e-8, atol=1e-6)
    np.testing.assert_allclose(m.inputs.omega, inputs.omega, rtol=1e-8)
    assert excited_channels(m) == ["F_x", "F_y"]


def test_only_the_measured_force_is_fitted_by_default(tmp_path: Path) -> None:
    m = read_measurement(write(tmp_path / "a.csv", HEADER, good_rows()))
    assert list(m.channels) == ["F_y"]
    assert [n.split(".")[1] for n in default_names([m])] == [
        "lateral_c1",
        "lateral_c2",
        "lateral",
        "lateral_peak",
        "lateral_shape",
    ]


def test_vertical_file_with_rotation_angle_adds_the_runout(tmp_path: Path) -> None:
    rows = [f"{0.01 * i:g},{0.04 + 0.001 * i:g},{18000 + 450 * i:g},{0.3 * i:g}" for i in range(6)]
    m = read_measurement(write(tmp_path / "v.csv", "t,deflection,F_z,phi", rows))
    assert m.kind == "vertical" and m.phi is not None and m.hub_height is None
    assert default_names([m]) == [
        "stiffness.vertical",
        "damping.vertical",
        "geometry.runout_amplitude",
        "geometry.runout_phase",
    ]


@pytest.mark.parametrize(
    ("header", "rows", "expected"),
    [
        ("t,v_x,v_y,F_z,F_y", None, "missing column(s) omega"),
        ("t,v_x,v_y,omega,F_z", None, "no measured force"),
        ("t,deflection,phi", None, "no measured force"),
        ("time,speed", None, "missing columns"),
        (HEADER, ["0,0.5,0,0.6,2e4,0", "0.004,0.5,0,0.6,2e4,1", "0.002,0.5,0,0.6,2e4,2"],
         "row 4, column t: time must increase"),
        (HEADER, ["0,0.5,0,0.6,2e4,0", "0.002,0.5,0,0.6,2e4,nan", "0.004,0.5,0,0.6,2e4,2"],
         "row 3, column F_y: 'nan' is not a finite number"),
        (HEADER, ["0,0.5,0,0.6,2e4,0", "0.002,0.5,,0.6,2e4,1", "0.004,0.5,0,0.6,2e4,2"],
         "row 3, column v_y: '' is not a finite number"),
        (HEADER, ["0,0.5,0,0.6,2e4,0", "0.1,0.5,0,0.6,2e4,1", "0.2,0.5,0,0.6,2e4,2"],
         "time step 0.1 s"),
        (HEADER, ["0,0.5,0,0.6,2e4,0"], "at least 3 are needed"),
    ],
)  # fmt: skip
def test_bad_files_are_one_line_errors(tmp_path: Path, header, rows, expected) -> None:
    path = write(tmp_path / "bad.csv", header, rows if rows is not None else good_rows())
    with pytest.raises(ParameterError) as err:
        read_measurement(path)
    message = str(err.value)
    assert expected in message
    assert message.startswith(str(path)) and "\n" not in message


def test_missing_file_names_it(tmp_path: Path) -> None:
    with pytest.raises(ParameterError, match="nowhere.csv: cannot read"):
        read_measurement(tmp_path / "nowhere.csv")
