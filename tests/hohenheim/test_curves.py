"""Characteristic curves: exponential and tabulated (PCHIP) forms and their inverses."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hohenheim import ExponentialCurve, TabulatedCurve
from hohenheim import curves as c
from hohenheim import kernel as k

CURVE = ExponentialCurve(peak=0.85, shape=10.0, x_max=1.0)
POINTS_X = (0.0, 0.05, 0.1, 0.2, 0.4, 1.0)
POINTS_Y = (0.0, 0.30, 0.48, 0.62, 0.70, 0.72)


def test_exponential_ratio_is_the_formula():
    x = np.linspace(-1.0, 1.0, 41)
    expected = np.sign(x) * 0.85 * (1.0 - np.exp(-10.0 * np.abs(x)))
    np.testing.assert_allclose(CURVE.ratio(x), expected, rtol=1e-14, atol=1e-15)
    for value in x:
        assert c.exponential_ratio(value, 0.85, 10.0) == pytest.approx(
            math.copysign(0.85 * (1.0 - math.exp(-10.0 * abs(value))), value), abs=1e-15
        )


def test_exponential_slope_at_origin_is_peak_times_shape():
    h = 1e-7
    assert CURVE.ratio(h) / h == pytest.approx(0.85 * 10.0, rel=1e-5)


@settings(max_examples=200, deadline=None)
@given(x=st.floats(-0.999, 0.999), peak=st.floats(0.05, 2.0), shape=st.floats(0.5, 50.0))
def test_exponential_inverse_inverts_inside_the_range(x, peak, shape):
    curve = ExponentialCurve(peak, shape, 1.0)
    ratio = curve.ratio(x)
    if abs(ratio) >= peak * (1.0 - 1e-9):  # numerically at the peak: inverse is ill-posed
        return
    # Conditioning: d x / d ratio = exp(shape*|x|) / (peak*shape).
    tolerance = 1e-12 + 1e-14 * math.exp(shape * abs(x)) / (peak * shape)
    assert float(curve.inverse(ratio)) == pytest.approx(x, abs=max(tolerance, 1e-12 * abs(x)))


def test_exponential_inverse_clamps():
    # The peak itself and anything beyond give x_max; just below the peak it is still clamped.
    for ratio in (0.85, 0.9, 5.0, math.inf):
        assert c.exponential_inverse(ratio, 0.85, 10.0, 1.0) == 1.0
        assert c.exponential_inverse(-ratio, 0.85, 10.0, 1.0) == 1.0
    ratio_at_x_max = CURVE.ratio(1.0)
    assert c.exponential_inverse(0.5 * (ratio_at_x_max + 0.85), 0.85, 10.0, 1.0) == 1.0
    assert float(CURVE.inverse(-0.9)) == -1.0
    assert c.exponential_inverse(0.0, 0.85, 10.0, 1.0) == 0.0


def test_exponential_inverse_is_magnitude_and_method_is_signed():
    assert c.exponential_inverse(-0.3, 0.85, 10.0, 1.0) > 0.0
    assert float(CURVE.inverse(-0.3)) == pytest.approx(-c.exponential_inverse(0.3, 0.85, 10.0, 1.0))


def tabulated() -> TabulatedCurve:
    return TabulatedCurve(POINTS_X, POINTS_Y)


def test_tabulated_passes_through_its_points():
    curve = tabulated()
    np.testing.assert_allclose(curve.ratio(np.array(POINTS_X)), POINTS_Y, atol=1e-14)
    np.testing.assert_allclose(curve.ratio(-np.array(POINTS_X)), -np.array(POINTS_Y), atol=1e-14)


def test_tabulated_is_monotone_and_bounded_between_points():
    curve = tabulated()
    x = np.linspace(0.0, 1.0, 20001)
    y = curve.ratio(x)
    assert np.all(np.diff(y) >= -1e-15)
    for (x0, y0), (x1, y1) in zip(
        zip(POINTS_X[:-1], POINTS_Y[:-1], strict=True),
        zip(POINTS_X[1:], POINTS_Y[1:], strict=True),
        strict=True,
    ):
        inside = (x >= x0) & (x <= x1)
        assert np.all(y[inside] >= y0 - 1e-15) and np.all(y[inside] <= y1 + 1e-15)


@settings(max_examples=60, deadline=None)
@given(
    steps=st.lists(st.floats(0.01, 1.0), min_size=2, max_size=8),
    rises=st.lists(st.floats(0.001, 1.0), min_size=8, max_size=8),
)
def test_tabulated_random_tables_are_monotone(steps, rises):
    xs = np.concatenate([[0.0], np.cumsum(steps)])
    ys = np.concatenate([[0.0], np.cumsum(rises[: len(steps)])])
    curve = TabulatedCurve(tuple(xs), tuple(ys))
    x = np.linspace(0.0, xs[-1], 4001)
    y = curve.ratio(x)
    assert np.all(np.diff(y) >= -1e-12)
    np.testing.assert_allclose(curve.ratio(xs), ys, atol=1e-12)
    dense_x, dense_y = curve.dense()
    assert np.all(np.diff(dense_y) > 0.0) and np.all(np.diff(dense_x) > 0.0)


def test_tabulated_is_held_beyond_the_last_point():
    curve = tabulated()
    assert float(curve.ratio(3.0)) == pytest.approx(0.72)
    xs, ys = curve.dense()
    assert c.table_ratio(3.0, xs, ys) == pytest.approx(ys[-1])
    assert c.table_ratio(-3.0, xs, ys) == pytest.approx(-ys[-1])


@pytest.mark.parametrize(
    ("xs", "ys", "said"),
    [
        ((0.0, 0.2, 0.1), (0.0, 0.5, 0.6), "point 3 (0.1, 0.6) does not rise above point 2"),
        ((0.0, 0.1, 0.2), (0.0, 0.6, 0.5), "point 3 (0.2, 0.5) does not rise"),
        ((0.0, 0.1, 0.2), (0.0, 0.5, 0.5), "strictly increasing"),
        ((0.1, 0.2, 0.3), (0.0, 0.5, 0.6), "start at (0, 0)"),
        ((0.0, 0.1, 0.2), (0.1, 0.5, 0.6), "start at (0, 0)"),
        ((0.0,), (0.0,), "at least 2 points"),
        ((0.0, 0.1), (0.0, 0.5, 0.6), "(got 2 and 3 values)"),
        ((0.0, math.nan, 0.2), (0.0, 0.5, 0.6), "point 2 (nan, 0.5) is not finite"),
    ],
)
def test_tabulated_rejects_bad_tables_saying_where(xs, ys, said):
    with pytest.raises(ValueError) as err:
        TabulatedCurve(xs, ys)
    assert said in str(err.value)


def test_table_inverse_inverts_table_ratio():
    xs, ys = tabulated().dense()
    for x in np.linspace(0.0, 0.999, 173):
        ratio = c.table_ratio(x, xs, ys)
        assert c.table_inverse(ratio, xs, ys, 1.0) == pytest.approx(x, abs=1e-9)
        assert c.table_inverse(-ratio, xs, ys, 1.0) == pytest.approx(x, abs=1e-9)
    # At and beyond the last ratio: the last abscissa, clamped to x_max.
    assert c.table_inverse(5.0, xs, ys, 1.0) == 1.0
    assert c.table_inverse(5.0, xs, ys, 0.5) == 0.5


def test_tabulated_inverse_method_is_signed():
    curve = tabulated()
    for x in (0.03, 0.15, 0.3):
        ratio = float(curve.ratio(x))
        assert float(curve.inverse(ratio)) == pytest.approx(x, abs=2e-4)
        assert float(curve.inverse(-ratio)) == pytest.approx(-x, abs=2e-4)


def test_dense_table_of_exponential_curve_is_the_curve():
    xs, ys = CURVE.dense()
    assert xs[0] == 0.0 and xs[-1] == 1.0 and len(xs) == c.DENSE_POINTS
    np.testing.assert_allclose(ys, 0.85 * (1.0 - np.exp(-10.0 * xs)), rtol=1e-14)


def test_kernel_steady_slip_uses_the_inverse_curve(rear):
    from hohenheim import pack_params

    params, tables = pack_params([rear])
    p, table = params[0], tables[0]
    load = 20e3
    for slip in (0.01, 0.1, 0.5):
        force = load * 0.85 * (1.0 - math.exp(-10.0 * slip))
        assert k.steady_slip(force, load, p, table) == pytest.approx(slip, rel=1e-10)
        assert k.steady_slip(-force, load, p, table) == pytest.approx(slip, rel=1e-10)
    for angle in (0.01, 0.1, 0.5):
        force = load * 0.70 * (1.0 - math.exp(-7.0 * angle))
        assert k.steady_slip_angle(force, load, p, table) == pytest.approx(angle, rel=1e-10)
    # Clamps: at the peak, and with no load (nothing divides by zero).
    assert k.steady_slip(2 * load, load, p, table) == k.SLIP_MAX
    assert k.steady_slip_angle(2 * load, load, p, table) == k.SLIP_ANGLE_MAX
    assert k.steady_slip(100.0, 0.0, p, table) == k.SLIP_MAX
    assert k.steady_slip_angle(100.0, 0.0, p, table) == k.SLIP_ANGLE_MAX


def test_spring_law_and_its_inverse():
    for f in (-0.1, -1e-4, 0.0, 1e-6, 0.02, 0.3):
        force = k.spring_force(f, 300e3, 0.95)
        assert force == pytest.approx(math.copysign(300e3 * abs(f) ** 0.95, f), abs=1e-12)
        assert k.spring_deflection(force, 300e3, 0.95) == pytest.approx(f, abs=1e-15, rel=1e-12)
