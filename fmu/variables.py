"""The one table of FMU variables: names, value references, units, start values, ranges.

Both `modelDescription.xml` and the C header `model_vars.h` (value-reference macros, start
values, ranges) are generated from these tables at build time, so a value reference can never
differ between the XML and the C code.

Value references are assigned per type in table order (Real 0..N-1, Integer 0..M-1,
Boolean 0..K-1). Frames and signs: ISO 8855 (x forward, y left, z up, roll positive when the
right side goes down, yaw positive to the left), SI units, radians.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, TypedDict

VarType = Literal["Real", "Integer", "Boolean"]
Causality = Literal["parameter", "input", "output"]

INF = float("inf")


@dataclass(frozen=True)
class Var:
    """One model variable. `start` is required for parameters and inputs."""

    name: str
    type: VarType
    causality: Causality
    description: str
    unit: str = ""
    start: float | int | bool | None = None
    min: float = -INF
    max: float = INF
    internal: str = ""
    """The C model's name of this variable (its ``VR_`` macro); empty: ``name``."""
    scale: float = 1.0
    """Value at the FMI interface per value in the C model (SI): ``interface = scale x model``.
    1 for the project's FMU; other factors and signs for :data:`TRUCKSIM_STYLE`. ``start``,
    ``min`` and ``max`` are always in the model's units (the XML shows them scaled)."""


def _p(name: str, start: float, unit: str, description: str, lo: float = -INF, hi: float = INF) -> Var:
    return Var(name, "Real", "parameter", description, unit, start, lo, hi)


def _i(name: str, start: float, unit: str, description: str) -> Var:
    return Var(name, "Real", "input", description, unit, start)


def _o(name: str, unit: str, description: str) -> Var:
    return Var(name, "Real", "output", description, unit)


# --- axle table: (label, x [m], unsprung mass [kg], track [m], suspension roll stiffness
# [N m/rad], roll damping [N m s/rad], tyre vertical stiffness per side [N/m], tyre reference
# load per side [N]); tractor axles x behind the front axle, trailer axles x behind the kingpin.
AXLES: tuple[tuple[str, float, float, float, float, float, float, float], ...] = (
    ("tractor steer", 0.00, 650.0, 2.05, 0.35e6, 10.0e3, 0.9e6, 35.0e3),
    ("tractor drive 1", 3.20, 1125.0, 1.85, 0.80e6, 20.0e3, 1.8e6, 45.0e3),
    ("tractor drive 2", 4.55, 1125.0, 1.85, 0.80e6, 20.0e3, 1.8e6, 45.0e3),
    ("trailer 1", 6.19, 750.0, 2.00, 0.90e6, 25.0e3, 1.8e6, 45.0e3),
    ("trailer 2", 7.50, 750.0, 2.00, 0.90e6, 25.0e3, 1.8e6, 45.0e3),
    ("trailer 3", 8.81, 750.0, 2.00, 0.90e6, 25.0e3, 1.8e6, 45.0e3),
)
N_AXLES = len(AXLES)
N_TRACTOR_AXLES = 3


def _axle_parameters() -> list[Var]:
    out: list[Var] = []
    for k, (label, x, mu, track, kroll, croll, kt, fzref) in enumerate(AXLES, start=1):
        ref = "front axle" if k <= N_TRACTOR_AXLES else "kingpin"
        out += [
            _p(f"axle{k}_x_m", x, "m", f"axle {k} ({label}): distance behind the {ref}", 0.0, 30.0),
            _p(f"axle{k}_unsprung_mass_kg", mu, "kg", f"axle {k}: unsprung mass (axle, wheels, tyres)", 0.0, 5000.0),
            _p(f"axle{k}_track_m", track, "m", f"axle {k}: track width (centre of tyre or dual set)", 0.5, 4.0),
            _p(f"axle{k}_roll_stiffness_Nmprad", kroll, "N.m/rad", f"axle {k}: suspension roll stiffness (auxiliary + springs)", 0.0, 1e9),
            _p(f"axle{k}_roll_damping_Nmsprad", croll, "N.m.s/rad", f"axle {k}: suspension roll damping", 0.0, 1e8),
            _p(f"axle{k}_tyre_vertical_stiffness_Npm", kt, "N/m", f"axle {k}: tyre vertical stiffness per side (series with suspension)", 1e3, 1e9),
            _p(f"axle{k}_tyre_reference_load_N", fzref, "N", f"axle {k}: tyre load per side at which C_alpha = cornering_coeff * Fz", 1.0, 1e6),
            _p(f"axle{k}_cornering_coeff_prad", 5.5, "1/rad", f"axle {k}: cornering stiffness / vertical load at the reference load", 0.0, 50.0),
        ]
    return out


TRACTOR_SEMITRAILER: list[Var] = [
    # ---------------- inputs
    _i("steering_wheel_angle_rad", 0.0, "rad", "steering-wheel angle, positive to the left; road wheel = this / steering_ratio"),
    _i("target_speed_mps", 20.0, "m/s", "target forward speed of the tractor for the speed controller"),
    _i("liquid_Fx_N", 0.0, "N", "longitudinal load of the liquid ON the tank, trailer-body x axis, at the tank centre"),
    _i("liquid_Fy_N", 0.0, "N", "lateral load of the liquid ON the tank, trailer-body (rolled) y axis, at the tank centre"),
    _i("liquid_Fz_N", 0.0, "N", "vertical load of the liquid ON the tank, trailer-body (rolled) z axis, includes weight (at rest -m g)"),
    _i("liquid_Mx_Nm", 0.0, "N.m", "roll moment of the liquid ON the tank about the trailer-body x axis through the tank centre"),
    # ---------------- general parameters
    _p("gravity_mps2", 9.81, "m/s2", "gravitational acceleration", 0.0, 100.0),
    _p("internal_step_s", 1e-3, "s", "fixed RK4 step used inside doStep (last sub-step shortened if needed)", 1e-6, 1.0),
    _p("steering_ratio", 20.0, "1", "steering-wheel angle / road-wheel angle", 1.0, 100.0),
    _p("initial_speed_mps", 20.0, "m/s", "initial forward speed (both units aligned, straight)", 0.0, 60.0),
    _p("initial_x_m", 0.0, "m", "initial global x of the tractor front-axle centre"),
    _p("initial_y_m", 0.0, "m", "initial global y of the tractor front-axle centre"),
    _p("initial_yaw_rad", 0.0, "rad", "initial heading of both units"),
    _p("speed_ctrl_kp_ps", 1.0, "1/s", "speed controller proportional gain (accel per speed error)", 0.0, 100.0),
    _p("speed_ctrl_ki_ps2", 0.25, "1/s2", "speed controller integral gain", 0.0, 100.0),
    _p("speed_ctrl_max_accel_mps2", 2.0, "m/s2", "speed controller acceleration/deceleration limit", 0.0, 20.0),
    # ---------------- tractor
    _p("tractor_sprung_mass_kg", 5600.0, "kg", "tractor sprung mass", 1.0, 1e5),
    _p("tractor_sprung_cg_x_m", 1.0, "m", "tractor sprung c.g. distance behind the front axle", -5.0, 20.0),
    _p("tractor_sprung_cg_height_m", 1.10, "m", "tractor sprung c.g. height above ground at rest", 0.0, 5.0),
    _p("tractor_sprung_roll_inertia_kgm2", 3.3e3, "kg.m2", "tractor sprung roll inertia about its own c.g.", 0.0, 1e6),
    _p("tractor_yaw_inertia_kgm2", 4.0e4, "kg.m2", "whole-tractor (sprung + unsprung) yaw inertia about the tractor c.g.", 1.0, 1e7),
    _p("tractor_roll_centre_height_m", 0.65, "m", "tractor roll-axis height above ground (all tractor axles)", 0.0, 3.0),
    _p("fifth_wheel_x_m", 3.575, "m", "fifth-wheel (hitch) distance behind the front axle", 0.0, 20.0),
    _p("fifth_wheel_height_m", 1.25, "m", "fifth-wheel (hitch) height above ground", 0.0, 3.0),
    _p("hitch_roll_stiffness_Nmprad", 10.0e6, "N.m/rad", "fifth-wheel roll stiffness between the sprung masses", 0.0, 1e10),
    _p("hitch_roll_damping_Nmsprad", 30.0e3, "N.m.s/rad", "fifth-wheel roll damping between the sprung masses", 0.0, 1e9),
    # ---------------- trailer
    _p("trailer_sprung_mass_kg", 5250.0, "kg", "trailer tare sprung mass (chassis + empty tank)", 1.0, 1e5),
    _p("trailer_sprung_cg_x_m", 5.5, "m", "trailer tare sprung c.g. distance behind the kingpin", -5.0, 30.0),
    _p("trailer_sprung_cg_height_m", 1.60, "m", "trailer tare sprung c.g. height above ground at rest", 0.0, 5.0),
    _p("trailer_sprung_roll_inertia_kgm2", 5.0e3, "kg.m2", "trailer tare sprung roll inertia about its own c.g.", 0.0, 1e7),
    _p("trailer_sprung_yaw_inertia_kgm2", 6.0e4, "kg.m2", "trailer tare sprung yaw inertia about its own c.g.", 0.0, 1e8),
    _p("trailer_roll_centre_height_m", 0.80, "m", "trailer roll-axis height above ground (all trailer axles)", 0.0, 3.0),
    _p("tank_centre_height_m", 2.05, "m", "tank centre height above ground at rest", 0.0, 5.0),
    _p("tank_x_behind_kingpin_m", 5.8, "m", "tank centre distance behind the kingpin", -5.0, 30.0),
    _p("payload_mass_kg", 0.0, "kg", "rigid (frozen-liquid) payload mass, located longitudinally at the tank centre", 0.0, 1e5),
    _p("payload_cg_z_rel_tank_m", 0.0, "m", "payload c.g. height relative to the tank centre (negative = below)", -5.0, 5.0),
    _p("payload_roll_inertia_kgm2", 0.0, "kg.m2", "payload roll inertia about its own c.g.", 0.0, 1e7),
    _p("payload_yaw_inertia_kgm2", 0.0, "kg.m2", "payload yaw inertia about its own c.g.", 0.0, 1e8),
    # ---------------- tyres and unsprung
    _p("unsprung_cg_height_m", 0.50, "m", "unsprung c.g. height (wheel centre), all axles", 0.0, 2.0),
    _p("tyre_mu", 0.85, "1", "tyre-road friction coefficient (peak of the Magic Formula)", 0.01, 2.0),
    _p("tyre_shape_factor", 1.3, "1", "Magic Formula shape factor C (lateral)", 1.0, 1.99),
    _p("tyre_load_sensitivity", 0.25, "1", "eps in C_alpha = k Fz (1 - eps (Fz/Fz_ref - 1))", 0.0, 0.9),
    _p("tyre_relaxation_length_m", 0.7, "m", "lateral relaxation length", 1e-3, 10.0),
    _p("tyre_min_speed_mps", 0.5, "m/s", "speed floor used in slip angle and relaxation (standstill regularisation)", 1e-3, 10.0),
    *_axle_parameters(),
    # ---------------- outputs: global motion
    _o("front_axle_x_m", "m", "global x of the tractor front-axle centre (path-following point)"),
    _o("front_axle_y_m", "m", "global y of the tractor front-axle centre"),
    _o("tractor_x_m", "m", "global x of the tractor c.g. (ground projection, unrolled)"),
    _o("tractor_y_m", "m", "global y of the tractor c.g."),
    _o("tractor_yaw_rad", "rad", "tractor heading"),
    _o("kingpin_x_m", "m", "global x of the kingpin (trailer reference point, ground projection)"),
    _o("kingpin_y_m", "m", "global y of the kingpin"),
    _o("trailer_x_m", "m", "global x of the trailer c.g. incl. payload (ground projection, unrolled)"),
    _o("trailer_y_m", "m", "global y of the trailer c.g."),
    _o("trailer_yaw_rad", "rad", "trailer heading"),
    _o("trailer_axle_group_x_m", "m", "global x of the trailer axle-group centre"),
    _o("trailer_axle_group_y_m", "m", "global y of the trailer axle-group centre"),
    _o("articulation_rad", "rad", "tractor yaw - trailer yaw (positive: tractor turned left of trailer)"),
    _o("articulation_rate_radps", "rad/s", "time derivative of articulation_rad"),
    _o("tractor_speed_mps", "m/s", "tractor forward speed (tractor x axis)"),
    _o("tractor_lateral_velocity_mps", "m/s", "tractor lateral velocity at the front axle (tractor y axis)"),
    _o("trailer_speed_mps", "m/s", "trailer forward speed (trailer x axis)"),
    _o("trailer_lateral_velocity_mps", "m/s", "trailer lateral velocity at the kingpin ground point (trailer y axis)"),
    _o("tractor_yaw_rate_radps", "rad/s", "tractor yaw rate"),
    _o("trailer_yaw_rate_radps", "rad/s", "trailer yaw rate"),
    _o("tractor_ax_mps2", "m/s2", "tractor longitudinal acceleration at its c.g. (yaw frame)"),
    _o("tractor_ay_mps2", "m/s2", "tractor lateral acceleration at its c.g. (road-plane yaw frame)"),
    _o("trailer_ay_mps2", "m/s2", "trailer lateral acceleration at its c.g. (road-plane yaw frame)"),
    _o("road_wheel_angle_rad", "rad", "steer-axle road-wheel angle"),
    _o("drive_force_N", "N", "speed-controller force at the drive axles"),
    # ---------------- outputs: roll and tank
    _o("tractor_roll_rad", "rad", "tractor sprung roll angle (positive right side down)"),
    _o("tractor_roll_rate_radps", "rad/s", "tractor sprung roll rate"),
    _o("tractor_roll_acc_radps2", "rad/s2", "tractor sprung roll acceleration (state derivative)"),
    _o("trailer_roll_rad", "rad", "trailer sprung roll angle (positive right side down)"),
    _o("trailer_roll_rate_radps", "rad/s", "trailer sprung roll rate"),
    _o("trailer_roll_acc_radps2", "rad/s2", "trailer sprung roll acceleration (state derivative)"),
    _o("tank_ax_mps2", "m/s2", "kinematic longitudinal acceleration of the tank centre, trailer road-plane yaw frame"),
    _o("tank_ay_mps2", "m/s2", "kinematic lateral acceleration of the tank centre, trailer road-plane yaw frame (incl. roll terms)"),
    _o("tank_az_mps2", "m/s2", "kinematic vertical acceleration of the tank centre, inertial z"),
    _o("tank_specific_force_x_mps2", "m/s2", "IMU-like specific force at the tank centre, trailer-body x"),
    _o("tank_specific_force_y_mps2", "m/s2", "IMU-like specific force at the tank centre, trailer-body (rolled) y"),
    _o("tank_specific_force_z_mps2", "m/s2", "IMU-like specific force at the tank centre, trailer-body (rolled) z (+g at rest)"),
    _o("payload_Fx_N", "N", "load of the rigid payload ON the tank, trailer-body x, at the tank centre"),
    _o("payload_Fy_N", "N", "load of the rigid payload ON the tank, trailer-body y, at the tank centre (for F_liquid - F_rigid)"),
    _o("payload_Fz_N", "N", "load of the rigid payload ON the tank, trailer-body z, incl. weight (at rest -m g)"),
    _o("payload_Mx_Nm", "N.m", "roll moment of the rigid payload ON the tank about the tank centre, trailer-body x"),
    # ---------------- outputs: loads
    *[
        v
        for k in range(1, N_AXLES + 1)
        for v in (
            _o(f"Fz_axle{k}_N", "N", f"axle {k}: vertical load, left + right"),
            _o(f"Fz_axle{k}_left_N", "N", f"axle {k}: left wheel(s) vertical load"),
            _o(f"Fz_axle{k}_right_N", "N", f"axle {k}: right wheel(s) vertical load"),
            _o(f"LTR_axle{k}", "1", f"axle {k}: (Fz_right - Fz_left)/(Fz_right + Fz_left), signed, +-1 at wheel lift"),
            _o(f"Fy_axle{k}_N", "N", f"axle {k}: tyre lateral force (wheel frame, relaxed)"),
            _o(f"slip_angle_axle{k}_rad", "rad", f"axle {k}: tyre slip angle"),
        )
    ],
    _o("LTR_tractor", "1", "tractor load-transfer ratio sum(Fz_R - Fz_L)/sum(Fz), signed"),
    _o("LTR_trailer", "1", "trailer load-transfer ratio sum(Fz_R - Fz_L)/sum(Fz), signed"),
    _o("kingpin_load_N", "N", "vertical kingpin load (trailer on tractor), lever rule"),
    _o("rk4_cpu_time_s", "s", "accumulated thread CPU time spent in RK4 sub-steps (diagnostic)"),
    Var("rk4_steps", "Integer", "output", "accumulated number of RK4 sub-steps (diagnostic)"),
    Var("wheel_lift_count", "Integer", "output", "number of axle sides with zero vertical load"),
    Var("wheel_lift", "Boolean", "output", "true when any wheel has lifted off"),
    Var("speed_control_enabled", "Boolean", "parameter", "speed controller on; off = no drive force", start=True),
]

NOOP: list[Var] = [
    _i("u", 0.0, "1", "input, copied to y"),
    _p("internal_step_s", 1e-3, "s", "unused; kept for interface symmetry", 1e-6, 1.0),
    _o("y", "1", "output = u"),
    _o("rk4_cpu_time_s", "s", "always 0"),
    Var("rk4_steps", "Integer", "output", "always 0"),
]

_DEG = 180.0 / 3.141592653589793
_G0 = 9.80665
TRUCKSIM_RENAMES: dict[str, tuple[str, str, float]] = {
    "steering_wheel_angle_rad": ("StrAV_SW", "deg", _DEG),
    "target_speed_mps": ("VxTarget", "km/h", 3.6),
    "liquid_Fx_N": ("IMP_FX_TANK", "kN", 1e-3),
    "liquid_Fy_N": ("IMP_FY_TANK", "kN", 1e-3),
    "liquid_Fz_N": ("IMP_FZ_TANK", "kN", 1e-3),
    "liquid_Mx_Nm": ("IMP_MX_TANK", "kN.m", 1e-3),
    "steering_ratio": ("StrRatio", "1", 1.0),
    "initial_speed_mps": ("Vx0", "km/h", 3.6),
    "tank_centre_height_m": ("H_Tank", "mm", 1e3),
    "trailer_roll_centre_height_m": ("H_RC_2", "mm", 1e3),
    "axle2_x_m": ("X_Axle2", "mm", 1e3),
    "axle3_x_m": ("X_Axle3", "mm", 1e3),
    "payload_yaw_inertia_kgm2": ("Izz_Load", "kg.m2", 1.0),
    "front_axle_x_m": ("Xo", "m", 1.0),
    "front_axle_y_m": ("Yo", "m", 1.0),
    "tractor_yaw_rad": ("Yaw", "deg", _DEG),
    "tractor_speed_mps": ("Vx", "km/h", 3.6),
    "tank_ax_mps2": ("Ax_Tank", "g", 1.0 / _G0),
    "tank_ay_mps2": ("Ay_Tank_R", "g", -1.0 / _G0),
    "tank_az_mps2": ("Az_Tank", "g", 1.0 / _G0),
    "trailer_roll_rad": ("Roll_2", "deg", _DEG),
    "trailer_roll_rate_radps": ("AVx_2", "deg/s", _DEG),
    "trailer_roll_acc_radps2": ("AAx_2", "deg/s2", _DEG),
    "tractor_ay_mps2": ("Ay_1", "g", 1.0 / _G0),
    "trailer_ay_mps2": ("Ay_2", "g", 1.0 / _G0),
    "tractor_roll_rad": ("Roll_1", "deg", _DEG),
    "LTR_tractor": ("LTR_1", "1", 1.0),
    "LTR_trailer": ("LTR_2", "1", 1.0),
    "trailer_axle_group_x_m": ("X_Axles_2", "m", 1.0),
    "trailer_axle_group_y_m": ("Y_Axles_2", "m", 1.0),
    "wheel_lift": ("WheelLift", "", 1.0),
    "payload_mass_kg": ("M_Load", "t", 1e-3),
    "payload_cg_z_rel_tank_m": ("Z_Load", "mm", 1e3),
    "payload_roll_inertia_kgm2": ("Ixx_Load", "kg.m2", 1.0),
    "payload_Fx_N": ("FX_Load", "kN", 1e-3),
    "payload_Fy_N": ("FY_Load", "kN", 1e-3),
    "payload_Fz_N": ("FZ_Load", "kN", 1e-3),
    "payload_Mx_Nm": ("MX_Load", "kN.m", 1e-3),
}
"""Our name -> (name, unit, scale) of the same variable in :data:`TRUCKSIM_STYLE`: other names
(TruckSim-like), degrees, km/h, kN, mm, accelerations in g, and the tank's lateral acceleration
positive to the RIGHT (SAE-style): what a user's own FMU may look like. Everything else keeps its
name and unit."""


def _trucksim_style() -> list[Var]:
    out = []
    for v in TRACTOR_SEMITRAILER:
        name, unit, scale = TRUCKSIM_RENAMES.get(v.name, (v.name, v.unit, 1.0))
        out.append(Var(name, v.type, v.causality, v.description, unit if v.type == "Real" else v.unit, v.start,
                       v.min, v.max, internal=v.name, scale=scale))
    return out


TRUCKSIM_STYLE: list[Var] = _trucksim_style()
"""The project's model behind another interface (:data:`TRUCKSIM_RENAMES`), for testing the
scenario's ``vehicle.variables`` map: the same dynamics, other names, units and a sign."""

class ModelEntry(TypedDict):
    """One FMU model: its variable table, C sources (in ``fmu/src``) and description."""

    variables: list[Var]
    sources: list[str]
    description: str


MODELS: dict[str, ModelEntry] = {
    "TractorSemitrailer": {
        "variables": TRACTOR_SEMITRAILER,
        "sources": ["fmi2_glue.c", "tractor_semitrailer.c"],
        "description": "Yaw-roll tractor-semitrailer (tank combination), FMI 2.0 Co-Simulation, fixed-step RK4",
    },
    "TractorSemitrailerTS": {
        "variables": TRUCKSIM_STYLE,
        "sources": ["fmi2_glue.c", "tractor_semitrailer.c"],
        "description": "The TractorSemitrailer model behind TruckSim-like names and units (tests the variable map)",
    },
    "Noop": {
        "variables": NOOP,
        "sources": ["fmi2_glue.c", "noop.c"],
        "description": "Does nothing: measures the FMI call overhead",
    },
}


def variables(model: str) -> list[Var]:
    """Variables of `model` in table order."""
    try:
        return MODELS[model]["variables"]
    except KeyError:
        raise ValueError(f"unknown model {model!r}; known: {sorted(MODELS)}") from None


def value_references(model: str) -> dict[str, int]:
    """name -> value reference (per-type counters in table order)."""
    counters: dict[str, int] = {"Real": 0, "Integer": 0, "Boolean": 0}
    refs: dict[str, int] = {}
    for v in variables(model):
        refs[v.name] = counters[v.type]
        counters[v.type] += 1
    return refs
