"""What the coordinator needs from a vehicle FMU (roles), and how any FMU's variables provide it.

The coordinator talks in *roles*: the names and SI units of the project's own FMU
(``fmu/variables.py``). A scenario's ``vehicle.variables`` maps each role to a variable of
its FMU (TruckSim's or anyone's), with the unit conversion taken from the FMU's declared unit
(its ``<UnitDefinitions>`` BaseUnit: exponents must match the role's SI unit, ``factor`` gives
the conversion; a unit the FMU does not define is looked up in :data:`KNOWN_UNITS`, an
undeclared unit is taken as SI), an optional sign flip (axis conventions: e.g. ``sign: -1``
for a lateral acceleration positive to the right), or, for constants the coordinator only
reads once, a value::

    vehicle:
      fmu: trucksim_export.fmu
      variables:
        steering_wheel_angle_rad: StrAV_SW                  # deg in the FMU: converted
        tank_ay_mps2: {name: Ay_Tank_R, sign: -1}           # g, positive right
        tank_centre_height_m: {value: 2.05}                 # not an FMU variable: given in SI

A role that is not mapped is the FMU's variable of the role's own name, when it has one.
Roles an FMU cannot provide degrade as :attr:`Role.need` says: ``always`` is an input error
before t = 0, ``added-mass`` refuses ``coupling.mode: added-mass`` (naming ``implicit`` as the
alternative), ``metrics`` leaves the metrics and plots that use it out, ``optional``
parameters are not set.

Frames and signs of the roles: ISO 8855 (x forward, y left, z up, roll positive right side
down), as the project's FMU (README Conventions).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal

Kind = Literal["input", "output", "parameter", "constant"]
Need = Literal["always", "added-mass", "metrics", "optional"]

_DIMS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


@dataclass(frozen=True)
class Role:
    """One thing the coordinator exchanges with the vehicle FMU.

    Attributes:
        name: the role (the project's FMU variable name).
        kind: ``input`` (written every step), ``output`` (read every step), ``parameter`` (set
            before initialisation) or ``constant`` (read once after initialisation; may be a
            ``value`` in the map instead).
        unit: its SI unit (the coordinator's).
        need: when the run needs it (module docstring).
        description: what it is, frame and sign.
    """

    name: str
    kind: Kind
    unit: str
    need: Need
    description: str


def _r(name: str, kind: Kind, unit: str, need: Need, description: str) -> Role:
    return Role(name, kind, unit, need, description)


ROLES: tuple[Role, ...] = (
    _r("steering_wheel_angle_rad", "input", "rad", "always", "steering-wheel angle, + left"),
    _r("target_speed_mps", "input", "m/s", "always", "target forward speed"),
    _r("liquid_Fx_N", "input", "N", "always", "liquid load on the tank, trailer-body x, at the tank centre"),
    _r("liquid_Fy_N", "input", "N", "always", "liquid load on the tank, trailer-body y (+ left)"),
    _r("liquid_Fz_N", "input", "N", "always", "liquid load on the tank, trailer-body z (+ up), with the weight"),
    _r("liquid_Mx_Nm", "input", "N.m", "always", "liquid roll moment about the tank centre"),
    _r("initial_speed_mps", "parameter", "m/s", "always", "initial forward speed"),
    _r("payload_yaw_inertia_kgm2", "parameter", "kg.m2", "optional",
       "the liquid's yaw inertia (it turns with the tank)"),
    _r("payload_mass_kg", "parameter", "kg", "added-mass", "rigid payload mass at the tank centre"),
    _r("payload_cg_z_rel_tank_m", "parameter", "m", "added-mass", "payload c.g. height above the tank centre"),
    _r("payload_roll_inertia_kgm2", "parameter", "kg.m2", "added-mass", "payload roll inertia about its c.g."),
    _r("steering_ratio", "constant", "1", "always", "steering-wheel angle / road-wheel angle"),
    _r("tank_centre_height_m", "constant", "m", "always", "tank centre height above ground at rest"),
    _r("trailer_roll_centre_height_m", "constant", "m", "always", "trailer roll-axis height above ground"),
    _r("axle2_x_m", "constant", "m", "always", "tractor drive axle 1 behind the front axle (driver's wheelbase)"),
    _r("axle3_x_m", "constant", "m", "always", "tractor drive axle 2 behind the front axle (driver's wheelbase)"),
    _r("tank_ax_mps2", "output", "m/s2", "always", "longitudinal acceleration at the tank centre, trailer body"),
    _r("tank_ay_mps2", "output", "m/s2", "always", "lateral acceleration at the tank centre, trailer body (+ left)"),
    _r("tank_az_mps2", "output", "m/s2", "always", "vertical acceleration at the tank centre, trailer body (+ up)"),
    _r("trailer_roll_rad", "output", "rad", "always", "trailer roll angle (+ right side down)"),
    _r("trailer_roll_rate_radps", "output", "rad/s", "always", "trailer roll rate"),
    _r("trailer_roll_acc_radps2", "output", "rad/s2", "always", "trailer roll acceleration"),
    _r("front_axle_x_m", "output", "m", "always", "global x of the tractor front-axle centre (driver)"),
    _r("front_axle_y_m", "output", "m", "always", "global y of the tractor front-axle centre (driver)"),
    _r("tractor_yaw_rad", "output", "rad", "always", "tractor heading (driver)"),
    _r("tractor_speed_mps", "output", "m/s", "always", "tractor forward speed (driver)"),
    _r("payload_Fx_N", "output", "N", "added-mass", "rigid payload's load on the tank, x"),
    _r("payload_Fy_N", "output", "N", "added-mass", "rigid payload's load on the tank, y"),
    _r("payload_Fz_N", "output", "N", "added-mass", "rigid payload's load on the tank, z"),
    _r("payload_Mx_Nm", "output", "N.m", "added-mass", "rigid payload's roll moment about the tank centre"),
    _r("tractor_ay_mps2", "output", "m/s2", "metrics", "tractor lateral acceleration"),
    _r("trailer_ay_mps2", "output", "m/s2", "metrics", "trailer lateral acceleration"),
    _r("tractor_roll_rad", "output", "rad", "metrics", "tractor roll angle"),
    _r("LTR_tractor", "output", "1", "metrics", "tractor load-transfer ratio"),
    _r("LTR_trailer", "output", "1", "metrics", "trailer load-transfer ratio"),
    _r("trailer_axle_group_x_m", "output", "m", "metrics", "global x of the trailer axle group (path plot)"),
    _r("trailer_axle_group_y_m", "output", "m", "metrics", "global y of the trailer axle group (path plot)"),
    _r("wheel_lift", "output", "1", "metrics", "true while any wheel has lifted off (Boolean)"),
)
ROLE = {r.name: r for r in ROLES}

_SI: dict[str, dict[str, int]] = {
    "1": {}, "rad": {"rad": 1}, "rad/s": {"rad": 1, "s": -1}, "rad/s2": {"rad": 1, "s": -2}, "m": {"m": 1},
    "m/s": {"m": 1, "s": -1}, "m/s2": {"m": 1, "s": -2}, "N": {"kg": 1, "m": 1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2}, "kg": {"kg": 1}, "kg.m2": {"kg": 1, "m": 2},
}
"""Base-unit exponents of the roles' SI units."""

KNOWN_UNITS: dict[str, tuple[dict[str, int], float]] = {
    **{u: (d, 1.0) for u, d in _SI.items()}, "": ({}, 1.0), "-": ({}, 1.0),
    "deg": ({"rad": 1}, math.pi / 180.0), "deg/s": ({"rad": 1, "s": -1}, math.pi / 180.0),
    "deg/s2": ({"rad": 1, "s": -2}, math.pi / 180.0), "deg/s^2": ({"rad": 1, "s": -2}, math.pi / 180.0),
    "rad/s^2": ({"rad": 1, "s": -2}, 1.0), "m/s^2": ({"m": 1, "s": -2}, 1.0), "g": ({"m": 1, "s": -2}, 9.80665),
    "km/h": ({"m": 1, "s": -1}, 1.0 / 3.6), "kph": ({"m": 1, "s": -1}, 1.0 / 3.6), "mm": ({"m": 1}, 1e-3),
    "cm": ({"m": 1}, 1e-2), "km": ({"m": 1}, 1e3), "kN": ({"kg": 1, "m": 1, "s": -2}, 1e3),
    "Nm": ({"kg": 1, "m": 2, "s": -2}, 1.0), "N m": ({"kg": 1, "m": 2, "s": -2}, 1.0),
    "kN.m": ({"kg": 1, "m": 2, "s": -2}, 1e3), "kNm": ({"kg": 1, "m": 2, "s": -2}, 1e3),
    "kN m": ({"kg": 1, "m": 2, "s": -2}, 1e3), "t": ({"kg": 1}, 1e3), "kg.m^2": ({"kg": 1, "m": 2}, 1.0),
    "kg-m2": ({"kg": 1, "m": 2}, 1.0),
}
"""Unit name -> (SI base-unit exponents, factor: SI value = factor x value), for FMUs that name a
unit without defining it in ``<UnitDefinitions>``."""


@dataclass(frozen=True)
class FmuVar:
    """What the map needs of one FMU variable (from its modelDescription.xml)."""

    name: str
    type: str
    causality: str
    unit: str


@dataclass(frozen=True)
class FmuInterface:
    """An FMU's variables and unit definitions (name -> (exponents, factor, offset))."""

    variables: dict[str, FmuVar]
    units: dict[str, tuple[dict[str, int], float, float]] = field(default_factory=dict)
    can_get_set_state: bool = True
    """canGetAndSetFMUstate (``coupling.mode: implicit`` rolls the FMU back)."""

    @classmethod
    def of_model_description(cls, md: Any) -> FmuInterface:
        """From fmpy's ``read_model_description`` result."""
        units = {}
        for u in md.unitDefinitions or []:
            b = u.baseUnit
            if b is not None:
                units[u.name] = ({d: int(getattr(b, d)) for d in _DIMS if getattr(b, d)}, float(b.factor),
                                 float(b.offset))
        vs = {v.name: FmuVar(v.name, v.type, v.causality, v.unit or "") for v in md.modelVariables}
        return cls(vs, units, bool(md.coSimulation is not None and md.coSimulation.canGetAndSetFMUstate))

    @classmethod
    def builtin(cls, model: str = "TractorSemitrailer") -> FmuInterface:
        """The project's FMU, from its variable table (no build needed)."""
        from cosim.fmu.codegen import UNIT_FACTORS, UNITS
        from cosim.fmu.variables import variables

        vs = {v.name: FmuVar(v.name, v.type, v.causality, v.unit) for v in variables(model)}
        units = {u: (dict(e), UNIT_FACTORS.get(u, 1.0), 0.0) for u, (e, _) in UNITS.items()}
        return cls(vs, units)

    def listing(self, kinds: tuple[str, ...]) -> str:
        """``name [unit]`` of the variables of the given causalities, for error messages."""
        names = [f"{v.name} [{v.unit or '-'}]" for v in self.variables.values() if v.causality in kinds]
        return ", ".join(names) or "none"


@dataclass(frozen=True)
class Binding:
    """How one role is provided: an FMU variable and the factor (SI = factor x FMU value,
    sign included), or a constant SI value."""

    role: str
    fmu_name: str | None
    factor: float = 1.0
    value: float | None = None


@dataclass(frozen=True)
class RoleMap:
    """Every role's binding; roles absent from ``bound`` are not provided by this FMU."""

    bound: dict[str, Binding]

    def has(self, role: str) -> bool:
        return role in self.bound

    def missing(self, need: Need) -> list[str]:
        return [r.name for r in ROLES if r.need == need and r.name not in self.bound]


def output_roles(roles: RoleMap) -> dict[str, str]:
    """FMU output name -> the (first) output role bound to it."""
    out: dict[str, str] = {}
    for b in roles.bound.values():
        if b.fmu_name is not None and ROLE[b.role].kind == "output":
            out.setdefault(b.fmu_name, b.role)
    return out


def recorded_name(fmu_name: str, by_fmu: dict[str, str]) -> str:
    """The signal name a run records an FMU output under: its role's name when a role binds
    it, else its own (prefixed ``fmu_`` when that is some role's name)."""
    role = by_fmu.get(fmu_name)
    if role is not None:
        return role
    return f"fmu_{fmu_name}" if fmu_name in ROLE else fmu_name


def recorded_outputs(fmu: FmuInterface, roles: RoleMap) -> list[str]:
    """The names a run records this FMU's Real outputs under (``rk4_*`` diagnostics left out)."""
    by_fmu = output_roles(roles)
    return [recorded_name(v.name, by_fmu) for v in fmu.variables.values()
            if v.causality == "output" and v.type == "Real" and not v.name.startswith("rk4_")]


_CAUSALITIES: dict[Kind, tuple[str, ...]] = {
    "input": ("input",), "output": ("output",), "parameter": ("parameter", "input"),
    "constant": ("parameter", "calculatedParameter", "output", "local"),
}


def _unit_factor(unit: str, role: Role, fmu: FmuInterface) -> tuple[float | None, str]:
    """(factor, problem) converting ``unit`` to ``role.unit``."""
    want = _SI[role.unit]
    if unit in fmu.units:
        dims, factor, offset = fmu.units[unit]
        source = "its UnitDefinitions"
    elif unit in KNOWN_UNITS:
        dims, factor = KNOWN_UNITS[unit]
        offset, source = 0.0, "slosh-cosim's unit table"
    else:
        return None, (f"unit {unit!r} is neither defined in the FMU's UnitDefinitions nor known "
                      f"({', '.join(sorted(u for u in KNOWN_UNITS if u))}); give `unit:` in the map")
    if dims != want and not (role.unit == "1" and not dims):
        return None, (f"unit {unit!r} ({source}: {dims or 'dimensionless'}) is not a {role.unit} "
                      f"({want or 'dimensionless'})")
    if offset != 0.0:
        return None, f"unit {unit!r} has an offset ({offset:g}): only factors are converted"
    return factor, ""


def resolve(spec: dict[str, Any], fmu: FmuInterface) -> tuple[RoleMap, dict[str, str]]:
    """Bind every role (module docstring) for an FMU.

    Args:
        spec: the scenario's ``vehicle.variables`` (role -> FMU name, or a mapping with
            ``name``, ``unit``, ``sign``, ``value``), already checked for role names.
        fmu: the FMU's interface.

    Returns:
        The map, and the problems by role (``"role": message``); roles needed ``always`` that
        the FMU does not provide are problems, the others are just left unbound.
    """
    bound: dict[str, Binding] = {}
    problems: dict[str, str] = {}
    for role in ROLES:
        given = spec.get(role.name)
        entry: dict[str, Any] = {"name": given} if isinstance(given, str) else dict(given or {})
        if entry.get("value") is not None:
            if role.kind != "constant":
                problems[role.name] = (f"`value:` is for constants the coordinator reads once; "
                                       f"{role.name} is of kind {role.kind}")
            else:
                bound[role.name] = Binding(role.name, None, 1.0, float(entry["value"]))
            continue
        name = entry.get("name") or role.name
        v = fmu.variables.get(name)
        if v is None:
            if role.name in spec or role.need == "always":
                problems[role.name] = (f"no variable {name!r}"
                                       + ("" if role.name in spec else " (the role is not mapped)")
                                       + f"; map it to the FMU's {role.kind} [{role.unit}]: {role.description}")
            continue
        if v.causality not in _CAUSALITIES[role.kind]:
            problems[role.name] = (f"{name!r} is of causality {v.causality}; "
                                   f"the role needs {' or '.join(_CAUSALITIES[role.kind])}")
            continue
        if role.name == "wheel_lift":
            ok_types: tuple[str, ...] = ("Boolean", "Integer", "Real")
        else:
            ok_types = ("Real",) if role.kind in ("input", "output", "parameter") else ("Real", "Integer")
        if v.type not in ok_types:
            problems[role.name] = f"{name!r} is {v.type}; the role needs {' or '.join(ok_types)}"
            continue
        unit = entry.get("unit") or v.unit
        factor, why = _unit_factor(unit, role, fmu) if v.type == "Real" else (1.0, "")
        if factor is None:
            problems[role.name] = f"{name!r}: {why}"
            continue
        sign = entry.get("sign", 1)
        bound[role.name] = Binding(role.name, name, factor * sign)
    return RoleMap(bound), problems
