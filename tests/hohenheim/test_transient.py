"""Transient behaviour: first-order relaxation and the paper's findings (design brief 6).

Relaxation oracle: for pure lateral slip, linear spring (c2y = 1) and no damping, the
deflection obeys ``df/dt = V*tan(a) - V*tan(a_st(c*f))``; in the linear range of the curve
``a_st ~ F/C_a`` with ``C_a = mu_y*k_y*F_z``, so the force rises as
``F_ss*(1 - exp(-x/sigma))`` over the travelled distance ``x`` with relaxation length
``sigma = C_a/c_y``, independent of speed. Likewise longitudinally with ``C_s = mu_x*k_x*F_z``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hohenheim import TyreModel, rig
from hohenheim import curves as c

LOAD = 20e3
MU_X, K_X, MU_Y, K_Y = 0.85, 10.0, 0.70, 7.0
KMH = 1.0 / 3.6


def step_history(tyre, v_x, v_y, omega, duration, dt=0.002, component="y"):
    model = TyreModel([tyre])
    n = int(round(duration / dt))
    t = dt * np.arange(1, n + 1)
    force = np.zeros(n)
    for i in range(n):
        result = model.step([v_x], [v_y], [omega], [LOAD], dt)
        force[i] = result.force_y[0] if component == "y" else result.force_x[0]
    return t, force


def first_order_fit(t, force, steady):
    """Time constant of ``steady*(1 - exp(-t/tau))`` fitted to the rise (log-linear), the
    largest residual of that fit relative to ``steady``, and the force at ``t = tau``."""
    rising = force < 0.95 * steady
    slope = np.polyfit(t[rising], np.log(1.0 - force[rising] / steady), 1)[0]
    tau = -1.0 / slope
    residual = np.max(np.abs(force - steady * (1.0 - np.exp(-t / tau)))) / steady
    return tau, residual, float(np.interp(tau, t, force)) / steady


def lateral_step(tyre, speed, angle):
    sigma = MU_Y * K_Y * LOAD / tyre.stiffness.lateral_c1
    v_x, v_y = speed * math.cos(angle), -speed * math.sin(angle)
    t, force = step_history(tyre, v_x, v_y, v_x / tyre.geometry.rolling_radius, 9 * sigma / speed)
    steady = LOAD * MU_Y * (1.0 - math.exp(-K_Y * angle))
    return t, force, steady, sigma


@pytest.fixture(scope="module")
def linear_lateral(rear):
    return rear.with_values(**{"stiffness.lateral_c2": 1.0, "damping.lateral": 0.0})


@pytest.fixture(scope="module")
def linear_longitudinal(rear):
    return rear.with_values(**{"stiffness.longitudinal_c2": 1.0, "damping.longitudinal": 0.0})


@pytest.mark.parametrize("speed_kmh", [2.0, 5.0])
def test_lateral_step_is_first_order_with_relaxation_length_ca_over_cy(linear_lateral, speed_kmh):
    speed = speed_kmh * KMH
    angle = math.radians(0.1)  # k_y*a = 0.012: the linear range of the curve
    t, force, steady, sigma = lateral_step(linear_lateral, speed, angle)
    assert force[-1] == pytest.approx(steady, rel=1e-3)
    assert np.all(np.diff(force) >= 0.0)
    tau, residual, at_tau = first_order_fit(t, force, steady)
    assert residual < 0.01
    assert at_tau == pytest.approx(1.0 - math.exp(-1.0), abs=0.03)
    assert speed * tau == pytest.approx(sigma, rel=0.05)  # measured: 1 % short of C_a/c_y


def test_lateral_relaxation_length_is_independent_of_speed(linear_lateral):
    """The paper's Fig. 5 (right): 2 and 5 km/h give the same relaxation length."""
    angle = math.radians(0.5)
    lengths = []
    for speed_kmh in (2.0, 5.0):
        speed = speed_kmh * KMH
        t, force, steady, _ = lateral_step(linear_lateral, speed, angle)
        lengths.append(speed * first_order_fit(t, force, steady)[0])
    assert lengths[0] == pytest.approx(lengths[1], rel=0.05)  # measured: 0.1 %


def test_lateral_step_at_half_a_degree_follows_the_nonlinear_ode(linear_lateral):
    """At 0.5 deg the curve already bends (k_y*a = 0.06), so the rise is slightly faster than
    C_a/c_y; it must follow the model's scalar ODE in distance, integrated independently:
    ``dF/dx = c_y*(tan a - tan a_st(F))``."""
    speed, angle = 2.0 * KMH, math.radians(0.5)
    t, force, steady, sigma = lateral_step(linear_lateral, speed, angle)
    c_y = linear_lateral.stiffness.lateral_c1

    def rate(f):
        a_st = c.exponential_inverse(f / LOAD, MU_Y, K_Y, math.radians(80.0))
        return c_y * (math.tan(angle) - math.tan(a_st))

    x_end, n = speed * t[-1], 20000
    h = x_end / n
    f, reference = 0.0, [0.0]
    for _ in range(n):  # classical RK4 in distance
        k1 = rate(f)
        k2 = rate(f + 0.5 * h * k1)
        k3 = rate(f + 0.5 * h * k2)
        k4 = rate(f + h * k3)
        f += h * (k1 + 2 * k2 + 2 * k3 + k4) / 6
        reference.append(f)
    # The ODE is driven by V = |v_x| = v*cos(a): distance along the heading is v*cos(a)*t.
    x = np.linspace(0.0, x_end, n + 1)
    expected = np.interp(speed * math.cos(angle) * t, x, reference)
    assert np.max(np.abs(force - expected)) < 0.005 * steady
    tau = first_order_fit(t, force, steady)[0]
    assert speed * tau < sigma  # the bent curve relaxes faster than the linear estimate


@pytest.mark.parametrize("speed_kmh", [2.0, 5.0])
def test_longitudinal_step_is_first_order_with_relaxation_length_cs_over_cx(
    linear_longitudinal, speed_kmh
):
    speed = speed_kmh * KMH
    slip = 0.001  # k_x*s = 0.01
    radius = linear_longitudinal.geometry.rolling_radius
    sigma = MU_X * K_X * LOAD / linear_longitudinal.stiffness.longitudinal_c1
    omega = float(rig.spin_rate_for_slip(slip, speed, radius))
    t, force = step_history(
        linear_longitudinal, speed, 0.0, omega, 9 * sigma / speed, component="x"
    )
    steady = LOAD * MU_X * (1.0 - math.exp(-K_X * slip))
    assert force[-1] == pytest.approx(steady, rel=1e-3)
    tau, residual, at_tau = first_order_fit(t, force, steady)
    assert residual < 0.01
    assert at_tau == pytest.approx(1.0 - math.exp(-1.0), abs=0.03)
    # Driven wheel: V = r*omega = v/(1 - s), and the deflection drive is measured at V.
    assert speed / (1.0 - slip) * tau == pytest.approx(sigma, rel=0.05)  # measured: < 1 %


def test_paper_tyre_lateral_rise_is_first_order_like(rear):
    """The paper's parameters (c2y = 0.96, d_y = 2.7 kN s/m) give the same first-order rise."""
    speed, angle = 2.0 * KMH, math.radians(0.1)
    t, force, steady, sigma = lateral_step(rear, speed, angle)
    tau, residual, at_tau = first_order_fit(t, force, steady)
    assert residual < 0.03
    assert at_tau == pytest.approx(1.0 - math.exp(-1.0), abs=0.03)


# --- The paper's Fig. 5: steering ramps at 2 km/h -------------------------------------------


@pytest.fixture(scope="module")
def steer_ramps(rear):
    final = math.radians(8.0)
    runs = {}
    for rate_deg in (5.0, 10.0):
        inputs = rig.steer_ramp(rear, 2.0 * KMH, math.radians(rate_deg), final, hold=10.0)
        runs[rate_deg] = rig.run(rear, inputs)
    return runs


def test_steer_ramp_force_rises_monotonically_to_the_curve(steer_ramps):
    steady = LOAD * MU_Y * (1.0 - math.exp(-K_Y * math.radians(8.0)))
    for run in steer_ramps.values():
        force = run["F_y"]
        assert np.all(np.diff(force) >= -1e-9 * steady)
        assert force[-1] == pytest.approx(steady, rel=2e-4)
        assert np.max(force) <= steady * (1 + 1e-9)  # no overshoot
        assert np.all(np.abs(run["F_x"]) < 1e-6 * steady)


def test_faster_steering_leads(steer_ramps):
    slow, fast = steer_ramps[5.0], steer_ramps[10.0]
    n = min(len(slow["t"]), len(fast["t"]))
    assert np.all(fast["F_y"][:n] >= slow["F_y"][:n] - 1e-9)
    rising = (fast["t"][:n] > 0.1) & (fast["t"][:n] < 4.0)
    assert np.all(fast["F_y"][:n][rising] > slow["F_y"][:n][rising])


def test_steer_ramp_settles_with_the_local_first_order_rate(rear, steer_ramps):
    """After the ramp the approach is exponential with the rate of the model linearised about
    the steady state: ``lambda = V*(1 + tan^2 a)*da_st/dF*dF/df`` with
    ``da_st/dF = exp(k_y*a)/(mu_y*k_y*F_z)`` and ``dF/df = c2y*F/f``."""
    angle = math.radians(8.0)
    steady = LOAD * MU_Y * (1.0 - math.exp(-K_Y * angle))
    s = rear.stiffness
    deflection = (steady / s.lateral_c1) ** (1.0 / s.lateral_c2)
    speed = 2.0 * KMH * math.cos(angle)
    rate = (
        speed
        * (1.0 + math.tan(angle) ** 2)
        * math.exp(K_Y * angle)
        / (MU_Y * K_Y * LOAD)
        * s.lateral_c2
        * steady
        / deflection
    )
    for run in steer_ramps.values():
        t, gap = run["t"], steady - run["F_y"]
        tail = (gap < 0.05 * steady) & (gap > 1e-4 * steady)
        measured = -np.polyfit(t[tail], np.log(gap[tail]), 1)[0]
        assert measured == pytest.approx(rate, rel=0.05)


def test_steer_ramp_inputs_scale_with_speed_in_distance(rear):
    """Relaxation is a length: at 5 km/h with 2.5x the steering rate (the same angle per metre)
    the force over travelled distance is the same as at 2 km/h (damping aside, which is small)."""
    tyre = rear.with_values(**{"damping.lateral": 0.0})
    final = math.radians(6.0)
    runs = []
    for speed_kmh, rate_deg in ((2.0, 4.0), (5.0, 10.0)):
        dt = 0.002 * 2.0 / speed_kmh  # the same distance per step
        inputs = rig.steer_ramp(tyre, speed_kmh * KMH, math.radians(rate_deg), final, dt=dt)
        run = rig.run(tyre, inputs)
        runs.append((speed_kmh * KMH * run["t"], run["F_y"]))
    (x0, f0), (x1, f1) = runs
    distance = np.linspace(0.0, min(x0[-1], x1[-1]), 400)
    np.testing.assert_allclose(
        np.interp(distance, x0, f0), np.interp(distance, x1, f1), atol=2e-3 * f0[-1]
    )


# --- The paper's Fig. 6: slip sweeps at constant slip angle ---------------------------------


def sweep(tyre, angle_deg, duration, dt=0.002):
    inputs = rig.slip_sweep(
        tyre, 2.0 * KMH, math.radians(angle_deg), -0.6, 0.6, duration, dt=dt, lead_in=3.0
    )
    run = rig.run(tyre, inputs)
    after_lead_in = inputs.t >= 3.0
    return run["F_x"][after_lead_in], run["F_y"][after_lead_in], run["slip"][after_lead_in]


@pytest.mark.parametrize("angle_deg", [2.0, 4.0, 6.0])
def test_dynamic_sweep_moves_lateral_maximum_to_positive_longitudinal_force(rear, angle_deg):
    """-60 % to +60 % slip in 5 s at 2 km/h, starting from the steady state at -60 % (lead-in):
    the maximum of F_y lies at positive F_x (the paper's Fig. 6)."""
    force_x, force_y, slip = sweep(rear, angle_deg, 5.0)
    peak = int(np.argmax(force_y))
    assert force_x[peak] > 0.0
    assert slip[peak] > 0.0
    assert 0 < peak < len(force_y) - 1  # an interior maximum, not the end of the sweep


@pytest.mark.parametrize("angle_deg", [2.0, 4.0, 6.0, 8.0])
def test_dynamic_sweep_maximum_moves_towards_positive_force(rear, angle_deg):
    """At every slip angle the dynamic maximum lies at positive slip and at a larger F_x than
    the steady-state maximum. (With the shipped, assumed curves, 8 deg keeps it at about
    -3 kN: moved from -11.7 kN but not past zero; the first three angles pass zero.) This is
    the ``independent`` form, selected explicitly since the friction ellipse became the
    default (test_combined_slip has the ellipse's sweeps)."""
    rear = rear.with_values(**{"tyre_ground.combined_slip": "independent"})
    force_x, force_y, slip = sweep(rear, angle_deg, 5.0)
    peak = int(np.argmax(force_y))
    slips = np.linspace(-0.6, 0.6, 601)
    steady = np.array([steady_combined(s, math.radians(angle_deg)) for s in slips])
    steady_peak = int(np.argmax(steady[:, 1]))
    assert slip[peak] > 0.0 > slips[steady_peak]
    assert force_x[peak] > steady[steady_peak, 0] + 0.25 * LOAD


def test_quasi_static_sweep_has_lateral_maximum_at_non_positive_longitudinal_force(rear):
    """A very slow sweep (500 s) is quasi-static: the maximum is at zero or negative F_x, as in
    the steady-state curves of the literature the paper cites."""
    force_x, force_y, slip = sweep(rear, 4.0, 500.0, dt=0.01)
    peak = int(np.argmax(force_y))
    assert force_x[peak] <= 0.0
    assert slip[peak] <= 0.0


def steady_combined(slip, angle, radius=0.8, speed=2.0 * KMH):
    """Steady state of the ``independent`` form's equations (bisection, see test_steady_state)."""
    v_x, v_y = speed * math.cos(angle), -speed * math.sin(angle)
    omega = float(rig.spin_rate_for_slip(slip, v_x, radius))
    u = np.array([radius * omega - v_x, -v_y])
    target = np.hypot(*u) / max(abs(radius * omega), abs(v_x))
    direction = u / np.hypot(*u)
    low, high = 0.0, min(MU_X * LOAD / max(abs(direction[0]), 1e-300), MU_Y * LOAD / direction[1])
    for _ in range(100):
        mid = 0.5 * (low + high)
        fx, fy = mid * direction
        s_st = c.exponential_inverse(fx / LOAD, MU_X, K_X, 1.0)
        a_st = c.exponential_inverse(fy / LOAD, MU_Y, K_Y, math.radians(80.0))
        low, high = (mid, high) if math.hypot(s_st, math.tan(a_st)) < target else (low, mid)
    return 0.5 * (low + high) * direction


@pytest.mark.parametrize("angle_deg", [2.0, 4.0, 6.0, 8.0])
def test_pointwise_steady_states_have_lateral_maximum_at_negative_longitudinal_force(angle_deg):
    slips = np.linspace(-0.6, 0.6, 1201)
    forces = np.array([steady_combined(s, math.radians(angle_deg)) for s in slips])
    peak = int(np.argmax(forces[:, 1]))
    assert forces[peak, 0] < 0.0 and slips[peak] < 0.0


def test_quasi_static_sweep_follows_the_pointwise_steady_states(rear):
    """The ``independent`` form against its steady states (selected explicitly since the
    friction ellipse became the default)."""
    rear = rear.with_values(**{"tyre_ground.combined_slip": "independent"})
    force_x, force_y, slip = sweep(rear, 4.0, 500.0, dt=0.01)
    pick = np.linspace(0, len(slip) - 1, 25).astype(int)
    expected = np.array([steady_combined(s, math.radians(4.0)) for s in slip[pick]])
    np.testing.assert_allclose(force_x[pick], expected[:, 0], atol=0.01 * LOAD)
    np.testing.assert_allclose(force_y[pick], expected[:, 1], atol=0.01 * LOAD)
