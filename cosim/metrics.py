"""Figures of merit of a run, from its recorded signals.

All peaks are of absolute values. Units are in the names. Path error counts from the
manoeuvre start (before it, the driver holds a straight lead-in).
"""

from __future__ import annotations

import math

import numpy as np


def _peak(x: np.ndarray) -> float:
    return float(np.max(np.abs(x))) if x.size else float("nan")


def compute_metrics(sig: dict[str, np.ndarray], liquid_mass_kg: float, g_mps2: float,
                    manoeuvre_start_s: float | None) -> dict[str, float | None]:
    """Metrics of a run from its signals (see module docstring)."""
    t = sig["time_s"]
    m: dict[str, float | None] = {}
    m["simulated_time_s"] = float(t[-1]) if t.size else 0.0
    m["peak_ay_tractor_mps2"] = _peak(sig["tractor_ay_mps2"])
    m["peak_ay_trailer_mps2"] = _peak(sig["trailer_ay_mps2"])
    m["peak_ay_tank_mps2"] = _peak(sig["tank_ay_mps2"])
    ra = m["peak_ay_trailer_mps2"] / m["peak_ay_tractor_mps2"] if m["peak_ay_tractor_mps2"] else float("nan")
    m["rearward_amplification"] = float(ra)
    m["peak_LTR_tractor"] = _peak(sig["LTR_tractor"])
    m["peak_LTR_trailer"] = _peak(sig["LTR_trailer"])
    axles = [k for k in sig if k.startswith("LTR_axle")]
    m["peak_LTR_axle"] = max((_peak(sig[k]) for k in axles), default=float("nan"))
    m["peak_roll_tractor_deg"] = math.degrees(_peak(sig["tractor_roll_rad"]))
    m["peak_roll_trailer_deg"] = math.degrees(_peak(sig["trailer_roll_rad"]))
    lift = np.nonzero(sig["wheel_lift"] > 0.5)[0] if "wheel_lift" in sig else np.zeros(0, int)
    m["wheel_lift_time_s"] = float(t[lift[0]]) if lift.size else None
    if "path_error_m" in sig and manoeuvre_start_s is not None:
        sel = t >= manoeuvre_start_s
        e = sig["path_error_m"][sel]
        m["max_path_error_m"] = _peak(e)
        m["rms_path_error_m"] = float(np.sqrt(np.mean(e**2))) if e.size else float("nan")
    m["peak_liquid_Fy_N"] = _peak(sig["liquid_Fy_N"])
    m["peak_liquid_dFz_N"] = _peak(sig["liquid_Fz_N"] + liquid_mass_kg * g_mps2)
    m["peak_liquid_Mx_Nm"] = _peak(sig["liquid_Mx_Nm"])
    m["peak_liquid_Mx_rollcentre_Nm"] = _peak(sig["liquid_Mx_rollcentre_Nm"])
    if "fluid_surface_angle_rad" in sig:
        m["peak_surface_angle_deg"] = math.degrees(_peak(sig["fluid_surface_angle_rad"]))
    m["min_speed_mps"] = float(np.min(sig["tractor_speed_mps"])) if t.size else float("nan")
    return m


def check_expectations(metrics: dict[str, float | None], expect: dict[str, tuple[float | None, float | None]]
                       ) -> list[tuple[str, bool, str]]:
    """(metric, passed, message) for each expected bound."""
    out = []
    for name, (lo, hi) in expect.items():
        v = metrics.get(name)
        if v is None or (isinstance(v, float) and math.isnan(v)):
            out.append((name, False, f"{name}: not available in this run (metrics: {sorted(metrics)})"))
            continue
        ok = (lo is None or v >= lo) and (hi is None or v <= hi)
        rng = f"[{'-inf' if lo is None else lo}, {'+inf' if hi is None else hi}]"
        out.append((name, ok, f"{name} = {v:.6g} {'within' if ok else 'outside'} {rng}"))
    return out
