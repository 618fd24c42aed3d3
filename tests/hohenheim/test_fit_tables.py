"""Tables over wheel load and inflation pressure fitted from files at several operating points
(issue 12): synthetic files from a tyre with known tables of c_z and mu_y over 3 loads and 2
pressures (the oracle: its node values) must give those nodes back, noise-free to 1e-4 and with
noise inside their intervals; files between nodes inform the nodes through the kernel's
linear interpolation; the fitted tyre file holds the table."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest
from fit_table_cases import C_Z, HERE, LOADS, MU_Y, PRESSURES, truth_tyre, write_files

from hohenheim import load_tyre, rig
from hohenheim.fit import fit, read_measurement
from hohenheim.fit.report import fit_dict
from hohenheim.fit.tables import group_values
from hohenheim.fit.tyre_file import write_fitted
from hohenheim.params import ParameterError

TRUE = {"stiffness.vertical": C_Z, "tyre_ground.lateral_peak": MU_Y}
SHARED = ["c1y", "k_y"]
TABLES = {"c_z": None, "mu_y": None}


@pytest.fixture(scope="module")
def truth(tmp_path_factory):
    return truth_tyre(tmp_path_factory.mktemp("truth"))


@pytest.fixture(scope="module")
def start():
    """The constant tyre (c_z = 450 kN/m, mu_y = 0.70 everywhere), c1y and k_y 20 % off."""
    return load_tyre(HERE / "constant-520-70R38.toml").with_values(
        **{"stiffness.lateral_c1": 1.2 * 88.25e3, "tyre_ground.lateral_shape": 0.8 * 7.0}
    )


@pytest.fixture(scope="module")
def clean(truth, tmp_path_factory):
    directory = tmp_path_factory.mktemp("clean")
    return [read_measurement(p) for p in write_files(truth, directory)]


@pytest.fixture(scope="module")
def clean_fit(clean, start):
    return fit(clean, start, params=SHARED, tables=TABLES)


def _true(e) -> float:
    i = PRESSURES.index(e.pressure)
    j = LOADS.index(e.load)
    return TRUE[e.name][i][j]


def test_the_files_operating_points_become_the_nodes(clean_fit, clean) -> None:
    assert {m.pressure for m in clean} == set(PRESSURES)
    for spec in clean_fit.tables:
        assert spec.load == LOADS and spec.pressure == PRESSURES
    assert group_values([10e3, 10.04e3, 19.9e3, 20.1e3], 0.05) == (10e3, 20e3)


def test_noise_free_files_give_the_true_nodes(clean_fit) -> None:
    nodes = [e for e in clean_fit.estimates if e.table]
    assert len(nodes) == 12
    for e in nodes:
        assert e.value == pytest.approx(_true(e), rel=1e-4), e.label
        assert e.low <= e.value <= e.high
    assert clean_fit.estimate("c1y").value == pytest.approx(88.25e3, rel=1e-4)
    assert clean_fit.estimate("k_y").value == pytest.approx(7.0, rel=1e-4)
    # The start was the constant tyre: every node moved from 450 kN/m or 0.70.
    assert {e.start for e in clean_fit.nodes("c_z")} == {450e3}


def test_noisy_files_give_nodes_inside_their_intervals(truth, start, tmp_path) -> None:
    files = [read_measurement(p) for p in write_files(truth, tmp_path, noise=0.01, seed=7)]
    result = fit(files, start, params=SHARED, tables=TABLES)
    nodes = [e for e in result.estimates if e.table]
    inside = [e.low <= _true(e) <= e.high for e in nodes]
    # 95 % intervals: of 12 nodes at most 2 may miss (probability of more: 2 %), and none by
    # more than twice its half-width (about 4 standard errors).
    assert sum(inside) >= 10, inside
    for e in nodes:
        half = 0.5 * (e.high - e.low)
        assert 0 < half < 0.01 * e.value, e.label
        assert abs(e.value - _true(e)) < 2 * half, e.label


def test_files_between_nodes_determine_the_nodes(truth, start, clean) -> None:
    # Nodes at 10 and 30 kN, files only at 20 and 30 kN: the 10 kN node is known only through
    # the interpolation to the 20 kN files (the true tables are linear in the load).
    files = [m for m in clean if m.load > 15e3]
    result = fit(files, start, params=SHARED, tables=TABLES, load_nodes=[10e3, 30e3])
    for e in (e for e in result.estimates if e.table):
        assert e.value == pytest.approx(_true(e), rel=1e-4), e.label


def test_one_axis_only(truth, start, clean) -> None:
    # Files at 0.8 bar, mu_y over the load only; c_z stays the start's constant.
    files = [m for m in clean if m.pressure == PRESSURES[0]]
    result = fit(files, start, params=SHARED, tables={"mu_y": ["load"]})
    (spec,) = result.tables
    assert spec.pressure == () and spec.load == LOADS
    for e, value in zip(result.nodes("mu_y"), MU_Y[0], strict=True):
        assert e.pressure is None and e.value == pytest.approx(value, rel=1e-4)


def test_the_fitted_file_holds_the_table(clean_fit, tmp_path) -> None:
    path = write_fitted(clean_fit, tmp_path / "fitted.toml", ["a.csv", "b.csv"])
    text = path.read_text()
    fitted = load_tyre(path)
    for name, true in TRUE.items():
        table = fitted.table(name)
        assert table is not None and table.load == LOADS and table.pressure == PRESSURES
        for row, true_row in zip(table.values, true, strict=True):
            assert row == pytest.approx(true_row, rel=1e-4)
    # Every node is commented with its coordinates and interval; the rest is the start file's.
    assert text.count("kN, 0.8 bar: 95 % interval") == 6
    assert text.count("kN, 1.6 bar: 95 % interval") == 6
    assert "# lateral_peak: FITTED as a table, [tyre_ground.lateral_peak] below" in text
    assert "rolling_resistance = 0.03 # f_r. ASSUMED" in text
    # The constant start had no operating point: the files' median load and pressure.
    point = tomllib.loads(text)["operating_point"]
    assert point == {"pressure_pa": 1.2e5, "load_n": 20e3}
    assert fitted.value("stiffness.vertical", 20e3, 1.2e5) == pytest.approx(
        0.5 * (C_Z[0][1] + C_Z[1][1]), rel=1e-4
    )


def test_fit_json_gives_each_node(clean_fit) -> None:
    data = fit_dict(clean_fit)
    (c_z,) = [t for t in data["tables"] if t["name"] == "stiffness.vertical"]
    assert c_z["load_n"] == list(LOADS) and c_z["pressure_pa"] == list(PRESSURES)
    for row, true_row in zip(c_z["estimate"], C_Z, strict=True):
        assert row == pytest.approx(true_row, rel=1e-4)
    for row in c_z["interval_95"]:
        for low, high in row:
            assert low < high
    nodes = [p for p in data["parameters"] if "node" in p]
    assert len(nodes) == 12
    assert {(p["node"]["load_n"], p["node"]["pressure_pa"]) for p in nodes} == {
        (load, pressure) for load in LOADS for pressure in PRESSURES
    }
    assert {f["pressure_pa"] for f in data["files"]} == set(PRESSURES)


def test_a_table_needs_files_at_two_operating_points(start, clean) -> None:
    at_one = [m for m in clean if m.pressure == PRESSURES[0] and m.load == LOADS[0]]
    with pytest.raises(ParameterError, match="all at one operating point"):
        fit(at_one, start, params=SHARED, tables={"mu_y": None})
    one_pressure = [m for m in clean if m.pressure == PRESSURES[0]]
    with pytest.raises(ParameterError, match="two or more pressures; the files are all at 0.8"):
        fit(one_pressure, start, params=SHARED, tables={"mu_y": ["load", "pressure"]})
    with pytest.raises(ParameterError, match="fitted either as one constant or as a table"):
        fit(clean, start, params=["mu_y"], tables={"mu_y": None})
    with pytest.raises(ParameterError, match="cannot be tabulated"):
        fit(clean, start, params=SHARED, tables={"unloaded_radius": None})


def test_a_pressure_beyond_a_start_table_is_refused(clean) -> None:
    # The shipped tyre tabulates mu_x and f_r over 0.8 to 1.6 bar: a file at 2 bar would read
    # them clamped (an extrapolation), so the fit refuses it unless it fits them.
    path = clean[0].path
    shipped = load_tyre("520-70R38")
    files = [read_measurement(path.with_name("ramp-10kN-0.8bar.csv"))]
    files.append(read_measurement(path.with_name("ramp-30kN-0.8bar.csv")))
    high = read_measurement(path.with_name("ramp-20kN-0.8bar.csv"))
    high = type(high)(**{**vars(high), "pressure": 2.0e5})
    with pytest.raises(ParameterError, match="2 bar is outside 0.8 to 1.6 bar"):
        fit([*files, high], shipped, params=SHARED, tables={"mu_y": None})
    assert math.isfinite(high.load)


def test_replay_with_tables_equals_the_rig_run_sample_by_sample(truth) -> None:
    # The fit's batched replay interpolates the tables at each step's load and the file's
    # pressure exactly as the rig's TyreModel does (a load ramp crosses the load nodes).
    inputs = rig.steer_ramp(truth, 1.0, math.radians(20), math.radians(10), 15e3, 0.005, 0.5)
    inputs = rig.RigInputs(
        inputs.t, inputs.v_x, inputs.v_y, inputs.omega, np.linspace(5e3, 35e3, len(inputs.t))
    )
    for pressure in (0.9e5, 1.5e5):
        batch = rig.replay_forces([truth, truth.without_tables(), truth], inputs, pressure)
        single = rig.run(truth, inputs, pressure=pressure)
        assert np.array_equal(batch[0, :, 1], single["F_y"])
        assert np.array_equal(batch[2], batch[0])
        assert not np.allclose(batch[1, :, 1], batch[0, :, 1])


def test_a_pressure_column_must_hold_one_pressure(clean, tmp_path) -> None:
    lines = clean[0].path.read_text().splitlines()
    column = lines[0].split(",").index("pressure")
    rows = [r.split(",") for r in lines[1:]]
    rows[5][column] = "0.9e5"  # 12.5 % above the file's 0.8 bar
    bad = tmp_path / "drift.csv"
    bad.write_text("\n".join([lines[0], *(",".join(r) for r in rows)]) + "\n")
    with pytest.raises(ParameterError, match=r"drift.csv: row 7, column pressure: 90000 Pa is"):
        read_measurement(bad)
    with pytest.raises(ParameterError, match="has a column pressure and a pressure given"):
        read_measurement(clean[0].path, 1.6e5)
    assert read_measurement(clean[0].path).pressure == PRESSURES[0]
