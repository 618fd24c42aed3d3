"""Combined slip: the friction-ellipse form (default), the first ``independent`` form and the
paper's eqs. 4-7 as printed (design brief 3; docs/tyre-model.md).

Oracles are written here from the equations, independently of the kernel: the steady state of
each form (sliding velocity equal to the kinematic drive, bisection on the force magnitude),
finite differences for the Jacobians, the friction ellipse for the forces, and the paper's
findings (Fig. 6) and the review's numbers (issue 10) for the sweeps.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hohenheim import (
    ParameterError,
    TyreModel,
    combined_slip,
    kernel,
    load_tyre,
    pack_params,
    rig,
)
from hohenheim.params import COMBINED_SLIP_FORMS
from hohenheim.rig import spin_rate_for_slip

LOAD = 20e3
MU_X, K_X, MU_Y, K_Y = 0.85, 10.0, 0.70, 7.0
C_S, C_A = MU_X * K_X * LOAD, MU_Y * K_Y * LOAD  # N per unit slip, N/rad
SLIP_MAX, ANGLE_MAX = 1.0, math.radians(80.0)
KMH = 1.0 / 3.6
FORMS = tuple(COMBINED_SLIP_FORMS)
TYRES = Path(__file__).resolve().parents[2] / "hohenheim" / "tyres"
MEASURED_CURVES = """
[tyre_ground.longitudinal_curve]
slip = [0.0, 0.05, 0.1, 0.2, 0.4, 1.0]
force_ratio = [0.0, 0.30, 0.48, 0.62, 0.70, 0.72]

[tyre_ground.lateral_curve]
slip_angle = [0.0, 0.035, 0.07, 0.14, 0.35]
force_ratio = [0.0, 0.15, 0.27, 0.42, 0.55]
"""


def tyre(form: str, name: str = "520-70R38"):
    return load_tyre(name).with_values(**{"tyre_ground.combined_slip": form})


@pytest.fixture(scope="module")
def measured(tmp_path_factory):
    """The 520/70 R38 with tabulated curves (friction-ellipse form; its parameters constant, as
    a measured curve cannot sit beside tables of the peaks)."""
    path = tmp_path_factory.mktemp("tyres") / "measured.toml"
    constant = Path(__file__).parent / "constant-520-70R38.toml"
    path.write_text(constant.read_text() + MEASURED_CURVES)
    return load_tyre(path)


# --- the tyre-file key ---------------------------------------------------------------------


def test_default_is_the_ellipse_and_the_shipped_files_say_so(tmp_path):
    for path in TYRES.glob("*.toml"):
        assert 'combined_slip = "ellipse"' in path.read_text(), path.name
        assert load_tyre(path).tyre_ground.combined_slip == "ellipse"
    text = "\n".join(
        line
        for line in (TYRES / "520-70R38.toml").read_text().splitlines()
        if not line.startswith("combined_slip")
    )
    (tmp_path / "plain.toml").write_text(text)
    assert load_tyre(tmp_path / "plain.toml").tyre_ground.combined_slip == "ellipse"


@pytest.mark.parametrize("value", ['"elipse"', "1", '"Ellipse"', "true"])
def test_bad_combined_slip_names_file_key_and_allowed_values(tmp_path, value):
    text = (TYRES / "520-70R38.toml").read_text()
    text = text.replace('combined_slip = "ellipse"', f"combined_slip = {value}")
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ParameterError) as err:
        load_tyre(path)
    message = str(err.value)
    assert str(path) in message and "combined_slip" in message and "[tyre_ground]" in message
    assert all(f'"{form}"' in message for form in FORMS)
    assert "\n" not in message


def test_with_values_selects_and_validates_the_form():
    rear = load_tyre("520-70R38")
    for form in FORMS:
        chosen = rear.with_values(**{"tyre_ground.combined_slip": form})
        assert chosen.tyre_ground.combined_slip == form
        assert chosen.tyre_ground.lateral_peak == rear.tyre_ground.lateral_peak
        row = pack_params([chosen])[0][0]
        assert row[kernel.P_COMBINED_SLIP] == kernel.COMBINED_SLIP_CODES[form]
    with pytest.raises(ParameterError, match="combined_slip"):
        rear.with_values(**{"tyre_ground.combined_slip": "box"})
    with pytest.raises(ParameterError, match="combined_slip"):
        rear.with_values(**{"tyre_ground.combined_slip": 1.0})
    assert set(kernel.COMBINED_SLIP_CODES) == set(FORMS) == set(combined_slip.BY_NAME)


def test_every_declared_form_runs_in_the_kernel():
    """Each form of hohenheim.combined_slip reaches its own sliding function through the
    kernel's compiled switch (a form missing there would silently run another one) and gets the
    grip bound it declares. At this combined deflection the forms' sliding velocities differ by
    far more than the 1e-12 between compiled and interpreted arithmetic."""
    p, table = (a[0] for a in pack_params([tyre(combined_slip.DEFAULT)]))
    f_x, f_y, speed = 0.01, 0.008, 2.5  # m, m, m/s
    rows = {}
    for form in combined_slip.FORMS:
        rows[form.name] = p.copy()
        rows[form.name][kernel.P_COMBINED_SLIP] = form.code
    switched = {
        name: kernel.sliding_velocity_jacobian(f_x, f_y, speed, LOAD, row, table)
        for name, row in rows.items()
    }
    springs = kernel.spring_forces(f_x, f_y, p)  # N
    springs += kernel.spring_rates(f_x, f_y, *springs, p)  # N/m
    with kernel.plain_python():  # each form's own function, interpreted
        own = {
            form.name: getattr(kernel, form.sliding)(*springs, speed, LOAD, rows[form.name], table)
            for form in combined_slip.FORMS
        }
    for name, result in switched.items():
        assert result == pytest.approx(own[name], rel=1e-12, abs=1e-15)
    velocities = np.sort([result[0] for result in switched.values()])  # m/s, v_sl_x
    assert np.all(np.diff(velocities) > 1e-6 * np.abs(velocities[1:]))
    assert len(velocities) == len(FORMS)
    for form in combined_slip.FORMS:
        assert kernel.elliptic_bound(form.code) == form.elliptic


# --- independent oracles: the steady states of the three forms -----------------------------


def slip_st(force: float) -> float:
    """|s_st| of the exponential curve at |force| (N), with the clamps."""
    q = min(abs(force) / (MU_X * LOAD), 1.0)
    return SLIP_MAX if q >= 1.0 else min(-math.log(1.0 - q) / K_X, SLIP_MAX)


def tan_st(force: float) -> float:
    """tan|a_st| of the exponential curve at |force| (N), with the clamps."""
    q = min(abs(force) / (MU_Y * LOAD), 1.0)
    return math.tan(ANGLE_MAX if q >= 1.0 else min(-math.log(1.0 - q) / K_Y, ANGLE_MAX))


def ellipse_magnitude(fx: float, fy: float) -> float:
    """S of the friction-ellipse form (design brief 3), written out for the exponential curves."""
    ux, uy = fx / (MU_X * LOAD), fy / (MU_Y * LOAD)
    rho = math.hypot(ux, uy)
    if rho == 0.0:
        return 0.0
    s_x = min(-math.log(1.0 - rho) / K_X, SLIP_MAX) if rho < 1 else SLIP_MAX
    a_y = min(-math.log(1.0 - rho) / K_Y, ANGLE_MAX) if rho < 1 else ANGLE_MAX
    return (ux / rho) ** 2 * s_x + (uy / rho) ** 2 * math.tan(a_y)


def independent_magnitude(fx: float, fy: float) -> float:
    return math.hypot(slip_st(fx), tan_st(fy))


def paper_magnitude(fx: float, fy: float) -> float:
    """|v_sl|/V of eqs. 4-7: (s_st/|F_x| + tan a_st/|F_y|)*|F|, zero components by the limit."""
    g_x = slip_st(fx) / abs(fx) if fx else 1.0 / C_S
    g_y = tan_st(fy) / abs(fy) if fy else 1.0 / C_A
    return (g_x + g_y) * math.hypot(fx, fy)


MAGNITUDE = {
    "ellipse": ellipse_magnitude,
    "independent": independent_magnitude,
    "paper": paper_magnitude,
}


def drive(slip: float, angle: float, speed: float, radius: float = 0.8):
    """Hub velocities, spin rate, the kinematic drive u and the reference speed V."""
    v_x, v_y = speed * math.cos(angle), -speed * math.sin(angle)
    omega = float(spin_rate_for_slip(slip, v_x, radius))
    u = np.array([radius * omega - v_x, -v_y])
    return v_x, v_y, omega, u, max(abs(radius * omega), abs(v_x))


def steady_force(form: str, slip: float, angle: float, speed: float = 3.0) -> np.ndarray:
    """Steady state of a form: the sliding velocity equals u, so every form (all slide parallel
    to the force) has F = t*u/|u| with |v_sl(F)|/V = |u|/V; bisection on t up to the grip
    bound (the friction ellipse; the independent form's box). Where even the bound slides
    slower than that, the tread slides on the bound along u."""
    *_, u, reference = drive(slip, angle, speed)
    target = float(np.hypot(*u)) / reference
    n = u / np.hypot(*u)
    reach = (max if form == "independent" else math.hypot)(
        abs(n[0]) / (MU_X * LOAD), abs(n[1]) / (MU_Y * LOAD)
    )
    low, high = 0.0, 1.0 / reach
    if MAGNITUDE[form](*(high * n)) < target:
        return high * n
    for _ in range(200):
        mid = 0.5 * (low + high)
        low, high = (mid, high) if MAGNITUDE[form](*(mid * n)) < target else (low, mid)
    return 0.5 * (low + high) * n


def run_constant(params, v_x, v_y, omega, seconds, dt=0.002, load=LOAD, friction=1.0):
    model = TyreModel([params])
    for _ in range(int(round(seconds / dt))):
        result = model.step([v_x], [v_y], [omega], [load], dt, friction)
    return result


# --- pure slip -------------------------------------------------------------------------------


@pytest.mark.parametrize("form", FORMS)
@pytest.mark.parametrize(("slip", "angle_deg"), [(-0.3, 0.0), (0.05, 0.0), (0.0, 2.0), (0.0, -8.0)])
def test_pure_slip_steady_state(form, slip, angle_deg):
    """The ellipse and independent forms reduce to eqs. 1 and 3: the steady state is the curve.
    The paper's form does not (design brief 3): its cross terms tend to V*F_x/C_a and
    V*F_y/C_s, so its pure-slip steady state solves ``s = s_st(F) + F/C_a`` (and likewise
    ``tan a = tan a_st(F) + F/C_s``), which lies well below the curve."""
    angle = math.radians(angle_deg)
    v_x, v_y, omega, _, _ = drive(slip, angle, 3.0)
    result = run_constant(tyre(form), v_x, v_y, omega, 10.0)
    force = np.array([result.force_x[0], result.force_y[0]])
    curve = np.array(
        [
            math.copysign(MU_X * LOAD * (1 - math.exp(-K_X * abs(slip))), slip) if slip else 0.0,
            math.copysign(MU_Y * LOAD * (1 - math.exp(-K_Y * abs(angle))), angle) if angle else 0,
        ]
    )
    expected = steady_force(form, slip, angle)
    np.testing.assert_allclose(force, expected, rtol=1e-6, atol=1e-6)
    if form == "paper":
        assert np.all(np.abs(force) <= 0.9 * np.abs(curve))
        assert np.abs(force).sum() > 0.3 * np.abs(curve).sum()
    else:
        np.testing.assert_allclose(force, curve, rtol=1e-6, atol=1e-6)


# --- combined steady states ------------------------------------------------------------------

COMBINED = [(0.1, 4.0), (-0.1, 4.0), (0.3, 8.0), (-0.3, 2.0), (0.05, -6.0), (-0.6, 10.0)]


@pytest.mark.parametrize("form", ["ellipse", "paper"])
@pytest.mark.parametrize(("slip", "angle_deg"), COMBINED)
def test_combined_steady_state_solves_the_forms_equations(form, slip, angle_deg):
    angle = math.radians(angle_deg)
    v_x, v_y, omega, u, reference = drive(slip, angle, 3.0)
    result = run_constant(tyre(form), v_x, v_y, omega, 40.0 / 3.0)
    force = np.array([result.force_x[0], result.force_y[0]])
    v_sl = np.array([result.sliding_velocity_x[0], result.sliding_velocity_y[0]])
    assert math.atan2(force[1], force[0]) == pytest.approx(math.atan2(u[1], u[0]), abs=1e-6)
    expected = steady_force(form, slip, angle)
    np.testing.assert_allclose(force, expected, rtol=1e-5, atol=1e-3)
    if utilisation(*expected) < 1.0:  # inside the ellipse: no deflection rate
        np.testing.assert_allclose(v_sl, u, rtol=1e-6, atol=1e-9)
    else:  # the paper's form at -60 %, 10 deg: sliding on the rim, slower than u
        assert form == "paper" and np.hypot(*v_sl) < np.hypot(*u)


def test_ellipse_steady_states_never_leave_the_ellipse_and_the_independent_ones_do():
    """Issue 10's numbers for the first form, measured independently: the utilisation of the
    steady states reaches 1.01, 1.04 and 1.11 at 4, 6 and 8 deg; the ellipse's stays <= 1."""
    slips = np.linspace(-0.6, 0.6, 241)
    for angle_deg, issue in ((4.0, 1.01), (6.0, 1.04), (8.0, 1.11)):
        utilisation = {}
        for form in ("ellipse", "independent"):
            forces = np.array([steady_force(form, s, math.radians(angle_deg)) for s in slips])
            utilisation[form] = np.max(
                np.hypot(forces[:, 0] / (MU_X * LOAD), forces[:, 1] / (MU_Y * LOAD))
            )
        assert utilisation["ellipse"] <= 1.0
        assert utilisation["independent"] == pytest.approx(issue, abs=0.006)


def test_lateral_force_under_braking_at_4_deg():
    """At 4 deg, 10 % braking slip raises the steady lateral force by 22 % in the independent
    form (13 % under 10 % traction: issue 10), by about 8 % in the ellipse form (the
    prototype of design brief 3: sliding parallel to the force with mu_x k_x > mu_y k_y); the
    kernel's steady states are those of the oracles."""
    angle = math.radians(4.0)
    gains = {}
    for form in ("ellipse", "independent"):
        lateral = {}
        for slip in (-0.1, 0.0, 0.1):
            v_x, v_y, omega, _, _ = drive(slip, angle, 2.0 * KMH)
            force_y = run_constant(tyre(form), v_x, v_y, omega, 120.0, dt=0.01).force_y[0]
            assert force_y == pytest.approx(steady_force(form, slip, angle, 2.0 * KMH)[1], 1e-5)
            lateral[slip] = force_y
        gains[form] = (lateral[-0.1] / lateral[0.0] - 1, lateral[0.1] / lateral[0.0] - 1)
    assert gains["independent"][0] == pytest.approx(0.22, abs=0.01)
    assert gains["independent"][1] == pytest.approx(0.13, abs=0.01)
    assert gains["ellipse"][0] == pytest.approx(0.08, abs=0.01)
    assert abs(gains["ellipse"][1]) < gains["ellipse"][0]


# --- the friction ellipse over the whole input space ----------------------------------------

step_inputs = st.tuples(
    st.floats(-40.0, 40.0),  # v_x, m/s
    st.floats(-40.0, 40.0),  # v_y, m/s
    st.floats(-150.0, 150.0),  # omega, rad/s
    st.one_of(st.just(0.0), st.floats(0.0, 1e5), st.floats(0.0, 500.0)),  # load (lift-off: 0)
    st.one_of(st.just(1.0), st.floats(0.0, 1.5)),  # friction scale
)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    steps=st.lists(st.one_of(step_inputs, st.just(None)), min_size=1, max_size=25),
    first=step_inputs,
    dt=st.floats(1e-4, 0.01),
    f_x=st.one_of(st.floats(-0.2, 0.2), st.floats(-1e3, 1e3), st.just(0.0)),
    f_y=st.one_of(st.floats(-0.2, 0.2), st.floats(-1e3, 1e3), st.just(0.0)),
    which=st.sampled_from(["520-70R38", "420-70R28", "measured"]),
)
def test_no_step_leaves_the_friction_ellipse(steps, first, dt, f_x, f_y, which, measured):
    """Any state, any sequence of inputs (speeds, slip, slip angle, load, friction scale,
    lift-off; ``None`` repeats the last input, so runs also settle): the force of every step
    and the spring force of the new state lie in the friction ellipse (to rounding)."""
    params = measured if which == "measured" else load_tyre(which)
    assert params.tyre_ground.combined_slip == "ellipse"
    model = TyreModel([params])
    model.state[0] = [f_x, f_y]
    current = first
    for inputs in [first, *steps]:
        current = inputs or current
        v_x, v_y, omega, load, friction = current
        result = model.step([v_x], [v_y], [omega], [load], dt, friction)
        assert np.all(np.isfinite(model.outputs)) and np.all(np.isfinite(model.state))
        grip = load * friction
        if grip <= 0.0:
            assert result.force_x[0] == 0.0 and result.force_y[0] == 0.0
            continue
        # The parameters of this step (the shipped tyres' peaks are tabulated over the load).
        row = model.params[0]
        half_x, half_y = row[kernel.P_MU_X] * grip, row[kernel.P_MU_Y] * grip
        if grip < 1e-250:  # near-subnormal grip: no ratio of it is exact; bound each axis
            assert abs(result.force_x[0]) <= half_x * (1 + 1e-12) + 1e-300
            assert abs(result.force_y[0]) <= half_y * (1 + 1e-12) + 1e-300
            continue
        assert math.hypot(result.force_x[0] / half_x, result.force_y[0] / half_y) <= 1 + 1e-12
        spring_x = kernel.spring_force(model.state[0, 0], row[kernel.P_C1X], row[kernel.P_C2X])
        spring_y = kernel.spring_force(model.state[0, 1], row[kernel.P_C1Y], row[kernel.P_C2Y])
        assert math.hypot(spring_x / half_x, spring_y / half_y) <= 1 + 1e-9


@pytest.mark.parametrize("form", FORMS)
def test_constant_inputs_settle_to_a_fixed_point(form):
    """No period-2 or period-3 cycles: 240 hard constant-input cases (60 km/h, full slip,
    sliding sideways, light loads, low friction) settle; over the last 0.6 s every force stays
    within 1e-6 of the load of its final value."""
    speeds, slips = (2.0, 60.0 * KMH), (-1.0, -0.8, -0.3, 0.05, 0.3, 0.9)
    angles, loads, frictions = (0.0, 3.0, 20.0, 60.0, 89.0), (300.0, LOAD), (0.3, 1.0)
    cases = [
        (v, s, math.radians(a), z, f)
        for v in speeds
        for s in slips
        for a in angles
        for z in loads
        for f in frictions
    ]
    n = len(cases)
    params, tables = pack_params([tyre(form)] * n)
    inputs = np.zeros((n, kernel.N_INPUTS))
    for i, (speed, slip, angle, load, friction) in enumerate(cases):
        v_x, v_y, omega, _, _ = drive(slip, angle, speed)
        inputs[i] = [v_x, v_y, omega, load, friction]
    state, out = np.zeros((n, kernel.N_STATES)), np.zeros((n, kernel.N_OUTPUTS))
    tail = []
    for step in range(3000):
        kernel.step_wheels(params, tables, inputs, state, 0.002, out)
        if step >= 2700:
            tail.append(out[:, :2].copy())
    tail = np.array(tail)
    spread = np.max(np.abs(tail - tail[-1]), axis=(0, 2)) / inputs[:, kernel.IN_FZ]
    assert np.all(np.isfinite(tail))
    assert np.max(spread) < 1e-6, cases[int(np.argmax(spread))]


# --- Jacobians -------------------------------------------------------------------------------


def jacobian_points(rng, n, mu_x, mu_y):
    """Force pairs (N) spread over the ellipse of peaks ``mu``: any direction, near the axes
    (one component a thousandth or a millionth of the other), small and large utilisation
    (below the clamps, where the Jacobian takes the clamp's slope by design)."""
    for _ in range(n):
        rho = rng.choice([rng.uniform(0.001, 0.999), rng.uniform(1e-7, 1e-4)])
        theta = rng.uniform(0.0, 2 * math.pi)
        fx, fy = rho * mu_x * LOAD * math.cos(theta), rho * mu_y * LOAD * math.sin(theta)
        pick = rng.integers(3)
        if pick == 1:
            fy = fy * rng.choice([1e-3, 1e-6])
        elif pick == 2:
            fx = fx * rng.choice([1e-3, 1e-6])
        yield fx, fy


@pytest.mark.parametrize("form", FORMS)
@pytest.mark.parametrize("curves", ["exponential", "tabulated"])
def test_jacobian_equals_finite_differences(form, curves, measured):
    params = measured if curves == "tabulated" else load_tyre("520-70R38")
    params = params.with_values(**{"tyre_ground.combined_slip": form})
    p, table = (a[0] for a in pack_params([params]))
    rng = np.random.default_rng(3)
    speed = 2.5
    for force_x, force_y in jacobian_points(rng, 300, p[kernel.P_MU_X], p[kernel.P_MU_Y]):
        f = np.array(
            [
                kernel.spring_deflection(force_x, p[kernel.P_C1X], p[kernel.P_C2X]),
                kernel.spring_deflection(force_y, p[kernel.P_C1Y], p[kernel.P_C2Y]),
            ]
        )
        if np.min(np.abs(f)) < 1e-5:  # the spring rate is held below 1 um: not differentiable
            continue
        result = kernel.sliding_velocity_jacobian(f[0], f[1], speed, LOAD, p, table)
        analytic = np.array([[result[2], result[3]], [result[4], result[5]]])
        numeric = np.zeros((2, 2))
        for j in range(2):
            h = np.zeros(2)
            h[j] = 1e-6 * abs(f[j])  # never crosses zero
            plus = kernel.sliding_velocity_jacobian(*(f + h), speed, LOAD, p, table)
            minus = kernel.sliding_velocity_jacobian(*(f - h), speed, LOAD, p, table)
            numeric[:, j] = (np.array(plus[:2]) - np.array(minus[:2])) / (2 * h[j])
        scale = np.max(np.abs(numeric), axis=0)  # per column: each deflection's own rates
        np.testing.assert_allclose(analytic, numeric, rtol=0, atol=1e-5 * scale.max())
        np.testing.assert_allclose(analytic[:, 0], numeric[:, 0], atol=2e-5 * scale[0])
        np.testing.assert_allclose(analytic[:, 1], numeric[:, 1], atol=2e-5 * scale[1])


@pytest.mark.parametrize("form", FORMS)
def test_jacobian_at_zero_force_is_the_limit_along_the_axes(form):
    """At F_s = 0: v_sl = 0 and J = the limit along each axis: V*diag(c_x/C_s, c_y/C_a) with
    the spring rates c (the ellipse's and independent form's pure-slip slopes), and for the
    paper's form V*(1/C_s + 1/C_a)*diag(c_x, c_y) (its gain at 0). Approaching along an axis,
    the axis's diagonal entry tends to it."""
    p, table = (a[0] for a in pack_params([tyre(form)]))
    speed = 2.0
    rate_x = (
        p[kernel.P_C2X]
        * p[kernel.P_C1X]
        * kernel.SPRING_RATE_MIN_DEFLECTION ** (p[kernel.P_C2X] - 1)
    )
    rate_y = (
        p[kernel.P_C2Y]
        * p[kernel.P_C1Y]
        * kernel.SPRING_RATE_MIN_DEFLECTION ** (p[kernel.P_C2Y] - 1)
    )
    zero = kernel.sliding_velocity_jacobian(0.0, 0.0, speed, LOAD, p, table)
    if form == "paper":
        expected = speed * (1 / C_S + 1 / C_A) * np.array([rate_x, rate_y])
    else:
        expected = speed * np.array([rate_x / C_S, rate_y / C_A])
    assert zero[:2] == (0.0, 0.0) and zero[3] == 0.0 and zero[4] == 0.0
    np.testing.assert_allclose([zero[2], zero[5]], expected, rtol=1e-9)
    for tiny in (1e-9, 1e-12):  # below the 1 um of the held spring rate
        along_x = kernel.sliding_velocity_jacobian(tiny, 0.0, speed, LOAD, p, table)
        along_y = kernel.sliding_velocity_jacobian(0.0, tiny, speed, LOAD, p, table)
        assert along_x[2] == pytest.approx(zero[2], rel=1e-4)
        assert along_y[5] == pytest.approx(zero[5], rel=1e-4)
        assert along_x[1] == 0.0 and along_y[0] == 0.0


@pytest.mark.parametrize("form", ["ellipse", "paper"])
def test_compiled_kernel_equals_plain_python(form):
    rng = np.random.default_rng(11)
    n = 12
    params, tables = pack_params([tyre(form), tyre(form, "420-70R28")] * (n // 2))
    inputs = np.column_stack(
        [
            rng.uniform(-20, 20, n),
            rng.uniform(-5, 5, n),
            rng.uniform(-40, 40, n),
            rng.uniform(0, 4e4, n),
            rng.uniform(0.2, 1.2, n),
        ]
    )
    inputs[0, :3] = 0.0
    inputs[1, 3] = 0.0
    state0 = rng.uniform(-0.03, 0.03, (n, kernel.N_STATES))
    compiled_state, compiled_out = state0.copy(), np.zeros((n, kernel.N_OUTPUTS))
    plain_state, plain_out = state0.copy(), np.zeros((n, kernel.N_OUTPUTS))
    for _ in range(20):
        kernel.step_wheels(params, tables, inputs, compiled_state, 0.002, compiled_out)
    interpreted = kernel.step_wheels.py_func
    with kernel.plain_python():
        for _ in range(20):
            interpreted(params, tables, inputs, plain_state, 0.002, plain_out)
    np.testing.assert_allclose(plain_out, compiled_out, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(plain_state, compiled_state, rtol=1e-9, atol=1e-15)
    assert np.any(compiled_out[:, kernel.OUT_FY] != 0.0)


# --- the paper's findings (Fig. 6) with the friction ellipse ---------------------------------


def sweep(params, angle_deg, duration, dt):
    """-60 % to +60 % slip at 2 km/h in ``duration`` s after a 3 s lead-in at -60 %."""
    inputs = rig.slip_sweep(
        params, 2.0 * KMH, math.radians(angle_deg), -0.6, 0.6, duration, dt=dt, lead_in=3.0
    )
    run = rig.run(params, inputs)
    keep = inputs.t >= 3.0
    return run["F_x"][keep], run["F_y"][keep], run["slip"][keep]


def utilisation(force_x, force_y):
    return np.hypot(force_x / (MU_X * LOAD), force_y / (MU_Y * LOAD))


@pytest.mark.parametrize("angle_deg", [2.0, 4.0, 6.0, 8.0])
def test_ellipse_dynamic_sweep_has_lateral_maximum_at_positive_longitudinal_force(angle_deg):
    force_x, force_y, slip = sweep(load_tyre("520-70R38"), angle_deg, 5.0, 0.002)
    peak = int(np.argmax(force_y))
    assert 0 < peak < len(force_y) - 1
    assert force_x[peak] > 0.0 and slip[peak] > 0.0
    assert np.max(utilisation(force_x, force_y)) <= 1.0 + 1e-12


@pytest.mark.parametrize("angle_deg", [2.0, 4.0, 6.0, 8.0])
def test_ellipse_quasi_static_sweep_has_lateral_maximum_at_negative_longitudinal_force(
    angle_deg,
):
    """500 s is quasi-static: a sweep twice as slow changes the forces over slip by less than
    0.5 % of the load (the lag halves: measured 0.23 %), the lateral maximum by less than
    0.05 % and the finding (the margin by which F_y's maximum at negative F_x exceeds that at
    positive F_x) by less than 10 N. The maximum sits on a flat top, so its F_x still moves by
    about 170 N (0.8 % of the load, halving with each halving of the rate: -5.6, -5.9,
    -6.1 kN at 2 deg for 250, 500, 1000 s). Both follow the pointwise steady states."""
    runs = [sweep(load_tyre("520-70R38"), angle_deg, d, 0.01) for d in (500.0, 1000.0)]
    grid = np.linspace(-0.59, 0.59, 237)
    (fx0, fy0, s0), (fx1, fy1, s1) = runs
    for a, b in ((fx0, fx1), (fy0, fy1)):
        assert np.max(np.abs(np.interp(grid, s0, a) - np.interp(grid, s1, b))) < 0.005 * LOAD
    peaks = [int(np.argmax(fy)) for fy in (fy0, fy1)]
    assert abs(fy0[peaks[0]] - fy1[peaks[1]]) < 0.0005 * LOAD
    assert abs(fx0[peaks[0]] - fx1[peaks[1]]) < 0.01 * LOAD
    margins = [np.max(fy[fx < 0.0]) - np.max(fy[fx >= 0.0]) for fx, fy, _ in runs]
    assert min(margins) > 0.0 and abs(margins[0] - margins[1]) < 10.0
    pick = np.linspace(0, len(s0) - 1, 25).astype(int)
    expected = np.array([steady_force("ellipse", s, math.radians(angle_deg)) for s in s0[pick]])
    np.testing.assert_allclose(fx0[pick], expected[:, 0], atol=0.01 * LOAD)
    np.testing.assert_allclose(fy0[pick], expected[:, 1], atol=0.01 * LOAD)
    for force_x, force_y, slip in runs:
        peak = int(np.argmax(force_y))
        assert force_x[peak] < 0.0 and slip[peak] < 0.0
        assert np.max(utilisation(force_x, force_y)) <= 1.0 + 1e-12


@pytest.mark.parametrize("form", ["ellipse", "independent"])
def test_lateral_relaxation_length_is_still_ca_over_cy(form):
    """Linear spring, no damping, 0.1 deg at 2 km/h: first-order rise over C_a/c_y."""
    params = tyre(form).with_values(**{"stiffness.lateral_c2": 1.0, "damping.lateral": 0.0})
    sigma = C_A / params.stiffness.lateral_c1
    speed, angle, dt = 2.0 * KMH, math.radians(0.1), 0.002
    v_x, v_y, omega, _, _ = drive(0.0, angle, speed)
    model = TyreModel([params])
    n = int(9 * sigma / speed / dt)
    force = np.array([model.step([v_x], [v_y], [omega], [LOAD], dt).force_y[0] for _ in range(n)])
    t = dt * np.arange(1, n + 1)
    steady = MU_Y * LOAD * (1 - math.exp(-K_Y * angle))
    rising = force < 0.95 * steady
    tau = -1.0 / np.polyfit(t[rising], np.log(1.0 - force[rising] / steady), 1)[0]
    assert speed * tau == pytest.approx(sigma, rel=0.05)
