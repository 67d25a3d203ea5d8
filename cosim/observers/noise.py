"""Process noise of the observers' filters."""

from __future__ import annotations

import numpy as np


def white_accel_Q(q: tuple[float, ...] | np.ndarray, dt: float) -> np.ndarray:
    """Discrete process noise [angles..., rates...] of white angular-acceleration noise of
    intensity ``q[j]`` [rad^2/s^3] on each degree of freedom, over ``dt`` [s]."""
    n = len(q)
    Q = np.zeros((2 * n, 2 * n))
    for j, qj in enumerate(q):
        Q[j, j] = qj * dt**3 / 3.0
        Q[j, n + j] = Q[n + j, j] = qj * dt**2 / 2.0
        Q[n + j, n + j] = qj * dt
    return Q
