"""Identifiability warnings: wide intervals and strong correlations, each with the manoeuvre
that would pin the parameters down."""

from __future__ import annotations

import numpy as np

from hohenheim.fit.identifiability import pair_advice, warnings_for
from hohenheim.fit.statistics import uncertainty

NAMES = ["stiffness.lateral_c1", "stiffness.lateral_c2", "damping.lateral"]


def test_two_steering_rates_separate_the_lateral_stiffness_from_the_damping() -> None:
    for spring in NAMES[:2]:
        assert "two steering rates" in pair_advice(spring, "damping.lateral")
    assert "two sweep rates" in pair_advice("stiffness.longitudinal_c1", "damping.longitudinal")
    assert "saturation" in pair_advice("tyre_ground.lateral_peak", "tyre_ground.lateral_shape")
    assert "pure longitudinal and pure lateral" in pair_advice(NAMES[0], "damping.longitudinal")


def test_warnings_name_wide_intervals_strong_correlations_and_bounds() -> None:
    estimate = np.array([88e3, 0.96, 2700.0])
    low = np.array([87e3, 0.95, 1000.0])  # d_y: 3400 wide > 1350
    high = np.array([89e3, 0.97, 4400.0])
    corr = np.array([[1.0, 0.2, 0.99], [0.2, 1.0, 0.1], [0.99, 0.1, 1.0]])
    messages = warnings_for(NAMES, estimate, low, high, corr, [False, True, False])
    assert len(messages) == 3
    assert messages[0].startswith("c2y (stiffness.lateral_c2): ended on a bound")
    assert messages[1].startswith("d_y (damping.lateral): 95 % interval [1000, 4400]")
    assert "steering rates" in messages[1]
    assert messages[2].startswith("c1y and d_y correlate (r = +0.990)")


def test_a_parameter_the_data_do_not_see_is_undetermined() -> None:
    """A zero Jacobian column: infinite standard error, no correlation, the others intact."""
    rng = np.random.default_rng(0)
    jac = np.column_stack([rng.standard_normal(200), rng.standard_normal(200), np.zeros(200)])
    r = 0.1 * rng.standard_normal(200)
    u = uncertainty(r, jac, np.array([1.0, 2.0, 3.0]), np.ones(3))
    assert np.isinf(u.std_error[2]) and np.all(np.isfinite(u.std_error[:2]))
    assert np.isnan(u.correlation[0, 2]) and u.correlation[2, 2] == 1.0
    # Linear least squares oracle: cov = s^2 (J^T J)^-1 for the seen parameters.
    seen = jac[:, :2]
    expected = (r @ r / (200 - 3)) * np.linalg.inv(seen.T @ seen)
    np.testing.assert_allclose(u.std_error[:2], np.sqrt(np.diag(expected)), rtol=1e-10)
    messages = warnings_for(NAMES, np.ones(3), u.low, u.high, u.correlation, [False] * 3)
    assert (
        messages == [m for m in messages if m.startswith("d_y (damping.lateral): not determined")]
        and len(messages) == 1
    )
