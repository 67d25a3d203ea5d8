"""The liquid model both halves of the plugin share: the free surface follows the
quasi-static angle (normal to the specific force) with a first-order lag ``tau_s``; the
liquid is a point mass at the c.g. of that tilted surface (exact elliptical-tank geometry)."""

from __future__ import annotations

import math

import numpy as np

from cosim.physics.tank import EllipticalTank


def quasi_static_angle(u: np.ndarray, g: float) -> float:
    """Surface angle [rad] normal to the specific force for inputs u (tank axes)."""
    ay, az, phi = float(u[0]), float(u[1]), float(u[2])
    fy = ay * math.cos(phi) + (az + g) * math.sin(phi)
    fz = -ay * math.sin(phi) + (az + g) * math.cos(phi)
    return math.atan2(-fy, fz)


def lag_step(theta: float, u: np.ndarray, dt: float, tau_s: float, g: float) -> float:
    """The lagged angle after ``dt`` [s] (exact for inputs held over the step)."""
    target = quasi_static_angle(u, g)
    return target + (theta - target) * math.exp(-dt / tau_s)


def loads(tank: EllipticalTank, fill: float, theta: float, u: np.ndarray) -> np.ndarray:
    """(Fy, Fz, Mx) [N, N, N m] on the tank of the liquid mass at the tilted-surface c.g."""
    m, g = tank.liquid_mass_kg(fill), tank.g_mps2
    ry, rz = tank.cg_tilted(fill, theta)
    ay, az, phi = float(u[0]), float(u[1]), float(u[2])
    fy = -m * (ay * math.cos(phi) + (az + g) * math.sin(phi))
    fz = -m * (-ay * math.sin(phi) + (az + g) * math.cos(phi))
    return np.array([fy, fz, ry * fz - rz * fy])
