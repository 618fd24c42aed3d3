"""The fast tyre kernel: one physics step of the Hohenheim tyre model for N wheels.

Everything is plain float64 arrays so numba compiles it (``@njit(cache=True)``); the same
functions run uncompiled through :func:`plain_python` for the benchmark. Array layouts are
given by the column constants below; :mod:`hohenheim.model` packs them from
:class:`~hohenheim.params.TyreParams`.
Parameters tabulated over wheel load and inflation pressure are written into the parameter
rows before each step by :mod:`hohenheim.conditions`; the equations here see plain numbers.

Per wheel and step (design brief, section 3; ISO 8855 axes in the ground plane):

- reference speed ``V = max(|r_dyn*omega|, |v_x|)`` (the agricultural slip definition);
- kinematic deflection drive ``u = (r_dyn*omega - v_x, -v_y)``;
- spring forces ``F_s = c1*sgn(f)*|f|^c2`` (eq. 8 without damping);
- steady-state slip ``s_st(F_sx)`` and slip angle ``a_st(F_sy)`` from the inverse curves;
- sliding velocity parallel to the spring force with magnitude
  ``V*sqrt(s_st^2 + tan(a_st)^2)``: it reduces exactly to eqs. 1 and 3 for pure slip;
- deflection rate ``df/dt = u - v_sl(f)`` (eqs. 1, 3 and the combined form).

Integration is linearly implicit (a Rosenbrock-Euler step): the analytic Jacobian of ``v_sl``
with respect to ``f``, then ``(I + dt*J) df = dt*(u - v_sl(f))``. It is stable
for the stiff cases (light load, high speed, the infinite slope of ``|f|^c2`` at zero for
``c2 < 1``) and keeps the steady state exact. Where an inverse curve is clamped (at and next
to the friction limit) its slope is taken at the clamp, not as 0: a zero Jacobian there makes
the step from the limit explicit, and at high slip, slip angle or speed it overshoots the
narrow band below the peak into a period-2 oscillation of the force. The ground cannot
transmit more than friction: the spring forces stay within the grip bounds
``|F_x| <= mu_x*F_z``, ``|F_y| <= mu_y*F_z``. A step that would leave them ends on the bound
with the force along the sliding velocity: along the kinematic drive ``u`` when the demand
exceeds the grip, along the old force when the grip shrinks under it. The total force (spring
plus damper) is scaled into the same bounds, so at lift-off (``F_z = 0``) forces vanish and the
deflections relax to zero. Nothing divides by ``F_z``.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
from numba import njit

from hohenheim import curves
from hohenheim.cache import drop_stale_cache

drop_stale_cache(__file__, [curves.__file__])

# Parameter columns (one row per wheel), SI units.
P_UNLOADED_RADIUS = 0  # m
P_ROLLING_RADIUS = 1  # m
P_RUNOUT_AMPLITUDE = 2  # m
P_RUNOUT_PHASE = 3  # rad
P_MU_X = 4  # peak F_x/F_z
P_K_X = 5  # shape of the longitudinal curve
P_MU_Y = 6  # peak F_y/F_z
P_K_Y = 7  # 1/rad
P_ROLLING_RESISTANCE = 8  # f_r
P_C1X = 9  # N/m^c2x
P_C2X = 10
P_C1Y = 11  # N/m^c2y
P_C2Y = 12
P_CZ = 13  # N/m
P_DX = 14  # N s/m
P_DY = 15  # N s/m
P_DZ = 16  # N s/m
P_CURVE_X_TABULATED = 17  # 0 exponential, 1 tabulated
P_CURVE_Y_TABULATED = 18
N_PARAMS = 19

# Curve table rows (tables[wheel, row, point]).
T_SLIP, T_RATIO_X, T_SLIP_ANGLE, T_RATIO_Y = 0, 1, 2, 3
N_TABLE_ROWS = 4

# Input columns.
IN_VX = 0  # m/s, hub velocity along the wheel heading in the ground plane
IN_VY = 1  # m/s, hub velocity lateral (ISO 8855: to the left)
IN_OMEGA = 2  # rad/s, absolute spin rate about the axle, positive rolling forward
IN_FZ = 3  # N, wheel load
IN_FRICTION = 4  # friction scale of the terrain (multiplies both peaks)
N_INPUTS = 5

# State columns.
S_FX = 0  # m, longitudinal deflection
S_FY = 1  # m, lateral deflection
N_STATES = 2

# Output columns.
OUT_FX = 0  # N
OUT_FY = 1  # N
OUT_M_ROLL = 2  # N m, rolling-resistance moment about the axle
OUT_SLIP = 3  # (r*omega - v_x)/V
OUT_SLIP_ANGLE = 4  # rad, atan(-v_y/|v_x|)
OUT_DFX = 5  # m/s, deflection rates
OUT_DFY = 6
OUT_VSLX = 7  # m/s, sliding velocity of the tread
OUT_VSLY = 8
N_OUTPUTS = 9

#: Largest steady-state slip and slip angle the inverse curves return.
SLIP_MAX = 1.0
SLIP_ANGLE_MAX = math.radians(80.0)
#: Spin speed (r*omega, m/s) below which the rolling-resistance moment fades (tanh).
ROLLING_RESISTANCE_FADE_SPEED = 0.05
#: Loads below this (N) count as lift-off.
LOAD_EPS = 1e-6
#: Deflection (m) below which the spring rate of ``|f|^c2`` (infinite at 0 for c2 < 1) is held.
SPRING_RATE_MIN_DEFLECTION = 1e-6


@njit(cache=True, inline="always")
def spring_force(deflection: float, c1: float, c2: float) -> float:
    """Nonlinear spring of eq. 8: ``c1*sgn(f)*|f|^c2`` (N for f in m)."""
    return math.copysign(c1 * abs(deflection) ** c2, deflection)


@njit(cache=True, inline="always")
def spring_deflection(force: float, c1: float, c2: float) -> float:
    """Inverse of :func:`spring_force`: deflection (m) that carries ``force`` (N)."""
    return math.copysign((abs(force) / c1) ** (1.0 / c2), force)


@njit(cache=True, inline="always")
def steady_slip_slope(
    force: float, load: float, p: np.ndarray, table: np.ndarray
) -> tuple[float, float]:
    """Magnitude of the steady-state slip belonging to a longitudinal force (N) at ``load`` (N),
    and its derivative with respect to ``|force|`` (1/N)."""
    if load <= LOAD_EPS:
        return SLIP_MAX, 0.0
    ratio = abs(force) / load
    if p[P_CURVE_X_TABULATED] > 0.5:
        x, slope = curves.table_inverse_slope(ratio, table[T_SLIP], table[T_RATIO_X], SLIP_MAX)
    else:
        x, slope = curves.exponential_inverse_slope(ratio, p[P_MU_X], p[P_K_X], SLIP_MAX)
    return x, slope / load


@njit(cache=True, inline="always")
def steady_slip_angle_slope(
    force: float, load: float, p: np.ndarray, table: np.ndarray
) -> tuple[float, float]:
    """Magnitude (rad) of the steady-state slip angle belonging to a lateral force (N), and its
    derivative with respect to ``|force|`` (rad/N)."""
    if load <= LOAD_EPS:
        return SLIP_ANGLE_MAX, 0.0
    ratio = abs(force) / load
    if p[P_CURVE_Y_TABULATED] > 0.5:
        x, slope = curves.table_inverse_slope(
            ratio, table[T_SLIP_ANGLE], table[T_RATIO_Y], SLIP_ANGLE_MAX
        )
    else:
        x, slope = curves.exponential_inverse_slope(ratio, p[P_MU_Y], p[P_K_Y], SLIP_ANGLE_MAX)
    return x, slope / load


@njit(cache=True, inline="always")
def steady_slip(force: float, load: float, p: np.ndarray, table: np.ndarray) -> float:
    """Magnitude of the steady-state slip belonging to a longitudinal force (N) at ``load``."""
    return steady_slip_slope(force, load, p, table)[0]


@njit(cache=True, inline="always")
def steady_slip_angle(force: float, load: float, p: np.ndarray, table: np.ndarray) -> float:
    """Magnitude (rad) of the steady-state slip angle belonging to a lateral force (N)."""
    return steady_slip_angle_slope(force, load, p, table)[0]


@njit(cache=True, inline="always")
def _spring_rate(deflection: float, force: float, c1: float, c2: float) -> float:
    """dF/df of :func:`spring_force` (N/m) at ``deflection`` carrying ``force``; held at its
    value for 1 um below that, where ``|f|^c2`` (c2 < 1) has an infinite slope."""
    if abs(deflection) >= SPRING_RATE_MIN_DEFLECTION:
        return c2 * force / deflection
    return c2 * c1 * SPRING_RATE_MIN_DEFLECTION ** (c2 - 1.0)


@njit(cache=True, inline="always")
def sliding_velocity_jacobian(
    f_x: float, f_y: float, speed: float, load: float, p: np.ndarray, table: np.ndarray
) -> tuple[float, float, float, float, float, float]:
    """Sliding velocity ``v_sl`` (m/s) of the tread for deflections ``f`` (m) at reference speed
    ``speed`` and its Jacobian ``d v_sl / d f`` (1/s): ``(v_x, v_y, j_xx, j_xy, j_yx, j_yy)``.

    ``v_sl`` is parallel to the spring force ``F_s`` with magnitude ``V*S``,
    ``S = sqrt(s_st^2 + tan(a_st)^2)``; so ``v_sl = V*(S/|F_s|)*F_s``.
    """
    force_x = spring_force(f_x, p[P_C1X], p[P_C2X])
    force_y = spring_force(f_y, p[P_C1Y], p[P_C2Y])
    rate_x = _spring_rate(f_x, force_x, p[P_C1X], p[P_C2X])
    rate_y = _spring_rate(f_y, force_y, p[P_C1Y], p[P_C2Y])
    slip, slip_slope = steady_slip_slope(force_x, load, p, table)
    angle, angle_slope = steady_slip_angle_slope(force_y, load, p, table)
    tan_angle = math.tan(angle)
    tan_slope = (1.0 + tan_angle * tan_angle) * angle_slope
    force = math.hypot(force_x, force_y)
    if speed <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    if force <= 1e-9:
        # Limit of F_s -> 0: v_sl = V*(s'(0)*F_sx, t'(0)*F_sy).
        return 0.0, 0.0, speed * slip_slope * rate_x, 0.0, 0.0, speed * tan_slope * rate_y
    magnitude = math.sqrt(slip * slip + tan_angle * tan_angle)
    gain = magnitude / force
    # dS/dF_s (signed), then dG/dF_s with G = S/|F_s|.
    if magnitude > 0.0:
        ds_x = slip * slip_slope * math.copysign(1.0, force_x) / magnitude
        ds_y = tan_angle * tan_slope * math.copysign(1.0, force_y) / magnitude
    else:
        ds_x = 0.0
        ds_y = 0.0
    inv_force = 1.0 / force
    dg_x = (ds_x - gain * force_x * inv_force) * inv_force
    dg_y = (ds_y - gain * force_y * inv_force) * inv_force
    j_xx = speed * rate_x * (dg_x * force_x + gain)
    j_xy = speed * rate_y * dg_y * force_x
    j_yx = speed * rate_x * dg_x * force_y
    j_yy = speed * rate_y * (dg_y * force_y + gain)
    return speed * gain * force_x, speed * gain * force_y, j_xx, j_xy, j_yx, j_yy


@njit(cache=True, inline="always")
def sliding_velocity(
    f_x: float, f_y: float, speed: float, load: float, p: np.ndarray, table: np.ndarray
) -> tuple[float, float]:
    """Sliding velocity (m/s) of the tread for deflections (m) at reference speed ``speed``.

    Parallel to the spring force, magnitude ``V*sqrt(s_st^2 + tan(a_st)^2)``.
    """
    result = sliding_velocity_jacobian(f_x, f_y, speed, load, p, table)
    return result[0], result[1]


@njit(cache=True, inline="always")
def grip_scale(force_x: float, force_y: float, limit_x: float, limit_y: float) -> float:
    """Factor (<= 1) that brings a force (N) into the grip bounds ``|F_x| <= limit_x``,
    ``|F_y| <= limit_y`` (N) keeping its direction; 0 when there is no grip."""
    if limit_x <= 0.0 or limit_y <= 0.0:
        return 0.0
    q = max(abs(force_x) / limit_x, abs(force_y) / limit_y)
    return 1.0 if q <= 1.0 else 1.0 / q


@njit(cache=True, inline="always")
def _on_grip_bound(
    d_x: float, d_y: float, limit_x: float, limit_y: float, p: np.ndarray
) -> tuple[float, float, float, float]:
    """Deflections (m) whose spring forces (N) lie on the grip bound in direction d."""
    reach = 1.0 / max(abs(d_x) / limit_x, abs(d_y) / limit_y)
    force_x = d_x * reach
    force_y = d_y * reach
    return (
        spring_deflection(force_x, p[P_C1X], p[P_C2X]),
        spring_deflection(force_y, p[P_C1Y], p[P_C2Y]),
        force_x,
        force_y,
    )


@njit(cache=True, inline="always")
def _limited_deflections(
    f_x: float,
    f_y: float,
    new_x: float,
    new_y: float,
    drive_x: float,
    drive_y: float,
    limit_x: float,
    limit_y: float,
    p: np.ndarray,
) -> tuple[float, float, float, float]:
    """The new deflections (m) limited so their spring forces (N) lie within the grip bounds
    (``|F_x| <= mu_x F_z``, ``|F_y| <= mu_y F_z``: the largest forces the curves give), and
    those forces.

    Where the step would leave the bounds, the tread slides and its force, on the bound, points
    along the sliding velocity: along the kinematic drive ``u`` when the demand exceeds the
    grip (the old force was within the bounds), along the old spring force when the grip
    shrank under it (a falling wheel load; the deflection relaxes).
    """
    force_x = spring_force(new_x, p[P_C1X], p[P_C2X])
    force_y = spring_force(new_y, p[P_C1Y], p[P_C2Y])
    scale = grip_scale(force_x, force_y, limit_x, limit_y)
    if scale >= 1.0:
        return new_x, new_y, force_x, force_y
    if scale <= 0.0:
        return 0.0, 0.0, 0.0, 0.0
    old_x = spring_force(f_x, p[P_C1X], p[P_C2X])
    old_y = spring_force(f_y, p[P_C1Y], p[P_C2Y])
    if grip_scale(old_x, old_y, limit_x, limit_y) >= 1.0 and (drive_x != 0.0 or drive_y != 0.0):
        return _on_grip_bound(drive_x, drive_y, limit_x, limit_y, p)
    if old_x != 0.0 or old_y != 0.0:
        return _on_grip_bound(old_x, old_y, limit_x, limit_y, p)
    return _on_grip_bound(force_x, force_y, limit_x, limit_y, p)


@njit(cache=True, inline="always")
def _implicit_correction(
    rhs_x: float, rhs_y: float, dt: float, j_xx: float, j_xy: float, j_yx: float, j_yy: float
) -> tuple[float, float]:
    """Solve ``(I + dt*J) c = rhs`` (m), falling back to the diagonal when ill-conditioned."""
    m_xx = 1.0 + dt * j_xx
    m_xy = dt * j_xy
    m_yx = dt * j_yx
    m_yy = 1.0 + dt * j_yy
    det = m_xx * m_yy - m_xy * m_yx
    if det > 0.25 * m_xx * m_yy and m_xx > 0.0 and m_yy > 0.0:
        return (m_yy * rhs_x - m_xy * rhs_y) / det, (m_xx * rhs_y - m_yx * rhs_x) / det
    return rhs_x / max(m_xx, 1.0), rhs_y / max(m_yy, 1.0)


@njit(cache=True, inline="always")
def wheel_step(
    p: np.ndarray,
    table: np.ndarray,
    v_x: float,
    v_y: float,
    omega: float,
    wheel_load: float,
    friction_scale: float,
    state: np.ndarray,
    dt: float,
    out: np.ndarray,
) -> None:
    """Advance one wheel's deflections ``state`` by ``dt`` (s) and write its outputs ``out``."""
    surface_speed = p[P_ROLLING_RADIUS] * omega
    speed = max(abs(surface_speed), abs(v_x))
    drive_x = surface_speed - v_x
    drive_y = -v_y
    load = max(wheel_load, 0.0)
    grip_load = load * max(friction_scale, 0.0)
    limit_x = p[P_MU_X] * grip_load
    limit_y = p[P_MU_Y] * grip_load

    f_x = state[S_FX]
    f_y = state[S_FY]
    vsl_x, vsl_y, j_xx, j_xy, j_yx, j_yy = sliding_velocity_jacobian(
        f_x, f_y, speed, grip_load, p, table
    )
    rate_x = drive_x - vsl_x
    rate_y = drive_y - vsl_y
    # Linearly implicit Euler: (I + dt*J) delta = dt*rate, J = d v_sl / d f.
    delta_x, delta_y = _implicit_correction(dt * rate_x, dt * rate_y, dt, j_xx, j_xy, j_yx, j_yy)
    vsl_x += j_xx * delta_x + j_xy * delta_y
    vsl_y += j_yx * delta_x + j_yy * delta_y
    new_x, new_y, spring_x, spring_y = _limited_deflections(
        f_x, f_y, f_x + delta_x, f_y + delta_y, drive_x, drive_y, limit_x, limit_y, p
    )
    rate_x = (new_x - f_x) / dt
    rate_y = (new_y - f_y) / dt
    state[S_FX] = new_x
    state[S_FY] = new_y

    force_x = spring_x + p[P_DX] * rate_x
    force_y = spring_y + p[P_DY] * rate_y
    scale = grip_scale(force_x, force_y, limit_x, limit_y)
    out[OUT_FX] = scale * force_x
    out[OUT_FY] = scale * force_y
    out[OUT_M_ROLL] = (
        -p[P_ROLLING_RESISTANCE]
        * p[P_ROLLING_RADIUS]
        * load
        * math.tanh(surface_speed / ROLLING_RESISTANCE_FADE_SPEED)
    )
    out[OUT_SLIP] = drive_x / speed if speed > 0.0 else 0.0
    out[OUT_SLIP_ANGLE] = math.atan2(-v_y, abs(v_x))
    out[OUT_DFX] = rate_x
    out[OUT_DFY] = rate_y
    out[OUT_VSLX] = vsl_x
    out[OUT_VSLY] = vsl_y


@njit(cache=True, inline="always")
def step_wheels(
    params: np.ndarray,
    tables: np.ndarray,
    inputs: np.ndarray,
    state: np.ndarray,
    dt: float,
    out: np.ndarray,
) -> None:
    """Advance N wheels by ``dt`` (s): ``params[N, N_PARAMS]``, ``tables[N, 4, M]``,
    ``inputs[N, N_INPUTS]``, ``state[N, N_STATES]`` (updated in place), ``out[N, N_OUTPUTS]``.
    """
    for i in range(params.shape[0]):
        wheel_step(
            params[i],
            tables[i],
            inputs[i, IN_VX],
            inputs[i, IN_VY],
            inputs[i, IN_OMEGA],
            inputs[i, IN_FZ],
            inputs[i, IN_FRICTION],
            state[i],
            dt,
            out[i],
        )


@njit(cache=True, inline="always")
def radial_deflection(
    p: np.ndarray,
    hub_height: float,
    hub_height_rate: float,
    rotation_angle: float,
    rotation_rate: float,
) -> tuple[float, float]:
    """Radial deflection (m, 0 when the tyre is off the ground) and its rate (m/s) of one tyre
    with runout.

    ``hub_height`` (m) is the hub's height above the terrain along its normal, its rate in m/s;
    ``rotation_angle`` (rad) and ``rotation_rate`` (rad/s) are the wheel's rotation relative to
    its hub, which carries the runout ``e(phi) = e_ro*cos(phi - phi_ro)`` around with it.
    """
    runout = p[P_RUNOUT_AMPLITUDE]
    radius = p[P_UNLOADED_RADIUS]
    runout_rate = 0.0
    if runout != 0.0:
        phase = rotation_angle - p[P_RUNOUT_PHASE]
        radius += runout * math.cos(phase)
        runout_rate = -runout * math.sin(phase) * rotation_rate
    deflection = radius - hub_height
    if deflection <= 0.0:
        return 0.0, 0.0
    return deflection, runout_rate - hub_height_rate


@njit(cache=True, inline="always")
def vertical_force(
    p: np.ndarray,
    hub_height: float,
    hub_height_rate: float,
    rotation_angle: float,
    rotation_rate: float,
) -> tuple[float, float]:
    """Wheel load (N) and radial deflection (m) of one tyre with runout (arguments as for
    :func:`radial_deflection`): ``max(0, c_z*dz + d_z*d(dz)/dt)``."""
    deflection, deflection_rate = radial_deflection(
        p, hub_height, hub_height_rate, rotation_angle, rotation_rate
    )
    if deflection <= 0.0:
        return 0.0, 0.0
    load = p[P_CZ] * deflection + p[P_DZ] * deflection_rate
    return max(load, 0.0), deflection


_COMPILED = (
    "spring_force",
    "spring_deflection",
    "steady_slip",
    "steady_slip_angle",
    "steady_slip_slope",
    "steady_slip_angle_slope",
    "_spring_rate",
    "sliding_velocity_jacobian",
    "sliding_velocity",
    "_implicit_correction",
    "grip_scale",
    "_on_grip_bound",
    "_limited_deflections",
    "wheel_step",
    "step_wheels",
    "radial_deflection",
    "vertical_force",
)


@contextmanager
def plain_python() -> Iterator[None]:
    """Within this block, the kernel's functions (and the curves') run as plain Python.

    The compiled dispatchers are untouched (numba froze their globals at compile time); only
    the ``.py_func`` bodies are rebound, so ``step_wheels.py_func`` calls plain Python all the
    way down. Used by the benchmark to compare the same equations compiled and interpreted.
    """
    here = globals()
    saved_kernel = {name: here[name] for name in _COMPILED}
    curve_names = (
        "exponential_inverse",
        "exponential_inverse_slope",
        "table_inverse",
        "table_inverse_slope",
        "_bracket",
        "exponential_ratio",
        "table_ratio",
    )
    saved_curves = {name: getattr(curves, name) for name in curve_names}
    try:
        for name, fn in saved_kernel.items():
            here[name] = fn.py_func
        for name, fn in saved_curves.items():
            setattr(curves, name, fn.py_func)
        yield
    finally:
        here.update(saved_kernel)
        for name, fn in saved_curves.items():
            setattr(curves, name, fn)
