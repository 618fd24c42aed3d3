"""Steady states under constant inputs against the characteristic curves (design brief 3, 6).

Time constants are about relaxation length / speed (about 0.6 m longitudinally, 1.1 m
laterally for the 520/70 R38 at 20 kN), so a few metres of travel reach the steady state.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hohenheim import TyreModel
from hohenheim import curves as c
from hohenheim.rig import spin_rate_for_slip

LOAD = 20e3
MU_X, K_X, MU_Y, K_Y = 0.85, 10.0, 0.70, 7.0
SPEED = 3.0  # m/s
TRAVEL = 24.0  # m: about 20 lateral relaxation lengths


def curve_x(slip: float) -> float:
    return LOAD * math.copysign(MU_X * (1.0 - math.exp(-K_X * abs(slip))), slip)


def curve_y(angle: float) -> float:
    return LOAD * math.copysign(MU_Y * (1.0 - math.exp(-K_Y * abs(angle))), angle)


def slip_st(force_x: float) -> float:
    return c.exponential_inverse(force_x / LOAD, MU_X, K_X, 1.0)


def tan_angle_st(force_y: float) -> float:
    return math.tan(c.exponential_inverse(force_y / LOAD, MU_Y, K_Y, math.radians(80.0)))


@pytest.mark.parametrize("slip", [-0.8, -0.3, -0.1, -0.03, -0.005, 0.005, 0.03, 0.1, 0.3, 0.8])
def test_pure_longitudinal_steady_state_is_the_curve(rear, run_constant, slip):
    omega = float(spin_rate_for_slip(slip, SPEED, rear.geometry.rolling_radius))
    result, fx, fy = run_constant(rear, SPEED, 0.0, omega, TRAVEL / SPEED)
    assert result.force_x[0] == pytest.approx(curve_x(slip), rel=1e-6)
    assert np.all(fy == 0.0)
    # Driven wheel pushes forward, braked wheel backward.
    assert math.copysign(1.0, result.force_x[0]) == math.copysign(1.0, slip)
    # Agricultural slip definition of eq. 2.
    r_omega = rear.geometry.rolling_radius * omega
    expected_slip = (r_omega - SPEED) / (r_omega if slip > 0 else SPEED)
    assert result.slip[0] == pytest.approx(expected_slip, rel=1e-12)
    assert result.slip[0] == pytest.approx(slip, rel=1e-9)
    assert result.slip_angle[0] == 0.0
    assert abs(result.deflection_rate_x[0]) < 1e-9


@pytest.mark.parametrize("angle_deg", [1, 2, 4, 6, 8, 10, -3, -10])
def test_pure_lateral_steady_state_is_the_curve(rear, run_constant, angle_deg):
    angle = math.radians(angle_deg)
    v_x, v_y = SPEED * math.cos(angle), -SPEED * math.sin(angle)
    omega = v_x / rear.geometry.rolling_radius  # free rolling: zero slip
    result, fx, fy = run_constant(rear, v_x, v_y, omega, TRAVEL / SPEED)
    assert result.force_y[0] == pytest.approx(curve_y(angle), rel=1e-6)
    assert abs(result.force_x[0]) < 1e-9 * LOAD
    assert result.slip_angle[0] == pytest.approx(math.atan(-v_y / abs(v_x)), abs=1e-14)
    assert result.slip_angle[0] == pytest.approx(angle, abs=1e-12)
    assert result.slip[0] == pytest.approx(0.0, abs=1e-12)
    # Positive slip angle (hub moving right) gives a positive, leftward force.
    assert math.copysign(1.0, result.force_y[0]) == math.copysign(1.0, angle)


@pytest.mark.parametrize(("slip", "angle_deg"), [(0.1, 0.0), (-0.2, 0.0), (0.0, 5.0), (0.15, 4.0)])
def test_reversing_mirrors_the_forces(rear, run_constant, slip, angle_deg):
    angle = math.radians(angle_deg)
    v_x, v_y = SPEED * math.cos(angle), -SPEED * math.sin(angle)
    omega = float(spin_rate_for_slip(slip, v_x, rear.geometry.rolling_radius))
    forward, _, _ = run_constant(rear, v_x, v_y, omega, 6.0)
    # Reversing with the same lateral hub velocity: F_x flips, F_y (opposing v_y) stays.
    backward, _, _ = run_constant(rear, -v_x, v_y, -omega, 6.0)
    assert backward.force_x[0] == pytest.approx(-forward.force_x[0], rel=1e-9, abs=1e-9)
    assert backward.force_y[0] == pytest.approx(forward.force_y[0], rel=1e-9, abs=1e-9)
    assert backward.slip[0] == pytest.approx(-forward.slip[0], abs=1e-12)
    # The full point reflection flips both.
    reflected, _, _ = run_constant(rear, -v_x, -v_y, -omega, 6.0)
    assert reflected.force_x[0] == pytest.approx(-forward.force_x[0], rel=1e-9, abs=1e-9)
    assert reflected.force_y[0] == pytest.approx(-forward.force_y[0], rel=1e-9, abs=1e-9)
    if slip and not angle_deg:
        assert forward.force_x[0] == pytest.approx(curve_x(slip), rel=1e-6)


def combined_oracle(slip: float, angle: float, radius: float) -> tuple[float, float]:
    """Steady state of the ``independent`` combined-slip equations, solved independently of the
    kernel.

    In steady state the deflection rates vanish, so the sliding velocity equals the kinematic
    drive ``u = (r*omega - v_x, -v_y)``; the force is parallel to it (design brief 3) and
    ``s_st(F_x)^2 + tan(a_st(F_y))^2 = (|u|/V)^2``. Bisection on the force magnitude.
    """
    v_x, v_y = SPEED * math.cos(angle), -SPEED * math.sin(angle)
    omega = float(spin_rate_for_slip(slip, v_x, radius))
    u = np.array([radius * omega - v_x, -v_y])
    reference = max(abs(radius * omega), abs(v_x))
    target = float(np.hypot(*u)) / reference
    direction = u / np.hypot(*u)
    high = min(
        MU_X * LOAD / max(abs(direction[0]), 1e-300), MU_Y * LOAD / max(abs(direction[1]), 1e-300)
    )
    low = 0.0
    for _ in range(200):
        mid = 0.5 * (low + high)
        fx, fy = mid * direction
        if math.hypot(slip_st(fx), tan_angle_st(fy)) < target:
            low = mid
        else:
            high = mid
    return tuple(0.5 * (low + high) * direction)


COMBINED = [(0.1, 4.0), (-0.1, 4.0), (0.3, 8.0), (-0.3, 2.0), (0.05, -6.0), (-0.6, 10.0)]


@pytest.mark.parametrize(("slip", "angle_deg"), COMBINED)
def test_combined_steady_state_solves_the_combined_equations(rear, run_constant, slip, angle_deg):
    """The ``independent`` form (the first default, selected explicitly since the friction
    ellipse became the default; test_combined_slip checks the ellipse's equations)."""
    rear = rear.with_values(**{"tyre_ground.combined_slip": "independent"})
    radius = rear.geometry.rolling_radius
    angle = math.radians(angle_deg)
    v_x, v_y = SPEED * math.cos(angle), -SPEED * math.sin(angle)
    omega = float(spin_rate_for_slip(slip, v_x, radius))
    result, _, _ = run_constant(rear, v_x, v_y, omega, 40.0 / SPEED)
    fx, fy = result.force_x[0], result.force_y[0]

    # Force direction equals the direction of (r*omega - v_x, -v_y).
    u = np.array([radius * omega - v_x, -v_y])
    reference = max(abs(radius * omega), abs(v_x))
    assert math.atan2(fy, fx) == pytest.approx(math.atan2(u[1], u[0]), abs=1e-6)
    # sqrt(s_st^2 + tan^2 a_st) = |u|/V, with s_st and a_st from the curve inverses.
    assert math.hypot(slip_st(fx), tan_angle_st(fy)) == pytest.approx(
        np.hypot(*u) / reference, rel=1e-6
    )
    # The sliding velocity (output) is parallel to the force, of magnitude V*sqrt(...).
    v_sl = np.array([result.sliding_velocity_x[0], result.sliding_velocity_y[0]])
    assert abs(v_sl[0] * fy - v_sl[1] * fx) <= 1e-6 * np.hypot(*v_sl) * math.hypot(fx, fy)
    assert v_sl @ np.array([fx, fy]) > 0.0
    assert np.hypot(*v_sl) == pytest.approx(
        reference * math.hypot(slip_st(fx), tan_angle_st(fy)), rel=1e-6
    )
    np.testing.assert_allclose(v_sl, u, rtol=1e-6, atol=1e-9)
    # And the independent solution of the same equations.
    expected = combined_oracle(slip, angle, radius)
    assert fx == pytest.approx(expected[0], rel=1e-5, abs=1e-3)
    assert fy == pytest.approx(expected[1], rel=1e-5, abs=1e-3)


def test_combined_slip_reduces_lateral_force(rear, run_constant):
    """A driven or braked wheel carries less lateral force than a free-rolling one.

    (F_x may exceed the pure-slip curve for a braked wheel: there |u|/V = sqrt(s^2 + tan^2 a)
    is larger than |s|, and the force points nearly along x.)"""
    radius = rear.geometry.rolling_radius
    angle = math.radians(4.0)
    v_x, v_y = SPEED * math.cos(angle), -SPEED * math.sin(angle)
    free = curve_y(angle)
    for slip in (-0.3, 0.3):
        omega = float(spin_rate_for_slip(slip, v_x, radius))
        result, _, _ = run_constant(rear, v_x, v_y, omega, 10.0)
        assert 0.0 < result.force_y[0] < free


def test_several_wheels_step_independently(rear):
    """The N-wheel kernel gives each wheel its own single-wheel result."""
    radius = rear.geometry.rolling_radius
    cases = [(0.1, 0.0), (0.0, 5.0), (-0.2, 3.0)]
    v_x = np.array([SPEED * math.cos(math.radians(a)) for _, a in cases])
    v_y = np.array([-SPEED * math.sin(math.radians(a)) for _, a in cases])
    omega = np.array(
        [float(spin_rate_for_slip(s, vx, radius)) for (s, _), vx in zip(cases, v_x, strict=True)]
    )
    together = TyreModel([rear] * 3)
    alone = [TyreModel([rear]) for _ in cases]
    for _ in range(500):
        joint = together.step(v_x, v_y, omega, [LOAD] * 3, 0.002)
        single = [
            m.step(v_x[i : i + 1], v_y[i : i + 1], omega[i : i + 1], [LOAD], 0.002)
            for i, m in enumerate(alone)
        ]
    for i in range(3):
        assert joint.force_x[i] == single[i].force_x[0]
        assert joint.force_y[i] == single[i].force_y[0]


def test_rolling_resistance_moment(rear):
    model = TyreModel([rear])
    radius = rear.geometry.rolling_radius
    forward = model.step([SPEED], [0.0], [SPEED / radius], [LOAD], 0.002)
    assert forward.rolling_moment[0] == pytest.approx(-0.03 * radius * LOAD, rel=1e-6)
    backward = model.step([-SPEED], [0.0], [-SPEED / radius], [LOAD], 0.002)
    assert backward.rolling_moment[0] == pytest.approx(0.03 * radius * LOAD, rel=1e-6)
    still = model.step([0.0], [0.0], [0.0], [LOAD], 0.002)
    assert still.rolling_moment[0] == 0.0
