"""Drive the openfoam adapter directly (no vehicle) on the small 0.62 x 0.45 m section."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

import cosim.adapters.openfoam  # noqa: F401  (registers the backend)
from cosim.adapters.openfoam import OpenFOAMFluid
from cosim.contract import FluidInit
from cosim.physics.tank import EllipticalTank

TANK = EllipticalTank(a_m=0.62, b_m=0.45, length_m=2.0)
FILL = 0.5
H = 0.01
CELL = 0.02  # 2.2k cells: ~2 wall s per simulated s on one core while sloshing


def make(**options: object) -> tuple[OpenFOAMFluid, object]:
    opts = {"cell_size_m": CELL, "timeout_s": 60.0, "keep_case": False, **options}
    f = OpenFOAMFluid(opts)
    reply = f.start(FluidInit(TANK, FILL, 0.0, H))
    return f, reply


def run(f: OpenFOAMFluid, u: Callable[[float], np.ndarray], t0: float, t1: float,
        k0: int | None = None) -> dict[str, np.ndarray]:
    """Step from t0 to t1; returns t (ends of steps), loads_end, loads_mean, angle."""
    k = round(t0 / H) if k0 is None else k0
    n = round((t1 - t0) / H)
    out: dict[str, list] = {"t": [], "end": [], "mean": [], "angle": []}
    for i in range(n):
        t = t0 + i * H
        r = f.step(k + i, t, H, u(t), u(t + H))
        out["t"].append(t + H)
        out["end"].append(r.loads_end)
        out["mean"].append(r.loads_mean)
        out["angle"].append(r.surface_angle_rad)
    return {key: np.array(v) for key, v in out.items()}


def const(ay: float = 0.0) -> Callable[[float], np.ndarray]:
    return lambda t: np.array([ay, 0.0, 0.0, 0.0, 0.0])


def mass_kg() -> float:
    return TANK.liquid_mass_kg(FILL)


def f1_linear_hz(ay: float) -> float:
    """First lateral frequency about the tilted mean surface: the linear reference at the
    effective gravity |g - a| (the tilt's geometric effect is second order in the angle)."""
    from cosim.physics.modal import lateral_modes

    g_eff = math.hypot(TANK.g_mps2, ay)
    return lateral_modes(TANK.a_m, TANK.b_m, TANK.depth_from_fill(FILL), 2, g_mps2=g_eff).modes[0].freq_Hz
