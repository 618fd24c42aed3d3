"""The fitted tyre file: the start file with only the fitted values (and the name) changed,
each commented with its interval and files; it loads with the fitted values."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from fit_cases import measure, perturbed, steer_ramp

from hohenheim import ParameterError, load_tyre, rig
from hohenheim.fit import fit
from hohenheim.fit.report import fit_dict, write_json
from hohenheim.fit.tyre_file import edit, start_text, write_fitted

LATERAL = ["c1y", "c2y", "d_y"]


@pytest.fixture(scope="module")
def result():
    truth = load_tyre("520-70R38")
    rng = np.random.default_rng(1)
    ramp = measure(truth, steer_ramp(truth, 2, 10, 3.0, 0.005), "ramp.csv", 0.01, rng)
    return fit([ramp], truth.with_values(**perturbed(truth, LATERAL)), params=LATERAL)


def test_fitted_file_changes_only_the_fitted_lines(result, tmp_path: Path) -> None:
    path = write_fitted(result, tmp_path / "520-70R38-fitted.toml", ["ramp.csv"])
    loaded = load_tyre(path)
    assert loaded.name == "520-70R38-fitted"
    for e in result.estimates:
        group, key = e.name.split(".")
        assert getattr(getattr(loaded, group), key) == pytest.approx(e.value, rel=1e-9)
    assert loaded.tyre_ground == result.start_tyre.tyre_ground
    original = start_text(load_tyre("520-70R38")).splitlines()
    written = path.read_text().splitlines()
    changed = [line for line in written if line not in original]
    fitted_keys = ("lateral_c1 =", "lateral_c2 =", "lateral =")
    assert sum(line.startswith(fitted_keys) for line in changed) == 3
    for line in changed:
        assert line.startswith(("#", "name =", *fitted_keys)), line
        if line.startswith(fitted_keys):
            assert "95 % interval [" in line and "from ramp.csv" in line
    # Nothing of the start file is lost (comments, other keys, their order).
    kept = [line for line in original if not line.startswith(("name =", *fitted_keys))]
    assert [line for line in written if line in kept] == kept


def test_fit_json_holds_estimates_statistics_and_counts(result, tmp_path: Path) -> None:
    data = json.loads(write_json(fit_dict(result), tmp_path / "fit.json").read_text())
    p = data["parameters"][0]
    assert p["symbol"] == "c1y" and p["interval_95"][0] < p["estimate"] < p["interval_95"][1]
    assert set(p) >= {"start", "estimate", "std_error", "on_bound", "bounds"}
    matrix = np.array(data["correlation"]["matrix"])
    np.testing.assert_allclose(np.diag(matrix), 1.0)
    np.testing.assert_allclose(matrix, matrix.T, atol=1e-12)
    f = data["files"][0]
    assert f["channels"]["F_y"]["rms_relative_to_range"] == pytest.approx(0.01, rel=0.1)
    assert data["ignored_channels"] == [["ramp.csv", "F_x"]]
    assert data["evaluations"] >= data["iterations"] > 0 and data["wall_time_s"] > 0


def test_edit_refuses_a_value_that_is_not_a_plain_number() -> None:
    text = "[stiffness]\nlateral_c1 = { load = [1, 2] }\n"
    with pytest.raises(ParameterError, match="not a plain number"):
        edit(text, {"stiffness.lateral_c1": 1.0}, {"stiffness.lateral_c1": "x"}, "t")


def test_replay_forces_equal_the_rig_run_sample_by_sample() -> None:
    """The fit's batched replay is the rig: same kernel, same steps, bitwise equal forces."""
    tyre = load_tyre("420-70R28")
    inputs = rig.slip_sweep(tyre, 1.0, math.radians(6), -0.5, 0.5, 1.5, 15e3, 0.003, 0.3)
    alone = rig.run(tyre, inputs)
    other = tyre.with_values(**{"stiffness.lateral_c1": 50e3})
    batch = rig.replay_forces([other, tyre, other], inputs)
    np.testing.assert_array_equal(batch[1, :, 0], alone["F_x"])
    np.testing.assert_array_equal(batch[1, :, 1], alone["F_y"])
    assert not np.array_equal(batch[0, :, 1], alone["F_y"])


def test_a_tabulated_parameter_is_written_as_its_table_scaled_to_the_fit(tmp_path: Path) -> None:
    """The shipped tyre tabulates mu_y over load and pressure. Data at 14 kN from a tyre whose
    mu_y table is the shipped one times 1.1: the fit finds mu_y(14 kN) of that tyre, and the
    written file holds the shipped table scaled by 1.1 (its trends kept), loading back with the
    fitted value at 14 kN."""
    import dataclasses

    from hohenheim.rig import steer_ramp as ramp

    shipped = load_tyre("520-70R38")
    table = shipped.table("tyre_ground.lateral_peak")
    scaled = dataclasses.replace(
        table, values=tuple(tuple(1.1 * v for v in row) for row in table.values)
    )
    truth = dataclasses.replace(
        shipped, tables=tuple(scaled if t is table else t for t in shipped.tables)
    )
    inputs = ramp(truth, 2 / 3.6, math.radians(10.0), math.radians(8.0), 14e3, 0.005, hold=2.0)
    data = measure(truth, inputs, "ramp14.csv")
    result = fit([data], shipped.with_values(**{"tyre_ground.lateral_peak": 0.6}), params=["mu_y"])
    expected = scaled.at(14e3, 1.2e5)
    assert result.estimate("mu_y").value == pytest.approx(expected, rel=1e-4)
    path = write_fitted(result, tmp_path / "fitted.toml", ["ramp14.csv"], reference_load=14e3)
    loaded = load_tyre(path)
    back = loaded.table("tyre_ground.lateral_peak")
    assert back is not None and back.load == table.load and back.pressure == table.pressure
    np.testing.assert_allclose(back.values, scaled.values, rtol=1e-4)
    assert loaded.value("tyre_ground.lateral_peak", 14e3) == pytest.approx(
        result.estimate("mu_y").value, rel=1e-9
    )
    assert "scaled by" in path.read_text()
