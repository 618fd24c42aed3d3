"""The driver: speed control on drive torque, brakes, parking brake and steering programmes.

One :class:`DriverConfig` per tractor, packed into a float row (columns ``D_*``) so that the
numba step loop can evaluate :func:`driver_step` without Python overhead.

- Speed: a PI controller on the drive torque of the driven wheels follows a piecewise-linear
  target speed profile (m/s over s). Torque and power limits (N m at the wheels, W); the
  integrator is frozen while the output saturates (anti-windup).
- Four-wheel drive (switchable) is a rigid driveline, not a torque law: the simulation engages
  a MuJoCo equality on the ``driveline`` tendon that holds the front axle's mean spin at
  (1 + lead) * (r_rear / r_front) times the rear axle's. The driver's torque goes to the rear
  axle; the driveline carries the front's share.
- Brakes: a brake torque (N m, sum over all wheels) ramps in at ``brake_time``, split between
  the axles; the drive torque is cut from then on. The parking brake holds the rear wheels.
  Brake torques are Coulomb friction of the spin joints (MuJoCo ``dof_frictionloss``), which
  holds a wheel exactly at standstill.
- Steering (Ackermann geometry on the front wheels): ``none``, ``step``, ``ramp``, ``sine`` of
  the mean steer angle, or ``lane_change``: pure-pursuit path following of a lateral offset
  ``(1 - cos)/2`` over a given length.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from sims.errors import UserError

STEER_KINDS = {"none": 0, "step": 1, "ramp": 2, "sine": 3, "lane_change": 4}
STEER_LANE_CHANGE = STEER_KINDS["lane_change"]

# Driver row columns.
D_KP = 0  # N m per m/s
D_KI = 1  # N m per m
D_TORQUE_MAX = 2  # N m, total drive torque at the wheels
D_POWER_MAX = 3  # W
D_STEER_KIND = 4
D_STEER_TIME = 5  # s, start of the programme
D_STEER_ANGLE = 6  # rad (step, ramp final, sine amplitude); m for lane_change (offset)
D_STEER_RATE = 7  # rad/s (ramp); Hz (sine); m (lane_change length)
D_STEER_CYCLES = 8  # sine periods; lane change start x (m)
D_PREVIEW = 9  # s, look-ahead time of the path follower
D_BRAKE_TIME = 10  # s (inf: never)
D_BRAKE_TORQUE = 11  # N m, sum over all wheels
D_BRAKE_RAMP = 12  # s
D_BRAKE_FRONT_SHARE = 13  # fraction of the brake torque on the front axle
D_PARKING = 14  # 0 or 1
D_PARKING_TORQUE = 15  # N m per rear wheel
D_WHEELBASE = 16  # m
D_TRACK = 17  # m
D_STEER_MAX = 18  # rad
N_DRIVER = 19

#: Points of the target speed table (time, speed) per tractor.
SPEED_POINTS = 16


@dataclass(frozen=True)
class DriverConfig:
    """What the driver does; SI units (m/s, s, rad, N m, W)."""

    speed_profile: tuple[tuple[float, float], ...] = ((0.0, 0.0),)
    speed_gain: float = 20000.0  # N m per m/s
    speed_integral_gain: float = 8000.0  # N m per m
    torque_max: float = 30000.0  # N m at the wheels (sum)
    power_max: float = 120e3  # W
    four_wheel_drive: bool = False
    front_lead: float = 0.02
    steer: str = "none"
    steer_time: float = 1.0
    steer_angle: float = 0.0
    steer_rate: float = 0.0
    steer_cycles: float = 1.0
    preview_time: float = 0.8
    brake_time: float = math.inf
    brake_torque: float = 0.0
    brake_ramp: float = 0.3
    brake_front_share: float = 0.4
    parking_brake: bool = False
    parking_torque: float = 20000.0
    steer_max: float = math.radians(40.0)

    def __post_init__(self) -> None:
        if self.steer not in STEER_KINDS:
            raise UserError(f"driver.steer = {self.steer!r}: allowed {', '.join(STEER_KINDS)}")
        if not 1 <= len(self.speed_profile) <= SPEED_POINTS:
            raise UserError(f"driver speed profile needs 1 to {SPEED_POINTS} points")
        times = [p[0] for p in self.speed_profile]
        if any(b <= a for a, b in zip(times, times[1:], strict=False)):
            raise UserError("driver speed profile: times must increase")


def pack_driver(
    config: DriverConfig, wheelbase: float, track: float
) -> tuple[np.ndarray, np.ndarray]:
    """The driver row ``[N_DRIVER]`` and its speed table ``[2, SPEED_POINTS]``."""
    row = np.zeros(N_DRIVER)
    row[D_KP] = config.speed_gain
    row[D_KI] = config.speed_integral_gain
    row[D_TORQUE_MAX] = config.torque_max
    row[D_POWER_MAX] = config.power_max
    row[D_STEER_KIND] = STEER_KINDS[config.steer]
    row[D_STEER_TIME] = config.steer_time
    row[D_STEER_ANGLE] = config.steer_angle
    row[D_STEER_RATE] = config.steer_rate
    row[D_STEER_CYCLES] = config.steer_cycles
    row[D_PREVIEW] = config.preview_time
    row[D_BRAKE_TIME] = config.brake_time
    row[D_BRAKE_TORQUE] = config.brake_torque
    row[D_BRAKE_RAMP] = max(config.brake_ramp, 1e-6)
    row[D_BRAKE_FRONT_SHARE] = config.brake_front_share
    row[D_PARKING] = float(config.parking_brake)
    row[D_PARKING_TORQUE] = config.parking_torque
    row[D_WHEELBASE] = wheelbase
    row[D_TRACK] = track
    row[D_STEER_MAX] = config.steer_max
    table = np.zeros((2, SPEED_POINTS))
    points = list(config.speed_profile)
    points += [(points[-1][0] + 1.0 + i, points[-1][1]) for i in range(SPEED_POINTS - len(points))]
    table[0] = [p[0] for p in points]
    table[1] = [p[1] for p in points]
    return row, table


@njit(cache=True, inline="always")
def target_speed(t: float, table: np.ndarray) -> float:
    """Target speed (m/s) at time ``t`` (s): linear between the table's points, held outside."""
    times = table[0]
    speeds = table[1]
    n = times.shape[0]
    if t <= times[0]:
        return speeds[0]
    for i in range(1, n):
        if t < times[i]:
            w = (t - times[i - 1]) / (times[i] - times[i - 1])
            return speeds[i - 1] + w * (speeds[i] - speeds[i - 1])
    return speeds[n - 1]


@njit(cache=True, inline="always")
def lane_offset(x: float, start: float, length: float, offset: float) -> float:
    """Lateral offset (m) of the lane-change path at ``x`` (m): (1 - cos)/2 over ``length``."""
    if x <= start:
        return 0.0
    if x >= start + length:
        return offset
    return offset * 0.5 * (1.0 - math.cos(math.pi * (x - start) / length))


@njit(cache=True, inline="always")
def mean_steer_angle(
    t: float, row: np.ndarray, x: float, y: float, yaw: float, speed: float
) -> float:
    """Mean front-wheel steer angle (rad) of the programme at time ``t`` and pose (m, rad)."""
    kind = int(row[D_STEER_KIND])
    t0 = row[D_STEER_TIME]
    if kind == 0 or (kind != 4 and t < t0):
        return 0.0
    if kind == 1:
        return row[D_STEER_ANGLE]
    if kind == 2:
        angle = row[D_STEER_ANGLE]
        return math.copysign(min(row[D_STEER_RATE] * (t - t0), abs(angle)), angle)
    if kind == 3:
        phase = 2.0 * math.pi * row[D_STEER_RATE] * (t - t0)
        if phase > 2.0 * math.pi * row[D_STEER_CYCLES]:
            return 0.0
        return row[D_STEER_ANGLE] * math.sin(phase)
    # Lane change: pure pursuit from the rear axle to a point on the path ahead.
    look_ahead = max(3.0, row[D_PREVIEW] * abs(speed))
    target_x = x + look_ahead * math.cos(yaw)
    target_y = lane_offset(target_x, row[D_STEER_CYCLES], row[D_STEER_RATE], row[D_STEER_ANGLE])
    bearing = math.atan2(target_y - y, target_x - x) - yaw
    distance = math.hypot(target_x - x, target_y - y)
    return math.atan(2.0 * row[D_WHEELBASE] * math.sin(bearing) / distance)


@njit(cache=True, inline="always")
def ackermann(angle: float, wheelbase: float, track: float) -> tuple[float, float]:
    """Left and right steer angles (rad) for a mean (bicycle) steer angle (rad)."""
    if abs(angle) < 1e-9:
        return angle, angle
    radius = wheelbase / math.tan(angle)
    return math.atan(wheelbase / (radius - 0.5 * track)), math.atan(
        wheelbase / (radius + 0.5 * track)
    )


@njit(cache=True, inline="always")
def driver_step(
    t: float,
    dt: float,
    row: np.ndarray,
    table: np.ndarray,
    state: np.ndarray,
    x: float,
    y: float,
    yaw: float,
    speed: float,
    omega_rear: float,
    out: np.ndarray,
) -> None:
    """One driver update. ``state[0]`` is the speed-error integral (m); ``out`` receives
    ``[steer_left, steer_right, torque_fl, torque_fr, torque_rl, torque_rr,
    brake_fl, brake_fr, brake_rl, brake_rr]`` (rad, N m)."""
    limit = row[D_STEER_MAX]
    angle = max(-limit, min(limit, mean_steer_angle(t, row, x, y, yaw, speed)))
    out[0], out[1] = ackermann(angle, row[D_WHEELBASE], row[D_TRACK])

    braking = t >= row[D_BRAKE_TIME]
    torque = 0.0
    if not braking and row[D_PARKING] < 0.5:
        error = target_speed(t, table) - speed
        raw = row[D_KP] * error + row[D_KI] * state[0]
        power_limit = row[D_POWER_MAX] / max(abs(omega_rear), 1.0)
        limit_t = min(row[D_TORQUE_MAX], power_limit)
        torque = max(-limit_t, min(limit_t, raw))
        if torque == raw or raw * error < 0.0:
            state[0] += error * dt
    out[2] = 0.0
    out[3] = 0.0
    out[4] = 0.5 * torque
    out[5] = 0.5 * torque

    brake = 0.0
    if braking:
        brake = row[D_BRAKE_TORQUE] * min(1.0, (t - row[D_BRAKE_TIME]) / row[D_BRAKE_RAMP])
    front = 0.5 * brake * row[D_BRAKE_FRONT_SHARE]
    rear = 0.5 * brake * (1.0 - row[D_BRAKE_FRONT_SHARE])
    if row[D_PARKING] > 0.5:
        rear = max(rear, row[D_PARKING_TORQUE])
    out[6] = front
    out[7] = front
    out[8] = rear
    out[9] = rear
