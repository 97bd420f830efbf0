"""Time-parametrised straight-line moves, so every motion takes a known, bounded number of steps."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray


def trapezoid_profile(distance: float, max_speed: float, max_accel: float, dt: float) -> NDArray[np.float64]:
    """Travelled distance at the end of each step of an accelerate-cruise-brake move; last entry = distance.

    A zero distance gives an empty array; the length is the move's step count.
    """
    if distance <= 0.0:
        return np.zeros(0)
    t_acc = max_speed / max_accel
    if max_accel * t_acc**2 >= distance:  # triangular: never reaches max_speed
        t_acc = math.sqrt(distance / max_accel)
        peak = max_accel * t_acc
        t_total = 2.0 * t_acc
    else:
        peak = max_speed
        t_total = 2.0 * t_acc + (distance - max_accel * t_acc**2) / max_speed
    n = max(1, math.ceil(t_total / dt - 1e-9))
    t = np.minimum(np.arange(1, n + 1) * dt, t_total)
    s = np.where(
        t < t_acc,
        0.5 * max_accel * t**2,
        np.where(
            t < t_total - t_acc,
            0.5 * max_accel * t_acc**2 + peak * (t - t_acc),
            distance - 0.5 * max_accel * (t_total - t) ** 2,
        ),
    )
    s[-1] = distance
    return np.asarray(s, dtype=np.float64)
