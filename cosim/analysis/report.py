"""Plots of a run directory (PNG, matplotlib without a display)."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from cosim.run.record import read_timeseries  # noqa: E402


def _save(fig: plt.Figure, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


_VEHICLE_PLOTTED = ("trailer_axle_group_x_m", "trailer_axle_group_y_m", "tractor_ay_mps2", "trailer_ay_mps2",
                    "tractor_roll_rad", "LTR_tractor", "LTR_trailer")
"""Vehicle signals the plots show that a user's FMU may not give (``cosim.vehicle.variable_map`` roles
needed for ``metrics``)."""


Signals = dict[str, np.ndarray]
"""A run's time series by signal name (:func:`cosim.run.record.read_timeseries`), ``time_s`` included."""


def plot_run(run_dir: Path) -> list[Path]:
    """Write ``plots/*.png`` for the run: path, accelerations, roll, LTR, liquid loads, sensor,
    observers, driver (the sensor's and observers' only when the run has them)."""
    run_dir = Path(run_dir)
    s = read_timeseries(run_dir)
    if not s or s["time_s"].size == 0:
        raise ValueError(f"{run_dir}: no recorded signals to plot")
    out = run_dir / "plots"
    out.mkdir(exist_ok=True)
    for name in _VEHICLE_PLOTTED:  # a vehicle FMU that does not give a signal: its line stays empty
        s.setdefault(name, np.full(s["time_s"].size, np.nan))
    status = ""
    if (run_dir / "run.json").exists():
        info = json.loads((run_dir / "run.json").read_text())
        status = f" [{info.get('status')}]" if info.get("status") != "complete" else ""
    files = []
    for plot in _PLOTS:
        made = plot(s, run_dir.name + status)
        if made is not None:
            files.append(_save(made[0], out / made[1]))
    return files


def _path(s: Signals, name: str) -> tuple[plt.Figure, str]:
    t = s["time_s"]
    fig, ax = plt.subplots(2, 1, figsize=(10, 6))
    if "path_y_ref_m" in s:
        ax[0].plot(s["front_axle_x_m"], s["path_y_ref_m"], "k--", lw=1, label="reference path")
    ax[0].plot(s["front_axle_x_m"], s["front_axle_y_m"], label="tractor front axle")
    ax[0].plot(s["trailer_axle_group_x_m"], s["trailer_axle_group_y_m"], label="trailer axle group")
    ax[0].set(xlabel="X [m]", ylabel="Y [m]", title=f"Trajectory - {name}")
    ax[0].legend()
    ax[1].plot(t, s.get("path_error_m", np.zeros_like(t)))
    ax[1].set(xlabel="time [s]", ylabel="path error [m]")
    return fig, "path.png"


def _lateral_acceleration(s: Signals, name: str) -> tuple[plt.Figure, str]:
    t = s["time_s"]
    fig, ax = plt.subplots(figsize=(10, 4))
    ax.plot(t, s["tractor_ay_mps2"], label="tractor (c.g.)")
    ax.plot(t, s["trailer_ay_mps2"], label="trailer (c.g.)")
    ax.plot(t, s["tank_ay_mps2"], ":", label="tank centre")
    ax.set(xlabel="time [s]", ylabel="lateral acceleration [m/s^2]", title="Lateral accelerations")
    ax.legend()
    return fig, "lateral_acceleration.png"


def _roll(s: Signals, name: str) -> tuple[plt.Figure, str]:
    t = s["time_s"]
    fig, ax = plt.subplots(figsize=(10, 4))
    ax.plot(t, np.degrees(s["tractor_roll_rad"]), label="tractor")
    ax.plot(t, np.degrees(s["trailer_roll_rad"]), label="trailer")
    if "fluid_surface_angle_rad" in s:
        ax.plot(t, np.degrees(s["fluid_surface_angle_rad"]), ":", label="free surface (tank axes)")
    ax.set(xlabel="time [s]", ylabel="angle [deg]", title="Roll angles")
    ax.legend()
    return fig, "roll.png"


def _ltr(s: Signals, name: str) -> tuple[plt.Figure, str]:
    t = s["time_s"]
    fig, ax = plt.subplots(figsize=(10, 4))
    ax.plot(t, s["LTR_tractor"], label="tractor")
    ax.plot(t, s["LTR_trailer"], label="trailer")
    for k in sorted(k for k in s if k.startswith("LTR_axle")):
        ax.plot(t, s[k], lw=0.6, alpha=0.6, label=k.replace("LTR_", ""))
    ax.axhline(1.0, color="r", lw=0.8)
    ax.axhline(-1.0, color="r", lw=0.8)
    ax.set(xlabel="time [s]", ylabel="LTR [-]", title="Lateral load transfer ratio")
    ax.legend(ncol=4, fontsize=8)
    return fig, "ltr.png"


def _liquid_loads(s: Signals, name: str) -> tuple[plt.Figure, str]:
    t = s["time_s"]
    fig, ax = plt.subplots(3, 1, figsize=(10, 7), sharex=True)
    ax[0].plot(t, s["liquid_Fy_N"] / 1e3)
    ax[0].set(ylabel="Fy [kN]", title="Liquid loads on the tank (tank axes)")
    ax[1].plot(t, s["liquid_Fz_N"] / 1e3)
    ax[1].set(ylabel="Fz [kN]")
    ax[2].plot(t, s["liquid_Mx_Nm"] / 1e3, label="about the tank centre")
    if "liquid_Mx_rollcentre_Nm" in s:
        ax[2].plot(t, s["liquid_Mx_rollcentre_Nm"] / 1e3, label="about the roll centre")
    ax[2].set(xlabel="time [s]", ylabel="Mx [kN m]")
    ax[2].legend()
    return fig, "liquid_loads.png"


def _sensing(s: Signals, name: str) -> tuple[plt.Figure, str] | None:
    if "sensor_theta_measured_rad" not in s:
        return None
    t = s["time_s"]
    fig, ax = plt.subplots(figsize=(10, 4))
    ax.plot(t, np.degrees(s["fluid_surface_angle_rad"]), "k", lw=0.8, label="model equivalent angle")
    ax.plot(t, np.degrees(s["sensor_theta_true_rad"]), label="ideal board reading")
    ax.plot(t, np.degrees(s["sensor_theta_measured_rad"]), ".", ms=1.5, label="measured")
    ax.plot(t, np.degrees(s["sensor_theta_smoothed_rad"]), label="smoothed (Luenberger)")
    sat = s["sensor_saturated"] > 0.5
    if sat.any():
        ax.plot(t[sat], np.degrees(s["sensor_theta_measured_rad"][sat]), "rx", ms=3, label="saturated")
    ax.set(xlabel="time [s]", ylabel="surface angle [deg]", title="Float-board sensor")
    ax.legend(fontsize=8)
    return fig, "sensing.png"


def _observers(s: Signals, name: str) -> tuple[plt.Figure, str] | None:
    labels = sorted(k[4:-6] for k in s if k.startswith("obs_") and k.endswith("_Mx_Nm"))
    if not labels:
        return None
    t = s["time_s"]
    fig, ax = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    ax[0].plot(t, s["liquid_Mx_Nm"] / 1e3, "k", lw=1.5, label="truth (fluid backend)")
    for lab in labels:
        ax[0].plot(t, s[f"obs_{lab}_Mx_Nm"] / 1e3, lw=0.9, label=lab)
        err = np.abs(s[f"obs_{lab}_Mx_Nm"] - s["liquid_Mx_Nm"])
        ax[1].plot(t, np.cumsum(err) / np.arange(1, err.size + 1), label=lab)
    if "truth_sp_formula_Mx_Nm" in s and np.all(np.isfinite(s["truth_sp_formula_Mx_Nm"])):
        err = np.abs(s["truth_sp_formula_Mx_Nm"] - s["liquid_Mx_Nm"])
        ax[1].plot(t, np.cumsum(err) / np.arange(1, err.size + 1), "k--", lw=0.8, label="SP-formula floor")
    ax[0].set(ylabel="Mx [kN m]", title="Observed roll moment (about the tank centre)")
    ax[0].legend(fontsize=8, ncol=3)
    ax[1].set(xlabel="time [s]", ylabel="time-averaged |error| [N m]", title="Seed Fig. 16g metric")
    ax[1].legend(fontsize=8, ncol=3)
    return fig, "observers.png"


def _driver(s: Signals, name: str) -> tuple[plt.Figure, str]:
    t = s["time_s"]
    fig, ax = plt.subplots(figsize=(10, 3.5))
    ax.plot(t, np.degrees(s["steering_wheel_angle_rad"]))
    ax.set(xlabel="time [s]", ylabel="steering wheel [deg]", title="Driver")
    ax2 = ax.twinx()
    ax2.plot(t, s["tractor_speed_mps"] * 3.6, "g", lw=0.8)
    ax2.set_ylabel("speed [km/h]", color="g")
    return fig, "driver.png"


_PLOTS: tuple[Callable[[Signals, str], tuple[plt.Figure, str] | None], ...] = (
    _path, _lateral_acceleration, _roll, _ltr, _liquid_loads, _sensing, _observers, _driver)
"""The figures of :func:`plot_run`, in the order it writes them: each takes the signals and the
run's title, and gives (figure, file name) or None (the run lacks what it shows)."""
