"""The parameter vector of a fit: names, groups, fixed parameters, bounds and scaling."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fit_cases import measure, slip_sweep, steer_ramp

from hohenheim import ParameterError, load_tyre
from hohenheim.fit.parameters import ParameterSpace, resolve_name, select
from hohenheim.params import SCHEMA


@pytest.fixture(scope="module")
def files():
    tyre = load_tyre("520-70R38")
    ramp = measure(tyre, steer_ramp(tyre, 2, 5, 2.0, 0.01), "ramp.csv")
    sweep = measure(tyre, slip_sweep(tyre, 2.0, 0.01, sweep=1.0), "sweep.csv")
    return tyre, ramp, sweep


def test_names_symbols_keys_and_groups(files) -> None:
    tyre, ramp, sweep = files
    assert resolve_name("c1y") == "stiffness.lateral_c1"
    assert resolve_name("lateral_c1") == "stiffness.lateral_c1"
    assert resolve_name("damping.vertical") == "damping.vertical"
    with pytest.raises(ParameterError, match="ambiguous"):
        resolve_name("vertical")
    with pytest.raises(ParameterError, match="unknown parameter 'c3y'; allowed: the groups"):
        resolve_name("c3y")
    # --fix holds one parameter: its error does not offer the groups it refuses.
    with pytest.raises(ParameterError) as err:
        resolve_name("damping", "--fix")
    assert "unknown parameter 'damping'" in str(err.value)
    assert "groups" not in str(err.value)
    # A steer ramp excites only F_y: the stiffness group means the lateral springs there.
    assert select(["stiffness"], [], [ramp], tyre) == [
        "stiffness.lateral_c1",
        "stiffness.lateral_c2",
    ]
    assert len(select(None, [], [ramp, sweep], tyre)) == 10
    assert "stiffness.lateral_c2" not in select(["stiffness"], ["c2y"], [ramp, sweep], tyre)


def test_fixed_and_fitted_at_once_and_unfittable_are_errors(files) -> None:
    tyre, ramp, _ = files
    with pytest.raises(ParameterError, match="cannot be fixed and fitted at once"):
        select(["c1y", "c2y"], ["lateral_c2"], [ramp], tyre)
    with pytest.raises(ParameterError, match="rolling-resistance moment"):
        select(["rolling_resistance"], [], [ramp], tyre)
    with pytest.raises(ParameterError, match="no parameter left"):
        select(["stiffness"], ["c1y", "c2y"], [ramp], tyre)


def test_bounds_and_scaling_follow_the_schema(files) -> None:
    tyre = files[0]
    names = ["stiffness.lateral_c1", "stiffness.lateral_c2", "damping.lateral"]
    space = ParameterSpace.build(tyre, names)
    c1, c2, d = space.parameters
    assert c1.log and d.log and not c2.log  # 1..1e8 and 0..1e6 span decades; 0.5..1.5 not
    assert (c1.low, c1.high) == (SCHEMA["stiffness"]["lateral_c1"].low, 1e8)
    assert d.low == pytest.approx(1e-9 * 1e6)  # the zero lower bound floored for the log
    x = space.x_start()
    assert x[0] == pytest.approx(math.log(88.25e3))
    np.testing.assert_allclose(space.values(x), [88.25e3, 0.96, 2700.0])
    low, high = space.x_bounds()
    assert np.all(low < x) and np.all(x < high)
    assert space.tyre(space.values(x)) == tyre
