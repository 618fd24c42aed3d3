"""Residuals of a fit: every file simulated with the rig's compiled kernel, for many parameter
sets at once.

A residual is ``weight * (model - measured) / scale`` per sample and measured channel. The
scale makes files and channels comparable: with ``normalise="noise"`` (the default) it is the
channel's noise level estimated from the measurement (:mod:`hohenheim.fit.noise`), so that every
residual has about unit variance and the statistics of :mod:`hohenheim.fit.statistics` hold;
with ``"range"`` it is the channel's measured range. Either is floored at
:data:`SCALE_FLOOR` times the file's largest measured range (noise-free data). A channel that
is not excited (its range below 1 % of the file's largest, e.g. F_x of a steer ramp at zero
slip) carries no information about the parameters and is left out.

The finite-difference Jacobian runs all perturbed parameter sets of one Jacobian as wheels of
one kernel pass (the kernel steps N wheels at once), so a Jacobian costs one compiled loop per
file, not one per parameter.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hohenheim import rig
from hohenheim.fit.measurement import Measurement
from hohenheim.fit.noise import noise_level
from hohenheim.fit.parameters import ParameterSpace, excited_channels
from hohenheim.params import ParameterError, TyreParams

NORMALISATIONS = ("noise", "range")
#: Residual scales are at least this fraction of the file's largest measured range.
SCALE_FLOOR = 1e-3
#: Finite-difference steps in scaled parameters: forward (iterations), central (statistics).
FORWARD_STEP = 1e-7
CENTRAL_STEP = 1e-5


@dataclass(frozen=True)
class Channel:
    """One measured force of one file as it enters the residual vector."""

    file: int  # index into the problem's measurements
    name: str  # F_x, F_y or F_z
    measured: np.ndarray  # N
    range: float  # N, max - min of the measured samples
    noise: float  # N, estimated noise standard deviation
    scale: float  # N, the residual's divisor
    weight: float


def simulate(tyres: Sequence[TyreParams], measurement: Measurement) -> dict[str, np.ndarray]:
    """The model's forces ``[len(tyres), T]`` (N) per measured channel of one file, at the
    file's inflation pressure (None: each tyre's nominal)."""
    if measurement.kind == "horizontal":
        assert measurement.inputs is not None
        forces = rig.replay_forces(tyres, measurement.inputs, measurement.pressure)
        model = {"F_x": forces[:, :, 0], "F_y": forces[:, :, 1]}
        return {c: model[c] for c in measurement.channels}
    phi = measurement.phi if measurement.phi is not None else np.zeros(measurement.samples)
    loads = rig.vertical_loads(
        tyres,
        measurement.t,
        phi,
        measurement.hub_height,
        measurement.deflection,
        measurement.pressure,
    )
    return {"F_z": loads}


def check_varies(measurements: Sequence[Measurement]) -> None:
    """A file whose measured forces are all constant is a :class:`ParameterError`."""
    for m in measurements:
        if not excited_channels(m):
            raise ParameterError(
                f"{m.path}: the measured force(s) {', '.join(m.channels)} do not vary; "
                "nothing to fit"
            )


class Problem:
    """The weighted residuals of all files as a function of the scaled parameter vector."""

    def __init__(
        self,
        measurements: Sequence[Measurement],
        space: ParameterSpace,
        weights: Sequence[float] | None = None,
        normalise: str = "noise",
    ) -> None:
        if normalise not in NORMALISATIONS:
            raise ParameterError(
                f"normalise = {normalise!r}: must be one of {', '.join(NORMALISATIONS)}"
            )
        weights = [1.0] * len(measurements) if weights is None else list(weights)
        if len(weights) != len(measurements):
            raise ParameterError(
                f"--weights: {len(weights)} weight(s) for {len(measurements)} file(s); give "
                "one per file"
            )
        check_varies(measurements)
        for m, w in zip(measurements, weights, strict=True):
            if not (w > 0.0 and np.isfinite(w)):
                raise ParameterError(f"--weights: {m.name}: weight {w:g} must be > 0")
        self.measurements = list(measurements)
        self.space = space
        self.weights = weights
        self.normalise = normalise
        self.channels: list[Channel] = []
        self.ignored: list[tuple[str, str]] = []  # (file, channel) not excited
        for i, m in enumerate(self.measurements):
            largest = max(float(np.ptp(v)) for v in m.channels.values())
            excited = excited_channels(m)
            for name, measured in m.channels.items():
                if name not in excited:
                    self.ignored.append((m.name, name))
                    continue
                span = float(np.ptp(measured))
                noise = noise_level(measured)
                basis = noise if normalise == "noise" else span
                scale = max(basis, SCALE_FLOOR * largest, 1e-6)
                self.channels.append(Channel(i, name, measured, span, noise, scale, weights[i]))
        self.size = sum(len(c.measured) for c in self.channels)
        if self.size <= space.size:
            raise ParameterError(
                f"{self.size} measured samples cannot determine {space.size} parameters"
            )
        self.parameter_sets = 0  # parameter sets simulated so far (each one kernel pass)

    def model(self, tyres: Sequence[TyreParams]) -> list[dict[str, np.ndarray]]:
        """Simulated forces per file and channel, ``[len(tyres), T]`` each (N)."""
        self.parameter_sets += len(tyres)
        return [simulate(tyres, m) for m in self.measurements]

    def residuals_of(self, model: list[dict[str, np.ndarray]]) -> np.ndarray:
        """Weighted, scaled residuals ``[N, size]`` of simulated forces from :meth:`model`."""
        parts = [
            c.weight * (model[c.file][c.name] - c.measured[None, :]) / c.scale
            for c in self.channels
        ]
        return np.concatenate(parts, axis=1)

    def residuals(self, xs: np.ndarray) -> np.ndarray:
        """Residuals ``[N, size]`` of the scaled parameter vectors ``xs[N, n]``."""
        tyres = [self.space.tyre(self.space.values(x)) for x in np.atleast_2d(xs)]
        return self.residuals_of(self.model(tyres))

    def jacobian(
        self, x: np.ndarray, central: bool = False, at_x: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Residuals at ``x`` and their Jacobian with respect to the scaled parameters, by
        forward (or central) differences, all parameter sets in one pass per file. ``at_x``
        are the residuals at ``x`` where already known (forward differences then skip them).

        Steps point inwards at a bound, so every parameter set stays within its bounds.
        """
        n = len(x)
        low, high = self.space.x_bounds()
        h = CENTRAL_STEP if central else FORWARD_STEP
        steps = np.where(x + h <= high, h, -h)
        reuse = at_x is not None and not central
        rows = [] if reuse else [x]
        for j in range(n):
            forward = x.copy()
            forward[j] += steps[j]
            rows.append(forward)
            if central:
                backward = x.copy()
                backward[j] -= steps[j]
                if backward[j] < low[j]:  # one-sided at a bound
                    backward[j] = x[j]
                rows.append(backward)
        r = self.residuals(np.array(rows))
        if reuse:
            r = np.vstack([at_x[None, :], r])
        jac = np.empty((r.shape[1], n))
        for j in range(n):
            if central:
                fwd, bwd = r[1 + 2 * j], r[2 + 2 * j]
                span = rows[1 + 2 * j][j] - rows[2 + 2 * j][j]
                jac[:, j] = (fwd - bwd) / span
            else:
                jac[:, j] = (r[1 + j] - r[0]) / steps[j]
        return r[0], jac
