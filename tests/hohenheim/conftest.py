"""Shared fixtures for the hohenheim tests: the shipped rear tyre and a constant-input runner."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from hohenheim import TyreModel, TyreParams, WheelResult, load_tyre

#: Wheel load of the paper's single wheel tester runs (N).
LOAD = 20e3


@pytest.fixture(scope="session")
def rear() -> TyreParams:
    """The shipped 520/70 R38 (the paper's tyre)."""
    return load_tyre("520-70R38")


@pytest.fixture(scope="session")
def run_constant() -> Callable[..., tuple[WheelResult, np.ndarray, np.ndarray]]:
    """Run one tyre with constant inputs; returns the last result and F_x, F_y histories."""

    def run(
        tyre: TyreParams,
        v_x: float,
        v_y: float,
        omega: float,
        duration: float,
        wheel_load: float = LOAD,
        dt: float = 0.002,
        friction: float = 1.0,
    ) -> tuple[WheelResult, np.ndarray, np.ndarray]:
        model = TyreModel([tyre])
        n = int(round(duration / dt))
        fx, fy = np.zeros(n), np.zeros(n)
        result = None
        for i in range(n):
            result = model.step([v_x], [v_y], [omega], [wheel_load], dt, friction)
            fx[i], fy[i] = result.force_x[0], result.force_y[0]
        assert result is not None
        return result, fx, fy

    return run
