"""Key numbers of single-wheel-tester runs: steering ramps and slip sweeps (N, s)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hohenheim import ExponentialCurve, TyreParams, rig
from hohenheim.kernel import SLIP_ANGLE_MAX


def steady_lateral_force(tyre: TyreParams, slip_angle: float, wheel_load: float) -> float:
    """Steady-state lateral force (N) of the characteristic curve at ``slip_angle`` (rad)."""
    tg = tyre.tyre_ground
    curve = tg.lateral_curve or ExponentialCurve(tg.lateral_peak, tg.lateral_shape, SLIP_ANGLE_MAX)
    return float(wheel_load * np.asarray(curve.ratio(slip_angle)))


@dataclass(frozen=True)
class SteerSummary:
    """Key numbers of a steering ramp: forces in N, times in s."""

    peak_lateral: float
    final_lateral: float
    steady_lateral: float  # the characteristic curve at the final slip angle
    rise_time_63: float  # time to 63 % of the final force (from t = 0)

    def lines(self) -> list[str]:
        """Human-readable summary lines."""
        error = 100 * (self.final_lateral / self.steady_lateral - 1) if self.steady_lateral else 0
        return [
            f"peak F_y {self.peak_lateral:9.1f} N",
            f"final F_y {self.final_lateral:8.1f} N "
            f"(characteristic curve {self.steady_lateral:.1f} N, {error:+.2f} %)",
            f"63 % of final F_y reached at t = {self.rise_time_63:.2f} s",
        ]


def summarise_steer(
    result: rig.RigResult, tyre: TyreParams, final_angle: float, wheel_load: float
) -> SteerSummary:
    """Peak, final and steady lateral force of a steering ramp to ``final_angle`` (rad)."""
    fy = result["F_y"]
    final = float(fy[-1])
    reached = np.nonzero(np.abs(fy) >= 0.632 * abs(final))[0]
    rise = float(result["t"][reached[0]]) if len(reached) else float("nan")
    return SteerSummary(
        peak_lateral=float(fy[np.argmax(np.abs(fy))]),
        final_lateral=final,
        steady_lateral=steady_lateral_force(tyre, final_angle, wheel_load),
        rise_time_63=rise,
    )


@dataclass(frozen=True)
class SweepSummary:
    """Key numbers of a slip sweep: forces in N, slip dimensionless."""

    peak_lateral: float
    longitudinal_at_peak: float
    slip_at_peak: float
    min_longitudinal: float
    max_longitudinal: float

    def lines(self) -> list[str]:
        """Human-readable summary lines."""
        return [
            f"max F_y {self.peak_lateral:.1f} N at F_x = {self.longitudinal_at_peak:.1f} N "
            f"(slip {100 * self.slip_at_peak:+.1f} %)",
            f"F_x from {self.min_longitudinal:.1f} N to {self.max_longitudinal:.1f} N",
        ]


def summarise_sweep(result: rig.RigResult) -> SweepSummary:
    """Where the lateral force peaks in a slip sweep."""
    fy = result["F_y"]
    k = int(np.argmax(np.abs(fy)))
    return SweepSummary(
        peak_lateral=float(fy[k]),
        longitudinal_at_peak=float(result["F_x"][k]),
        slip_at_peak=float(result["slip"][k]),
        min_longitudinal=float(result["F_x"].min()),
        max_longitudinal=float(result["F_x"].max()),
    )
