"""``tractor-sim fit`` with files at several loads and pressures (issue 12): pressures as a
column or as ``DATA.csv@1.6bar``, ``--table`` writing the table into the fitted tyre file and
fit.json; bad input as one line and exit 2."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from hohenheim import load_tyre
from sims.cli import main

sys.path.insert(0, str(Path(__file__).parents[1] / "hohenheim"))
from fit_table_cases import HERE, LOADS, MU_Y, PRESSURES, truth_tyre, write_horizontal  # noqa: E402

CONSTANT = str(HERE / "constant-520-70R38.toml")


@pytest.fixture(scope="module")
def ramps(tmp_path_factory) -> dict[tuple[float, float], Path]:
    """Steer ramps of the true tyre at 10 and 30 kN, 0.8 and 1.6 bar, no pressure column."""
    root = tmp_path_factory.mktemp("ramps")
    truth = truth_tyre(root)
    rng = np.random.default_rng(0)
    return {
        (load, pressure): write_horizontal(
            truth, root / f"ramp-{load / 1e3:g}kN-{pressure / 1e5:g}.csv", load, pressure,
            False, 0.0, rng,
        )
        for load in (LOADS[0], LOADS[2])
        for pressure in PRESSURES
    }  # fmt: skip


def _arg(path: Path, pressure: float) -> str:
    return f"{path}@{pressure / 1e5:g}bar"


def test_a_table_over_load_and_pressure_from_files_given_in_bar(ramps, tmp_path, capsys) -> None:
    out = tmp_path / "fit"
    argv = ["fit", *[_arg(p, pressure) for (_, pressure), p in ramps.items()]]
    argv += ["--tyre", CONSTANT, "--params", "c1y,k_y", "--table", "mu_y", "--out", str(out)]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert "mu_y 10 kN, 0.8 bar" in printed
    fitted = load_tyre(out / "520-70R38-fitted.toml")
    table = fitted.table("tyre_ground.lateral_peak")
    assert table is not None
    assert table.load == (LOADS[0], LOADS[2]) and table.pressure == PRESSURES
    for row, true in zip(table.values, MU_Y, strict=True):
        assert row == pytest.approx([true[0], true[2]], rel=1e-4)
    data = json.loads((out / "fit.json").read_text())
    (entry,) = data["tables"]
    assert entry["name"] == "tyre_ground.lateral_peak" and len(entry["std_error"]) == 2
    assert data["operating_point"] == {"load_n": 20e3, "pressure_pa": 1.2e5}


def _one_line(capsys, expected: str) -> None:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("tractor-sim: error:"), err
    assert expected in err, err


def test_a_pressure_outside_its_range_is_one_line(ramps, tmp_path, capsys) -> None:
    path = ramps[(LOADS[0], PRESSURES[0])]
    argv = ["fit", f"{path}@25bar", "--tyre", CONSTANT, "--out", str(tmp_path)]
    assert main(argv) == 2
    _one_line(capsys, f"{path}: inflation pressure 25 bar (2.5e+06 Pa) is out of range; allowed")
    column = tmp_path / "column.csv"
    text = path.read_text().splitlines()
    rows = [text[0] + ",pressure"] + [r + ",5e3" for r in text[1:]]
    column.write_text("\n".join(rows) + "\n")
    assert main(["fit", str(column), "--tyre", CONSTANT, "--out", str(tmp_path)]) == 2
    _one_line(capsys, "column pressure (Pa): inflation pressure 0.05 bar (5000 Pa) is out of range")
    assert main(["fit", f"{path}@high bar", "--tyre", CONSTANT, "--out", str(tmp_path)]) == 2
    _one_line(capsys, "'high' is not a pressure")
    # A pressure without its unit, or two of them: said so, not "cannot read the file".
    for suffix, said in (("@1.2", "'1.2' is not a pressure"), ("@1.2bar@1.6bar", "one pressure")):
        assert main(["fit", f"{path}{suffix}", "--tyre", CONSTANT, "--out", str(tmp_path)]) == 2
        _one_line(capsys, said)
    # Outside the pressure nodes of the table asked for (it would be read clamped).
    argv = ["fit", *[_arg(p, pressure) for (_, pressure), p in ramps.items()], "--tyre", CONSTANT]
    argv += ["--table", "mu_y", "--pressure-nodes-bar", "0.8,1.2", "--out", str(tmp_path)]
    assert main(argv) == 2
    _one_line(capsys, "1.6 bar is outside 0.8 to 1.2 bar, the pressure nodes of --table")


def test_files_at_one_operating_point_cannot_make_a_table(ramps, tmp_path, capsys) -> None:
    low = [_arg(p, pressure) for (load, pressure), p in ramps.items() if load == LOADS[0]]
    base = ["--tyre", CONSTANT, "--params", "c1y", "--out", str(tmp_path)]
    assert main(["fit", low[0], *base, "--table", "mu_y"]) == 2
    _one_line(capsys, "the files are all at one operating point (10 kN, 0.8 bar)")
    assert main(["fit", *low, *base, "--table", "mu_y=load+pressure"]) == 2
    _one_line(capsys, "needs files at two or more loads; the files are all at 10 kN")
    assert main(["fit", *low, *base, "--table", "mu_y=speed"]) == 2
    _one_line(capsys, "axes must be load, pressure or load+pressure")
    assert main(["fit", *low, *base, "--pressure-nodes-bar", "0.8,1.6"]) == 2
    _one_line(capsys, "set the nodes of --table")
