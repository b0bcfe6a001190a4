"""The Savitzky-Golay filters that turn a sampled trajectory into the signals the comfort bounds check."""

from __future__ import annotations

import numpy as np
from scipy.signal import savgol_filter

# Savitzky-Golay filters (window, polynomial order) as nuPlan's closed-loop comfort metrics apply them
# (nuplan.planning.metrics.utils.state_extractors): acceleration is smoothed over 8 samples, jerk is the
# derivative of that over 15, and both yaw derivatives fall back to approximate_derivatives' default window
# of 5, because extract_ego_yaw_rate does not pass its own window_length on.
ACCEL_FILTER = (8, 2)
JERK_FILTER = (15, 2)
YAW_RATE_FILTER = (5, 2)
YAW_ACCEL_FILTER = (5, 3)


def savgol(values: np.ndarray, dt: float, window: int, order: int, deriv: int = 0) -> np.ndarray:
    """The filtered signal (deriv 0) or its derivative; the window is cut to a short series."""
    window = min(window, len(values))
    if window <= order:
        return np.zeros_like(values) if deriv else values
    return savgol_filter(values, window_length=window, polyorder=order, deriv=deriv, delta=dt)
