"""Figures of merit of a run, from its recorded signals.

All peaks are of absolute values. Units are in the names. Path error counts from the
manoeuvre start (before it, the driver holds a straight lead-in).
"""

from __future__ import annotations

import math

import numpy as np

from cosim.config.signals import BASELINES

SATURATION_WARN = 0.05
"""A run (or replay) whose float board is saturated more than this fraction of its samples
says so: the observers ran on their models alone then."""


def _peak(x: np.ndarray | None) -> float | None:
    """Peak |x|; None when the run has no such signal (a vehicle FMU that does not give it)."""
    if x is None:
        return None
    return float(np.max(np.abs(x))) if x.size else float("nan")


def compute_metrics(sig: dict[str, np.ndarray], liquid_mass_kg: float, g_mps2: float,
                    manoeuvre_start_s: float | None) -> dict[str, float | None]:
    """Metrics of a run from its signals (see module docstring)."""
    t = sig["time_s"]
    m: dict[str, float | None] = {}
    m["simulated_time_s"] = float(t[-1]) if t.size else 0.0
    m["peak_ay_tractor_mps2"] = _peak(sig.get("tractor_ay_mps2"))
    m["peak_ay_trailer_mps2"] = _peak(sig.get("trailer_ay_mps2"))
    m["peak_ay_tank_mps2"] = _peak(sig["tank_ay_mps2"])
    tractor, trailer = m["peak_ay_tractor_mps2"], m["peak_ay_trailer_mps2"]
    m["rearward_amplification"] = (None if tractor is None or trailer is None
                                   else float(trailer / tractor) if tractor else float("nan"))
    m["peak_LTR_tractor"] = _peak(sig.get("LTR_tractor"))
    m["peak_LTR_trailer"] = _peak(sig.get("LTR_trailer"))
    axles = [k for k in sig if k.startswith("LTR_axle")]
    m["peak_LTR_axle"] = max((float(_peak(sig[k])) for k in axles), default=None)  # type: ignore[arg-type]
    roll_tractor, roll_trailer = _peak(sig.get("tractor_roll_rad")), _peak(sig["trailer_roll_rad"])
    m["peak_roll_tractor_deg"] = None if roll_tractor is None else math.degrees(roll_tractor)
    m["peak_roll_trailer_deg"] = math.degrees(float(roll_trailer))  # type: ignore[arg-type]
    lift = np.nonzero(sig["wheel_lift"] > 0.5)[0] if "wheel_lift" in sig else np.zeros(0, int)
    m["wheel_lift_time_s"] = float(t[lift[0]]) if lift.size else None
    ay_trailer = sig.get("trailer_ay_mps2")
    # the rollover threshold a steady-state test measures: lateral acceleration at the first lift
    m["ay_at_wheel_lift_g"] = float(abs(ay_trailer[lift[0]]) / g_mps2) if lift.size and ay_trailer is not None else None
    sw = sig.get("steering_wheel_angle_rad")
    m["peak_steering_rate_degps"] = (math.degrees(float(np.max(np.abs(np.diff(sw) / np.diff(t)))))
                                     if sw is not None and t.size > 1 else None)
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
        m["peak_surface_angle_deg"] = math.degrees(float(_peak(sig["fluid_surface_angle_rad"])))  # type: ignore[arg-type]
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


def sensing_metrics(sig: dict[str, np.ndarray]) -> dict[str, float]:
    """Float-board chain: RMS of the measured reading against the ideal board reading and
    against the fluid model's equivalent surface angle [deg], over accepted, unsaturated samples."""
    if "sensor_theta_measured_rad" not in sig:
        return {}
    meas = sig["sensor_theta_measured_rad"]
    ok = np.isfinite(meas) & (sig["sensor_saturated"] < 0.5)
    out = {"sensing_saturated_fraction": float(np.mean(sig["sensor_saturated"] > 0.5)),
           "sensing_rejected_fraction": float(np.mean(sig["sensor_quality_ok"] < 0.5))}
    if ok.any():
        true = sig["sensor_theta_true_rad"][ok]
        out["sensing_rms_error_deg"] = math.degrees(float(np.sqrt(np.mean((meas[ok] - true) ** 2))))
        if "fluid_surface_angle_rad" in sig:
            d = meas[ok] - sig["fluid_surface_angle_rad"][ok]
            out["sensing_rms_vs_equivalent_angle_deg"] = math.degrees(float(np.sqrt(np.mean(d**2))))
        sm = sig["sensor_theta_smoothed_rad"][ok]
        out["sensing_smoothed_rms_error_deg"] = math.degrees(float(np.sqrt(np.mean((sm - true) ** 2))))
    return out


def observer_run_metrics(sig: dict[str, np.ndarray], baselines: tuple[str, ...] = BASELINES) -> dict[str, float]:
    """Per observer: time-averaged errors (seed Fig. 16g final values) of Mx, Fy, Fz against
    the fluid backend's own loads (Mx about the tank centre, and about the trailer roll centre)
    and of the SP angle against the truth's SP angle, plus the Mx error ratio to each open-loop
    baseline present."""
    from cosim.observers.metrics import time_averaged_error

    labels = sorted(k[len("obs_"):-len("_Mx_Nm")] for k in sig if k.startswith("obs_") and k.endswith("_Mx_Nm"))
    out: dict[str, float] = {}
    # the roll centre's depth below the tank centre, from the recorded moments (Mx_rc = Mx - d Fy)
    fy = sig["liquid_Fy_N"]
    d_rc = float(np.dot(sig["liquid_Mx_Nm"] - sig["liquid_Mx_rollcentre_Nm"], fy) / max(float(np.dot(fy, fy)), 1e-30))
    for lab in labels:
        out[f"observer_{lab}_Mx_error_Nm"] = time_averaged_error(sig[f"obs_{lab}_Mx_Nm"], sig["liquid_Mx_Nm"])
        out[f"observer_{lab}_Mx_rollcentre_error_Nm"] = time_averaged_error(
            sig[f"obs_{lab}_Mx_Nm"] - d_rc * sig[f"obs_{lab}_Fy_N"], sig["liquid_Mx_rollcentre_Nm"])
        out[f"observer_{lab}_Fy_error_N"] = time_averaged_error(sig[f"obs_{lab}_Fy_N"], sig["liquid_Fy_N"])
        out[f"observer_{lab}_Fz_error_N"] = time_averaged_error(sig[f"obs_{lab}_Fz_N"], sig["liquid_Fz_N"])
        if np.all(np.isfinite(sig.get("truth_theta_sp_rad", np.array([np.nan])))):
            out[f"observer_{lab}_theta_error_deg"] = math.degrees(
                time_averaged_error(sig[f"obs_{lab}_theta_sp_rad"], sig["truth_theta_sp_rad"]))
    if labels and np.all(np.isfinite(sig.get("truth_sp_formula_Mx_Nm", np.array([np.nan])))):
        out["observer_floor_Mx_error_Nm"] = time_averaged_error(sig["truth_sp_formula_Mx_Nm"], sig["liquid_Mx_Nm"])
    for base in baselines:
        ref = out.get(f"observer_{base}_Mx_error_Nm")
        if not ref:
            continue
        for lab in labels:
            out[f"observer_{lab}_Mx_ratio_to_{base}"] = out[f"observer_{lab}_Mx_error_Nm"] / ref
    return out


def fusion_comparison_metrics(sig: dict[str, np.ndarray], dmtp: object, tank: object, fill: float
                              ) -> dict[str, float]:
    """Seed Fig. 12: the DMTP truth's angles fused to one SP angle by each method (cg, conv21,
    conv22), put through the SP force formula and compared with the DMTP's own loads:
    time-averaged errors of Fy, Fz, Mx per method (``fusion_<method>_<load>_error_<unit>``)."""
    from cosim.observers.dmtp_angles import fuse_many, fused_rates_many
    from cosim.observers.metrics import time_averaged_error
    from cosim.observers.sp_loads import SPLoads
    from cosim.pendulum.fusion import FUSION_METHODS, AngleFusion

    needed = ("fluid_theta1_rad", "fluid_theta2_rad", "fluid_theta1_rate_radps", "fluid_theta2_rate_radps")
    if not all(k in sig for k in needed):
        return {}
    X = np.column_stack([sig[k] for k in needed])
    U = np.column_stack([sig["tank_ay_mps2"], sig["tank_az_mps2"], sig["trailer_roll_rad"],
                         sig["trailer_roll_rate_radps"], sig["trailer_roll_acc_radps2"]])
    truth = np.column_stack([sig["liquid_Fy_N"], sig["liquid_Fz_N"], sig["liquid_Mx_Nm"]])
    sp = SPLoads(tank, fill)  # type: ignore[arg-type]
    out: dict[str, float] = {}
    for method in FUSION_METHODS:
        f = AngleFusion.for_dmtp(dmtp, method)  # type: ignore[arg-type]
        loads = sp.loads_many(fuse_many(f, X[:, 0], X[:, 1]), fused_rates_many(f, X), U)
        for i, (name, unit) in enumerate((("Fy", "N"), ("Fz", "N"), ("Mx", "Nm"))):
            out[f"fusion_{method}_{name}_error_{unit}"] = time_averaged_error(loads[:, i], truth[:, i])
    return out
