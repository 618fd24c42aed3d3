"""The noise level of a measured signal, estimated from the signal alone.

The second difference ``y[i+1] - 2 y[i] + y[i-1]`` of a smooth signal sampled every few
milliseconds is nearly zero, while white noise of standard deviation ``sigma`` gives it the
standard deviation ``sqrt(6) sigma``. The median absolute deviation makes the estimate blind
to the few samples where the signal has a kink (the start of a ramp, a step in the inputs).
Correlated (filtered) noise is underestimated, which is the estimate's known limit.
"""

from __future__ import annotations

import math

import numpy as np

#: Median absolute deviation to standard deviation for a normal distribution.
MAD_TO_SIGMA = 1.4826


def noise_level(y: np.ndarray) -> float:
    """Estimated standard deviation of white noise on the sampled signal ``y`` (its unit)."""
    y = np.asarray(y, dtype=float)
    if len(y) < 5:
        return 0.0
    second = y[2:] - 2.0 * y[1:-1] + y[:-2]
    mad = float(np.median(np.abs(second - np.median(second))))
    return MAD_TO_SIGMA * mad / math.sqrt(6.0)
