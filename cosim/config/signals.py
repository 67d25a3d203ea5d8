"""Names of what a run records and computes, known before t = 0: the signals (timeseries
columns) and the metrics (metrics.json keys) a scenario can produce. Event conditions and
``expect`` bounds are checked against them when the scenario is loaded, so a misspelt name is
an input error (exit 2) instead of a surprise after the simulation.

The coordinator and the observation chain build their recorded signals from the tables here;
``tests/test_scenario.py`` checks that a real run produces nothing outside these names.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from cosim.config.scenario import Scenario

COORDINATOR_SIGNALS: tuple[tuple[str, str, str], ...] = (
    ("wheel_lift", "1", "1 while any wheel has lifted off"),
    ("steering_wheel_angle_rad", "rad", "driver command (road wheel = this / steering ratio)"),
    ("target_speed_mps", "m/s", "speed command"),
    ("path_error_m", "m", "lateral distance of the front axle from the reference path, + left"),
    ("path_y_ref_m", "m", "reference path Y at the front axle"),
    ("liquid_Fx_N", "N", "longitudinal liquid load on the tank (rigid, -m a_x)"),
    ("liquid_Fy_N", "N", "lateral liquid load on the tank, tank axes"),
    ("liquid_Fz_N", "N", "vertical liquid load on the tank incl. weight, tank axes"),
    ("liquid_Mx_Nm", "N m", "liquid roll moment about the tank centre, ISO sign"),
    ("liquid_Mx_rollcentre_Nm", "N m",
     "liquid roll moment about the trailer roll centre below the tank (the seed's o2B point)"),
    ("coupling_Fx_N", "N", "longitudinal load given to the FMU"),
    ("coupling_Fy_N", "N", "lateral load given to the FMU"),
    ("coupling_Fz_N", "N", "vertical load given to the FMU"),
    ("coupling_Mx_Nm", "N m", "roll moment given to the FMU"),
    ("fluid_surface_angle_rad", "rad", "equivalent free-surface angle, tank axes"),
    ("implicit_iterations", "1", "fixed-point iterations of the last step (implicit mode)"),
)
"""(name, unit, description) the coordinator records after ``time_s`` and the FMU outputs;
then the fluid backend's state as ``fluid_<state name>``."""

SENSOR_SIGNALS: tuple[tuple[str, str, str], ...] = (
    ("sensor_theta_true_rad", "rad", "ideal float-board reading of the surface, tank axes"),
    ("sensor_theta_measured_rad", "rad", "float-board reading (NaN when the frame was rejected)"),
    ("sensor_theta_smoothed_rad", "rad", "Luenberger-smoothed reading"),
    ("sensor_theta_rate_radps", "rad/s", "Luenberger rate estimate"),
    ("sensor_mean_height_m", "m", "measured liquid level at the rod above the tank bottom"),
    ("sensor_quality_ok", "1", "1 when the image pipeline accepted the frame"),
    ("sensor_saturated", "1", "1 when the board is at a stop or the fill is outside the design window"),
)
"""Signals of the sensing stage (when the scenario has ``sensing:``)."""

TRUTH_SIGNALS: tuple[tuple[str, str, str], ...] = (
    ("truth_theta_sp_rad", "rad", "the fluid backend's own linearised-SP angle (DMTP: fusion g2; SP: theta)"),
    ("truth_sp_formula_Mx_Nm", "N m", "SP force formula fed with the truth's own SP angle: the best any observer "
                                      "of the SP angle can do"),
)
"""Signals recorded once when the scenario has observers."""

OBSERVER_SIGNALS: tuple[tuple[str, str, str], ...] = (
    ("theta_sp_rad", "rad", "SP angle"),
    ("Fy_N", "N", "Fy (SP force formula)"),
    ("Fz_N", "N", "Fz (SP force formula)"),
    ("Mx_Nm", "N m", "Mx about the tank centre"),
)
"""Per observer label: ``obs_<label>_<name>``."""

def in_table_order(table: tuple[tuple[str, str, str], ...], values: Mapping[str, float], where: str) -> list[float]:
    """``values`` (by signal name) in the order of ``table``'s signals, so that a stage names what
    it records instead of keeping a second list in step with the table; a name missing or
    extra is an error naming ``where``."""
    try:
        out = [values[n] for n, _, _ in table]
    except KeyError as exc:
        raise ValueError(f"{where}: no value for signal {exc.args[0]!r}") from None
    if len(values) != len(out):
        extra = sorted(set(values) - {n for n, _, _ in table})
        raise ValueError(f"{where}: values for signals not in its table: {extra}")
    return out


RUN_METRICS = (
    "simulated_time_s", "peak_ay_tractor_mps2", "peak_ay_trailer_mps2", "peak_ay_tank_mps2", "rearward_amplification",
    "peak_LTR_tractor", "peak_LTR_trailer", "peak_LTR_axle", "peak_roll_tractor_deg", "peak_roll_trailer_deg",
    "wheel_lift_time_s", "ay_at_wheel_lift_g", "peak_steering_rate_degps", "max_path_error_m", "rms_path_error_m",
    "peak_liquid_Fy_N", "peak_liquid_dFz_N",
    "peak_liquid_Mx_Nm", "peak_liquid_Mx_rollcentre_Nm", "peak_surface_angle_deg", "min_speed_mps",
    "gates_passed", "gates_failed", "wall_time_s", "real_time_factor",
)
SENSING_METRICS = ("sensing_saturated_fraction", "sensing_rejected_fraction", "sensing_rms_error_deg",
                   "sensing_rms_vs_equivalent_angle_deg", "sensing_smoothed_rms_error_deg")
OBSERVER_METRICS = ("Mx_error_Nm", "Mx_rollcentre_error_Nm", "Fy_error_N", "Fz_error_N", "theta_error_deg",
                    "observed_fraction", "failed_at_s")
"""Per observer label: ``observer_<label>_<name>``; and ``observer_<label>_Mx_ratio_to_<baseline>``."""
BASELINES = ("open-loop-sp", "open-loop-dmtp", "open-loop-modal")
"""Observer labels that the others' Mx errors are also given as ratios to."""


def observer_labels(sc: Scenario) -> list[str]:
    return [r.label or r.name for r in sc.observer.run] if sc.observer is not None else []


def metric_names(sc: Scenario) -> set[str]:
    """Every metric a run of ``sc`` can write (whether a run does also depends on what happens)."""
    out = set(RUN_METRICS)
    if sc.sensing is not None:
        out.update(SENSING_METRICS)
    labels = observer_labels(sc)
    if labels:
        out.add("observer_floor_Mx_error_Nm")
    for lab in labels:
        out.update(f"observer_{lab}_{m}" for m in OBSERVER_METRICS)
        out.update(f"observer_{lab}_Mx_ratio_to_{b}" for b in BASELINES if b in labels)
    if sc.fluid.backend == "dmtp":
        from cosim.pendulum.fusion import FUSION_METHODS

        out.update(f"fusion_{m}_{load}_error_{unit}" for m in FUSION_METHODS
                   for load, unit in (("Fy", "N"), ("Fz", "N"), ("Mx", "Nm")))
    return out


def signal_names(sc: Scenario, vehicle_outputs: list[str] | None = None) -> set[str] | None:
    """Every signal a run of ``sc`` records except the fluid backend's ``fluid_*`` state.
    ``vehicle_outputs``: the names the FMU's outputs are recorded under
    (:func:`cosim.vehicle.variable_map.recorded_outputs`); without them, the builtin FMU's, or None
    for a user's FMU (known only once it is read)."""
    if vehicle_outputs is None:
        if sc.vehicle.fmu != "builtin":
            return None
        from cosim.fmu.variables import TRACTOR_SEMITRAILER

        vehicle_outputs = [v.name for v in TRACTOR_SEMITRAILER
                           if v.causality == "output" and v.type == "Real" and not v.name.startswith("rk4_")]
    out = {"time_s"} | set(vehicle_outputs)
    out.update(n for n, _, _ in COORDINATOR_SIGNALS)
    if sc.sensing is not None:
        out.update(n for n, _, _ in SENSOR_SIGNALS)
    labels = observer_labels(sc)
    if labels:
        out.update(n for n, _, _ in TRUTH_SIGNALS)
    for lab in labels:
        out.update(f"obs_{lab}_{n}" for n, _, _ in OBSERVER_SIGNALS)
    return out
