"""Scenario files: the YAML schema (pydantic v2), loading with file/line error messages.

Every field states its unit in its name or description. Unknown keys are errors. All problems
of a file are reported at once, each as ``FILE:LINE: field.path: what is wrong (allowed ...)``.
``slosh-cosim schema`` exports the JSON Schema for editors.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, Literal, Union

import yaml
from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Discriminator,
    Field,
    InstanceOf,
    SerializeAsAny,
    Tag,
    ValidationError,
    field_validator,
    model_validator,
)

from cosim.common.errors import ScenarioError
from cosim.common.yamlio import MAX_YAML_BYTES, compose_yaml
from cosim.contract import whole_steps
from cosim.physics.tank import EllipticalTank
from cosim.sensing.config import SensingConfig


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class LiquidSpec(_Strict):
    density_kgpm3: float = Field(1000.0, gt=0.0, le=25000.0, description="liquid density [kg/m^3]")


class TankShapeSpec(_Strict):
    """Horizontal elliptical tank (semi-axes, length) and its liquid."""

    a_m: float = Field(1.24, gt=0.0, le=10.0, description="horizontal semi-axis [m]")
    b_m: float = Field(0.90, gt=0.0, le=10.0, description="vertical semi-axis [m]")
    length_m: float = Field(11.0, gt=0.0, le=100.0, description="barrel length [m]")
    liquid: LiquidSpec = LiquidSpec()

    def tank(self) -> EllipticalTank:
        return EllipticalTank(self.a_m, self.b_m, self.length_m, self.liquid.density_kgpm3)


class TankSpec(TankShapeSpec):
    """Horizontal elliptical tank (semi-axes) and its fill."""

    fill: float = Field(0.5, gt=0.0, lt=1.0, description="fill ratio by cross-section area (0..1)")


class VariableSpec(_Strict):
    """How one role of ``vehicle.variables`` is provided (:mod:`cosim.vehicle.variable_map`)."""

    name: str | None = Field(None, min_length=1, description="the FMU's variable (default: the role's name)")
    unit: str | None = Field(None, description="the variable's unit when the FMU declares none or a wrong one")
    sign: Literal[1, -1] = Field(1, description="-1 when the FMU's axis points the other way (e.g. y right)")
    value: float | None = Field(None, description="constants only: the value in SI instead of an FMU variable")


class VehicleSpec(_Strict):
    fmu: str = Field("builtin", description="'builtin' (the project's TractorSemitrailer.fmu, built on first use) "
                                           "or a path to a .fmu relative to the scenario file")
    parameters: dict[str, float | int | bool] = Field(default_factory=dict,
                                                      description="FMU parameter overrides by the FMU's variable "
                                                                  "name, in the FMU's units")
    variables: dict[str, str | VariableSpec] = Field(
        default_factory=dict, description="role -> the FMU's variable name, or {name, unit, sign, value}: what the "
                                          "coordinator needs from another vehicle FMU (`slosh-cosim list --roles`)")

    @field_validator("variables")
    @classmethod
    def _roles(cls, v: dict[str, str | VariableSpec]) -> dict[str, str | VariableSpec]:
        from cosim.vehicle.variable_map import ROLE

        bad = sorted(set(v) - set(ROLE))
        if bad:
            raise ValueError(f"unknown role(s) {bad}; allowed: {sorted(ROLE)}")
        return v

    def variable_spec(self) -> dict[str, Any]:
        """``variables`` as plain data (role -> name or {name, unit, sign, value})."""
        return {k: (v if isinstance(v, str) else v.model_dump(exclude_none=True)) for k, v in self.variables.items()}


class FluidSpec(BaseModel):
    """Fluid backend by registered name plus its own options (validated by the backend)."""

    model_config = ConfigDict(extra="allow", frozen=True)
    backend: str = Field("dmtp", description="registered backend name (`slosh-cosim list`)")

    def options(self) -> dict[str, Any]:
        return dict(self.model_extra or {})


Shape = Literal["cosine", "quintic", "sine", "linear"]
Direction = Literal["left", "right"]


class _Speed(_Strict):
    speed_kmh: float = Field(70.0, gt=0.0, le=150.0, description="target speed [km/h]")
    speed_profile: list[tuple[float, float]] | None = Field(
        None, description="optional [[t_s, speed_kmh], ...] target speed over time (overrides speed_kmh)")

    @field_validator("speed_profile")
    @classmethod
    def _profile(cls, v: list[tuple[float, float]] | None) -> list[tuple[float, float]] | None:
        if v is not None:
            ts = [p[0] for p in v]
            if len(v) < 2 or any(b <= a for a, b in zip(ts, ts[1:], strict=False)):
                raise ValueError("needs >= 2 points with strictly increasing times")
            if any(not 0.0 < p[1] <= 150.0 for p in v):
                raise ValueError("speeds must be in (0, 150] km/h")
        return v


class _LaneChange(_Speed):
    offset_m: float = Field(3.5, gt=0.0, le=10.0, description="lateral offset of each lane change [m]")
    lead_in_m: float = Field(30.0, ge=0.0, le=2000.0, description="straight before the first change [m]")
    shape: Shape = Field("quintic", description="lateral transition: quintic (minimum jerk: curvature continuous, "
                                                "no steering jump), cosine (curvature steps at each end), sine (one "
                                                "sine period of lateral acceleration: SAE J2179) or linear")
    direction: Direction = "left"


class SLCSpec(_LaneChange):
    """Single lane change over change_length_m."""

    type: Literal["slc"] = "slc"
    change_length_m: float = Field(60.0, gt=5.0, le=500.0)


class DLCSpec(_LaneChange):
    """Double lane change: change, hold, change back (ISO 3888-style layout)."""

    type: Literal["dlc"] = "dlc"
    change_length_m: float = Field(45.0, gt=5.0, le=500.0)
    hold_length_m: float = Field(45.0, ge=0.0, le=500.0)
    return_length_m: float = Field(45.0, gt=5.0, le=500.0)


class CDLCSpec(DLCSpec):
    """Consecutive double lane change (seed Fig. 16a): two DLCs ``gap_m`` apart."""

    type: Literal["cdlc"] = "cdlc"  # type: ignore[assignment]
    gap_m: float = Field(100.0, ge=0.0, le=2000.0, description="straight between the two DLCs [m]")


class StepSteerSpec(_Speed):
    """Open-loop step steer (ISO 7401 style): ramp to a steering-wheel angle and hold."""

    type: Literal["step_steer"] = "step_steer"
    steering_wheel_deg: float = Field(60.0, ge=-720.0, le=720.0, description="final steering-wheel angle [deg], + left")
    start_s: float = Field(1.0, ge=0.0)
    ramp_s: float = Field(0.25, gt=0.0, le=10.0, description="ramp time to the final angle [s]")


class SteadyTurnSpec(_Speed):
    """Steady turn: lead-in straight, then a circle of constant radius (path follower)."""

    type: Literal["steady_turn"] = "steady_turn"
    radius_m: float = Field(100.0, ge=10.0, le=5000.0)
    lead_in_m: float = Field(30.0, ge=0.0, le=2000.0)
    turn_deg: float = Field(360.0, gt=0.0, le=3600.0)
    direction: Direction = "left"


class SineSteerSpec(_Speed):
    """Open-loop sinusoidal steering-wheel input for a number of cycles."""

    type: Literal["sine_steer"] = "sine_steer"
    amplitude_deg: float = Field(30.0, gt=0.0, le=720.0, description="steering-wheel amplitude [deg]")
    frequency_Hz: float = Field(0.5, gt=0.0, le=5.0)
    cycles: float = Field(2.0, gt=0.0, le=100.0)
    start_s: float = Field(1.0, ge=0.0)


BUILTIN_MANOEUVRES = (CDLCSpec, DLCSpec, SLCSpec, StepSteerSpec, SteadyTurnSpec, SineSteerSpec)
BUILTIN_MANOEUVRE_TYPES = frozenset(m.model_fields["type"].default for m in BUILTIN_MANOEUVRES)


class PluginManoeuvreSpec(_Speed):
    """Base of a manoeuvre from another package: subclass it with the manoeuvre's own fields
    (its ``manoeuvre:`` section, besides ``type`` and the speed) and :meth:`build`, register it
    with :func:`register_manoeuvre`, and declare the module in the package's entry points
    (``[project.entry-points."slosh_cosim.manoeuvres"] my-manoeuvre = "my_package.module"``)."""

    type: str

    def build(self) -> Any:
        """The :class:`cosim.vehicle.driver.Manoeuvre` (a reference path for the driver, or an
        open-loop steering-wheel angle [rad] over time since the start, and the speed law
        :func:`cosim.vehicle.driver.speed_law` of this section)."""
        raise NotImplementedError(f"manoeuvre {self.type!r}: build() is not implemented")


_PLUGIN_MANOEUVRES: dict[str, type[PluginManoeuvreSpec]] = {}


def register_manoeuvre(name: str) -> Callable[[type[PluginManoeuvreSpec]], type[PluginManoeuvreSpec]]:
    """Class decorator: make ``manoeuvre: {type: name, ...}`` validate into this class."""
    def deco(cls: type[PluginManoeuvreSpec]) -> type[PluginManoeuvreSpec]:
        if name in BUILTIN_MANOEUVRE_TYPES or not issubclass(cls, PluginManoeuvreSpec):
            raise ValueError(f"register_manoeuvre({name!r}): a builtin name, or {cls} is no PluginManoeuvreSpec")
        _PLUGIN_MANOEUVRES[name] = cls
        return cls
    return deco


def plugin_manoeuvres() -> dict[str, type[PluginManoeuvreSpec]]:
    """Every manoeuvre registered by an installed plugin (their packages imported)."""
    from cosim.common.plugins import load_all

    load_all("manoeuvre")
    return dict(_PLUGIN_MANOEUVRES)


def _plugin_manoeuvre(v: Any) -> Any:
    """A ``manoeuvre:`` section whose type no builtin has: validated by its plugin's class."""
    if not isinstance(v, dict):
        return v
    kind = v.get("type", "cdlc")
    if not isinstance(kind, str) or kind in BUILTIN_MANOEUVRE_TYPES:
        return v  # the builtins' validation says what is wrong with it
    from cosim.common.plugins import PluginError, load

    if kind not in _PLUGIN_MANOEUVRES:
        try:
            load("manoeuvre", kind)
        except PluginError as exc:  # a broken plugin package: an input error at manoeuvre.type
            raise ValueError(f"type: {exc}") from None
    cls = _PLUGIN_MANOEUVRES.get(kind)
    return v if cls is None else cls.model_validate(v)  # no plugin either: the builtins' error names the types


ManoeuvreSpec = Annotated[
    Union[Annotated[Union[BUILTIN_MANOEUVRES], Field(discriminator="type"), Tag("builtin")],  # type: ignore[valid-type]
          Annotated[SerializeAsAny[InstanceOf[PluginManoeuvreSpec]], Tag("plugin")]],
    Discriminator(lambda v: "plugin" if isinstance(v, PluginManoeuvreSpec) else "builtin"),
    BeforeValidator(_plugin_manoeuvre),
]
"""A builtin manoeuvre section (by its ``type``), or a plugin's (already validated by its class)."""


class DriverSpec(_Strict):
    """Preview path follower (see cosim.vehicle.driver.DriverParams)."""

    preview_time_s: float = Field(1.0, gt=0.0, le=5.0, description="feedback preview time [s]")
    min_preview_m: float = Field(6.0, gt=0.0, le=100.0, description="shortest preview distance [m]")
    gain: float = Field(1.0, gt=0.0, le=5.0, description="feedback gain [-]")
    lag_s: float = Field(0.08, ge=0.0, le=1.0, description="neuromuscular lag [s]")
    feedforward_time_s: float = Field(0.5, ge=0.0, le=3.0, description="curvature feedforward look-ahead [s]")
    understeer_gain_s2pm: float = Field(0.004, ge=0.0, le=0.1,
                                        description="extra road-wheel angle per lateral acceleration [rad s^2/m]")
    max_steering_rate_degps: float | None = Field(
        None, gt=0.0, le=3000.0, description="steering-wheel rate limit of the driver [deg/s] (None: none; "
                                             "open-loop steering manoeuvres are not limited)")


class ImplicitSpec(_Strict):
    tolerance_N: float = Field(1.0, gt=0.0, description="converged when every load residual (N, N m) is below this")
    max_iterations: int = Field(30, ge=1, le=1000)
    aitken: bool = Field(True, description="Aitken dynamic relaxation of the fixed-point iteration")
    initial_relaxation: float = Field(0.5, gt=0.0, le=1.0)


class CouplingSpec(_Strict):
    macro_step_s: float = Field(0.01, gt=0.0, le=0.1, description="coupling (macro) step [s]")
    mode: Literal["explicit", "added-mass", "implicit"] = Field(
        "added-mass", description="explicit: raw loads with one-step lag; added-mass: the FMU carries the frozen "
                                  "liquid, only the sloshing difference lags; implicit: iterate with FMU rollback")
    order: Literal["gauss-seidel", "jacobi"] = "gauss-seidel"
    fluid_every: int = Field(1, ge=1, le=1000, description="the fluid steps every k macro steps (multirate)")
    implicit: ImplicitSpec = ImplicitSpec()


OutputFormat = Literal["csv", "hdf5", "parquet"]
DEFAULT_FORMATS: tuple[OutputFormat, ...] = ("csv", "hdf5")
"""Time-series files a run writes unless ``outputs.formats`` says otherwise."""


class OutputsSpec(_Strict):
    signals: Literal["all"] | list[str] = Field("all", description="'all' or a list of signal names")
    rate_Hz: float = Field(100.0, gt=0.0, le=10000.0,
                           description="recording rate; the macro rate must be a whole multiple")
    formats: list[OutputFormat] = Field(
        default_factory=lambda: list(DEFAULT_FORMATS), min_length=1,
        description="timeseries files: csv, hdf5 (needed for frames and surfaces), parquet (needs pyarrow)")
    checkpoint_every_s: float = Field(1.0, ge=0.0, le=3600.0,
                                      description="simulated time between checkpoints written to the run "
                                                  "directory, from which an interrupted, failed or killed run "
                                                  "resumes with --resume (0: none)")
    surface_rate_Hz: float = Field(0.0, ge=0.0, le=1000.0,
                                   description="record the fluid's free-surface polyline at this rate into "
                                               "timeseries.h5 (0: none; needs hdf5): the run is then a truth "
                                               "file for slosh-cosim observe")


class ConditionSpec(_Strict):
    signal: str = Field(description="any recorded signal, e.g. tractor_speed_mps, LTR_trailer, wheel_lift")
    op: Literal[">", ">=", "<", "<=", "==", "!="]
    value: float
    abs: bool = Field(False, description="compare the absolute value of the signal")


class EventSpec(_Strict):
    name: str | None = None
    when: ConditionSpec
    do: Literal["start_manoeuvre", "stop", "mark"] = "mark"
    once: bool = True


class GateSpec(_Strict):
    """Cone gate at a distance along X from the manoeuvre start: the front axle must pass
    with its lateral position inside [y_min_m, y_max_m]."""

    name: str | None = None
    x_m: float
    y_min_m: float
    y_max_m: float

    @model_validator(mode="after")
    def _order(self) -> GateSpec:
        if self.y_max_m <= self.y_min_m:
            raise ValueError("y_max_m must be greater than y_min_m")
        return self


OBSERVER_MODEL_KINDS = ("dmtp", "linear-sp", "tp", "tpsp")
"""Model kinds an observer takes parameters for (``model_params``, ``model_params_files``): the
built-in observers read ``dmtp`` and ``linear-sp`` (the SP they run is the linearised one, and
a fitted ``sp`` file serves there); ``tp`` and ``tpsp`` are open to plugins."""


def observer_model_kinds_allowed(kind: str) -> str | None:
    """None when ``kind`` is a key of an observer's model parameters, else the keys allowed (with
    a hint for ``sp``, which observers would silently not read)."""
    if kind in OBSERVER_MODEL_KINDS:
        return None
    hint = " (the observers' SP is the linearised one: give an sp fit as linear-sp)" if kind == "sp" else ""
    return ", ".join(OBSERVER_MODEL_KINDS) + hint


def _model_kinds(value: dict[str, Any]) -> dict[str, Any]:
    for kind in value:
        allowed = observer_model_kinds_allowed(kind)
        if allowed:
            raise ValueError(f"model kind {kind!r}; allowed: {allowed}")
    return value


class ObserverRunSpec(_Strict):
    name: str = Field(description="registered observer (`slosh-cosim list`)")
    label: str | None = Field(None, description="unique label (default: name), used in signal names")
    options: dict[str, Any] = Field(default_factory=dict, description="the observer's own options")
    model_params: dict[str, dict[str, float]] = Field(default_factory=dict,
                                                      description="this observer's model parameters by kind")

    _kinds = field_validator("model_params")(_model_kinds)


class ObserverSpec(_Strict):
    """Observers run side by side on the same noisy IMU and float-board signals."""

    rate_Hz: float = Field(100.0, gt=0.0, le=10000.0, description="observer update rate; divides the macro rate")
    imu_noise_variance: float = Field(0.001, ge=0.0, le=1.0,
                                      description="white-noise variance on the IMU lateral specific force "
                                                  "[(m/s^2)^2] and roll rate [(rad/s)^2] (seed: 0.001)")
    model_params: dict[str, dict[str, float]] = Field(
        default_factory=dict, description="observers' model parameters by kind (e.g. dmtp: {c1_1ps: 0.3}); "
                                          "defaults: the geometry-based ones")
    model_params_files: dict[str, str] = Field(
        default_factory=dict, description="observers' model parameters by kind from YAML files (e.g. a fit's "
                                          "dmtp/fill_50.yaml, its params: mapping), relative to the scenario; "
                                          "model_params entries override them")
    truth_fusion: Literal["cg", "conv21", "conv22"] = Field(
        "conv22", description="how the DMTP truth's SP angle is formed for the angle error metric")
    run: list[ObserverRunSpec] = Field(min_length=1)

    _kinds = field_validator("model_params", "model_params_files")(_model_kinds)


class BoundSpec(_Strict):
    min: float | None = None
    max: float | None = None

    @model_validator(mode="after")
    def _some(self) -> BoundSpec:
        if self.min is None and self.max is None:
            raise ValueError("give min, max or both")
        return self


class Scenario(_Strict):
    """A vehicle-fluid co-simulation scenario."""

    name: str = Field(description="short name; used for the run directory")
    description: str = ""
    stop_time_s: float = Field(gt=0.0, le=3600.0, description="simulated time [s]; a whole number of macro steps")
    vehicle: VehicleSpec = VehicleSpec()
    tank: TankSpec = TankSpec()
    fluid: FluidSpec = FluidSpec()
    manoeuvre: ManoeuvreSpec = Field(default_factory=CDLCSpec)
    driver: DriverSpec = DriverSpec()
    coupling: CouplingSpec = CouplingSpec()
    outputs: OutputsSpec = OutputsSpec()
    events: list[EventSpec] = Field(default_factory=list)
    gates: list[GateSpec] = Field(default_factory=list)
    expect: dict[str, BoundSpec] = Field(default_factory=dict, description="metric bounds; a violation exits 3")
    sensing: SensingConfig | None = Field(None, description="float-board sensing chain (cosim.sensing)")
    observer: ObserverSpec | None = Field(None, description="observer stage (cosim.observers)")
    seed: int = Field(0, ge=0, description="seed of every random number in the run (sensor and IMU noise)")

    @model_validator(mode="after")
    def _whole_steps(self) -> Scenario:
        h = self.coupling.macro_step_s
        self.steps_in(self.stop_time_s, "stop_time_s", minimum=0)
        self.steps_in(self.outputs.checkpoint_every_s, "outputs.checkpoint_every_s", minimum=0)
        for where, rate in (("outputs.rate_Hz", self.outputs.rate_Hz),
                            ("sensing.rate_Hz", self.sensing.rate_Hz if self.sensing else None),
                            ("observer.rate_Hz", self.observer.rate_Hz if self.observer else None)):
            if rate is not None:
                self.steps_in(1.0 / rate, where, f"{where} {rate} must divide the macro rate {1.0 / h:g} Hz "
                                                 "a whole number of times")
        if self.observer is not None:
            from cosim.common import plugins
            from cosim.observers import BUILTIN

            names = set(BUILTIN) | _registered_observers()
            for i, r in enumerate(self.observer.run):
                # a one-off module:Class is imported when the run builds it, not when a file is checked
                known = r.name in names or r.name in plugins.names("observer")
                if not known and not plugins.OBJECT_SPEC.match(r.name):
                    raise ValueError(f"observer.run[{i}].name: got {r.name!r}; allowed: "
                                     f"{sorted(names | set(plugins.names('observer')))}, or module:Class")
        return self

    @property
    def n_steps(self) -> int:
        return int(round(self.stop_time_s / self.coupling.macro_step_s))

    def steps_in(self, period_s: float, where: str, message: str | None = None, minimum: int = 1) -> int:
        """Whole number of macro steps in ``period_s`` (the one rate check of every stage);
        ValueError naming ``where`` when it is not whole or below ``minimum``."""
        h = self.coupling.macro_step_s
        k = whole_steps(h, period_s, minimum)
        if k is None:
            raise ValueError(message or f"{where} {period_s} must be a whole number of macro steps "
                                        f"(coupling.macro_step_s = {h})")
        return k


# --- loading with line numbers ----------------------------------------------------------


def _line_map(node: yaml.Node, path: tuple = (), out: dict | None = None) -> dict[tuple, int]:
    out = {} if out is None else out
    out.setdefault(path, node.start_mark.line + 1)
    if isinstance(node, yaml.MappingNode):
        for k, v in node.value:
            key = k.value
            out[path + (key,)] = k.start_mark.line + 1
            _line_map(v, path + (key,), out)
            out[path + (key,)] = k.start_mark.line + 1
    elif isinstance(node, yaml.SequenceNode):
        for i, v in enumerate(node.value):
            _line_map(v, path + (i,), out)
    return out


def _fields_of(model: Any) -> dict[str, Any] | None:
    if dataclasses.is_dataclass(model):
        return {f.name: f for f in dataclasses.fields(model)}
    return getattr(model, "model_fields", None)


def _is_model(t: Any) -> bool:
    return isinstance(t, type) and (issubclass(t, BaseModel) or dataclasses.is_dataclass(t))


def _allowed_keys(loc: tuple, root: Any = None) -> list[str] | None:
    """Field names allowed at the mapping that contains ``loc[-1]`` (for unknown-key errors) in
    files of schema ``root`` (default: :class:`Scenario`)."""
    model: Any = Scenario if root is None else root
    for part in loc[:-1]:
        if isinstance(part, int) or part in ("builtin", "plugin"):  # a list index, the manoeuvre union's tags
            continue
        fields = _fields_of(model)
        if fields is None:
            return None
        if part not in fields:
            # a discriminated-union tag: pick the member with that type
            members = {m.model_fields["type"].default: m for m in BUILTIN_MANOEUVRES}
            if part in members:
                model = members[part]
                continue
            return None
        ann = fields[part].annotation
        cands = [c for c in getattr(ann, "__args__", ()) + (ann,) if _is_model(c)]
        if not cands:
            inner = [a for a in getattr(ann, "__args__", ()) for a in getattr(a, "__args__", (a,)) if _is_model(a)]
            if not inner:
                return None
            cands = inner
        model = cands[0]
    fields = _fields_of(model)
    return sorted(fields) if fields else None


_TYPE_TAGS = {"float", "int", "bool", "str", "list", "dict", "tuple", "none", "literal['all']", "list[str]",
              "function-after", "function-before", "function-wrap", "builtin", "plugin"}


_FIELD = re.compile(r"^([A-Za-z_]\w*(?:\[\d+\])?(?:\.[A-Za-z_][\w-]*(?:\[\d+\])?)*)(?=[: ])")


def _named_field(msg: str) -> tuple[tuple, str] | None:
    """(key path, dotted name) of the field a validator message starts with
    (``observer.run[0].name: ...``), the longest prefix of it that is a key path."""
    m = _FIELD.match(msg)
    if m is None:
        return None
    path: list[Any] = []
    for part in m.group(1).split("."):
        name, _, idx = part.partition("[")
        path.append(name)
        if idx:
            path.append(int(idx.rstrip("]")))
    return tuple(path), m.group(1)


Problem = tuple[int | None, str, str]
"""(line or None, field, reason) of one problem found before t = 0."""


def _problems_from(exc: ValidationError, lines: dict[tuple, int], prefix: tuple = (), root: Any = None
                   ) -> list[Problem]:
    """(line, field path, message) for each pydantic error, union members folded together
    (``root``: the file's schema, default :class:`Scenario`)."""
    out: list[Problem] = []
    merged: dict[tuple[int | None, str], int] = {}
    for err in exc.errors():
        loc = prefix + tuple(err["loc"])
        if err["type"] == "union_tag_invalid":
            loc = loc + ("type",)
        path: tuple = ()
        shown: list[str] = []
        for i, part in enumerate(loc):
            if path + (part,) in lines:
                path = path + (part,)
                shown.append(str(part))
            elif isinstance(part, str) and part.lower() in _TYPE_TAGS:
                continue  # a union member or validator name, not a field
            elif i == len(loc) - 1 or not isinstance(part, str):
                shown.append(str(part))
            # else: a discriminated-union tag (e.g. 'cdlc'): not in the file, skip it
        line = lines.get(path)
        msg = err["msg"]
        if err["type"] == "value_error":  # a validator's own message: it names the field itself
            msg = msg.removeprefix("Value error, ")
            named = _named_field(msg) if not path else None
            if named is not None:  # at its line when the file has it (a default field has none)
                line, shown = lines.get(named[0]), [str(p) for p in named[0]]
                msg = msg[len(named[1]):].lstrip(": ")
        if err["type"] in ("extra_forbidden", "unexpected_keyword_argument"):
            allowed = _allowed_keys(loc, root)
            msg = "unknown key" + (f"; allowed: {', '.join(allowed)}" if allowed else "")
        elif err["type"] == "missing":
            msg = "required field is missing"
        elif "input" in err and not isinstance(err["input"], (dict, list)):
            msg += f" (got {err['input']!r})"
        key = (line, ".".join(shown) or "(top level)")
        if key in merged:  # the same field failed several union members: one line, all reasons
            i = merged[key]
            out[i] = (out[i][0], out[i][1], out[i][2] + "; or " + msg)
            continue
        merged[key] = len(out)
        out.append((line, key[1], msg))
    return out


def validation_messages(exc: ValidationError, root: Any = None) -> list[str]:
    """``field: reason`` of each problem of a document validated outside a file (no lines),
    e.g. a scenario built in code; ``root`` as for the file's checks."""
    return [msg if field == "(top level)" else f"{field}: {msg}" for _, field, msg in _problems_from(exc, {}, (), root)]


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file; raises :class:`ScenarioError` listing every problem."""
    p = Path(path)
    return parse_scenario(read_text_file(p, ScenarioError), str(p), p.resolve().parent)


def read_text_file(p: Path, error: type[ScenarioError]) -> str:
    """The UTF-8 text of file ``p`` (within :data:`cosim.common.yamlio.MAX_YAML_BYTES`), or ``error``
    naming the file: missing, a directory, unreadable, too large or not text."""
    if p.is_dir():
        raise error(str(p), [(None, "(file)", "is a directory, not a scenario file")])
    if not p.is_file():
        raise error(str(p), [(None, "(file)", "no such file")])
    try:
        if p.stat().st_size > MAX_YAML_BYTES:
            raise error(str(p), [(None, "(file)", f"larger than {MAX_YAML_BYTES} bytes: not a scenario")])
        raw = p.read_bytes()
    except OSError as exc:
        raise error(str(p), [(None, "(file)", f"cannot be read ({exc.strerror or exc})")]) from None
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(str(p), [(None, "(file)", f"not UTF-8 text (byte {exc.start})")]) from None


def read_yaml_mapping(text: str, file: str, error: type[ScenarioError], what: str
                      ) -> tuple[dict[str, Any], dict[tuple, int]]:
    """(data, line of each key path) of YAML ``text`` that must be a mapping; otherwise raises
    ``error(file, problems)`` (``what`` says what the mapping should hold)."""
    try:
        data, node = compose_yaml(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        # the problem only: PyYAML's own message quotes the offending line (a file's content
        # must never be echoed: scenario files may be submitted to the service by path)
        why = getattr(exc, "reason", None) or " ".join(
            x for x in (getattr(exc, "context", None), getattr(exc, "problem", None)) if x) or type(exc).__name__
        raise error(file, [(mark.line + 1 if mark else None, "(yaml)", why)]) from None
    if not isinstance(data, dict):
        raise error(file, [(1, "(top level)", what)])
    return data, (_line_map(node) if node is not None else {})


def parse_scenario(text: str, file: str = "<string>", base_dir: Path | None = None) -> Scenario:
    """Validate scenario YAML text (``file`` names it in messages). With ``base_dir`` (where
    its relative paths resolve) the parameter files it names are checked too: they exist, are
    YAML mappings, and hold parameters of the right kind fitted at the scenario's fill."""
    data, lines = read_yaml_mapping(text, file, ScenarioError,
                                    "a scenario is a mapping of sections (name, stop_time_s, ...)")
    problems: list[Problem] = []
    sc = None
    try:
        sc = Scenario.model_validate(data)
    except ValidationError as exc:
        problems += _problems_from(exc, lines)
    fluid = data.get("fluid", {})
    if isinstance(fluid, dict):
        problems += _backend_problems(fluid, lines)
    if sc is not None and not problems:
        problems += _name_problems(sc, lines)
    if sc is not None and "parquet" in sc.outputs.formats:
        import importlib.util

        if importlib.util.find_spec("pyarrow") is None:
            problems.append((lines.get(("outputs", "formats")), "outputs.formats",
                             "parquet needs pyarrow: pip install 'slosh-cosim[parquet]'"))
    if sc is not None and base_dir is not None and not problems:
        problems += _params_file_problems(sc, lines, base_dir)
    if sc is not None and not problems:
        problems += _stage_problems(sc, lines, base_dir)
    # a user's FMU is read only with base_dir (the service checks its paths before that)
    if sc is not None and not problems and ((sc.vehicle.fmu != "builtin" and base_dir is not None)
                                            or (sc.vehicle.fmu == "builtin" and sc.vehicle.variables)):
        problems += _vehicle_problems(sc, lines, base_dir)
    if problems or sc is None:
        raise ScenarioError(file, problems)
    return sc


def _name_problems(sc: Scenario, lines: dict[tuple, int], vehicle_outputs: list[str] | None = None,
                   metrics_too: bool = True) -> list[Problem]:
    """``expect`` metrics and event signals this scenario's run cannot produce (misspelt, or
    of a stage the scenario does not have), with the closest names; ``vehicle_outputs`` as
    :func:`cosim.config.signals.signal_names` takes them (a user's FMU, read)."""
    import difflib

    from cosim.config.signals import metric_names, signal_names

    def unknown(what: str, name: str, known: set[str]) -> str:
        close = difflib.get_close_matches(name, sorted(known), n=3, cutoff=0.6)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        return f"{name!r} is not a {what} of this scenario's run{hint}"

    out: list[Problem] = []
    metrics = metric_names(sc)
    for name in (sc.expect if metrics_too else ()):
        if name not in metrics:
            out.append((lines.get(("expect", name)), f"expect.{name}",
                        unknown("metric", name, metrics) + " (a run lists its metrics in metrics.json)"))
    signals = signal_names(sc, vehicle_outputs)
    for i, ev in enumerate(sc.events):
        s = ev.when.signal
        if signals is not None and s not in signals and not s.startswith("fluid_"):
            out.append((lines.get(("events", i, "when", "signal")), f"events.{i}.when.signal",
                        unknown("signal", s, signals) + " (a run's signals are the timeseries.csv columns)"))
    return out


_PENDULUM_BACKENDS = ("sp", "linear-sp", "tp", "dmtp", "tpsp")


def _stage_problems(sc: Scenario, lines: dict[tuple, int], base_dir: Path | None) -> list[Problem]:
    """What the run's stages would refuse when built, found now: the fluid backend's options and
    capabilities, pendulum parameter overrides (``fluid.params`` and the file's,
    ``observer.model_params``, per-observer ``model_params``: unknown names, ranges, geometry)
    and each observer's ``options``."""
    return (_fluid_problems(sc, lines) + _override_problems(sc, lines, base_dir)
            + _observer_option_problems(sc, lines))


def _fluid_problems(sc: Scenario, lines: dict[tuple, int]) -> list[Problem]:
    """Backend options that must agree with the step or the tank, and capabilities the scenario
    needs of the backend (a free surface, checkpoints)."""
    from cosim.adapters.registry import capabilities, options_model
    from cosim.contract import Capability, ScenarioCheckedOptions

    out: list[Problem] = []
    options = options_model(sc.fluid.backend).model_validate(sc.fluid.model_extra or {})
    if isinstance(options, ScenarioCheckedOptions):
        for name, reason in options.scenario_problems(sc.tank.tank(), sc.tank.fill, sc.coupling.macro_step_s):
            out.append((lines.get(("fluid", name), lines.get(("fluid",))), f"fluid.{name}", reason))
    caps = capabilities(sc.fluid.backend)
    if caps is not None:
        needs = [(sc.sensing is not None, ("sensing",), "sensing", Capability.SURFACE,
                  "a free surface for the float board"),
                 (bool(sc.outputs.surface_rate_Hz), ("outputs", "surface_rate_Hz"), "outputs.surface_rate_Hz",
                  Capability.SURFACE, "a free surface to record"),
                 (sc.coupling.mode == "implicit", ("coupling", "mode"), "coupling.mode", Capability.CHECKPOINT,
                  "checkpoint / restore for the implicit iteration")]
        for wanted, key, field, cap, what in needs:
            if wanted and cap not in caps:
                out.append((lines.get(key), field, f"fluid backend {sc.fluid.backend!r} gives no {what}"))
    return out


def _override_problems(sc: Scenario, lines: dict[tuple, int], base_dir: Path | None) -> list[Problem]:
    """Pendulum parameter overrides of the fluid (with its parameter file's) and the observers:
    unknown names, ranges, the tank's geometry."""
    from cosim.common.errors import ParameterError

    out: list[Problem] = []
    tank, fill = sc.tank.tank(), sc.tank.fill

    def params(kind: str, given: dict[str, Any], key: tuple, where: str) -> None:
        if not given:
            return
        from cosim.pendulum.defaults import check_overrides

        try:
            check_overrides(kind, given, tank, fill, where + ".")
        except ParameterError as exc:
            name = exc.field.rsplit(".", 1)[-1]
            field = ".".join(str(k) for k in key + (name,))
            out.append((lines.get(key + (name,), lines.get(key)), field, f"got {exc.value!r}; allowed: {exc.allowed}"))

    extra = sc.fluid.model_extra or {}
    if sc.fluid.backend in _PENDULUM_BACKENDS:
        given = dict(extra.get("params") or {})
        if isinstance(extra.get("params_file"), str) and base_dir is not None:
            from cosim.pendulum.params_file import ParamsFileError, read_params_file

            try:
                given = {**read_params_file((base_dir / extra["params_file"]).resolve(), "fluid.params_file",
                                            sc.fluid.backend, sc.tank.fill), **given}
            except ParamsFileError:
                pass  # reported by _params_file_problems
        params(sc.fluid.backend, given, ("fluid", "params"), "fluid.params")
    if sc.observer is not None:
        for kind, values in sc.observer.model_params.items():
            params(kind, values, ("observer", "model_params", kind), "observer.model_params")
        for i, r in enumerate(sc.observer.run):
            for kind, values in r.model_params.items():
                params(kind, values, ("observer", "run", i, "model_params", kind), f"observer.run.{i}.model_params")
    return out


def _observer_option_problems(sc: Scenario, lines: dict[tuple, int]) -> list[Problem]:
    """Each observer's ``options`` checked against its options model."""
    from cosim.common.errors import ParameterError

    out: list[Problem] = []
    for i, r in enumerate(sc.observer.run if sc.observer is not None else ()):
        if r.options:
            from cosim.observers.base import check_options

            try:
                check_options(r.name, r.options, f"observer.run.{i}.options")
            except ParameterError as exc:
                path = tuple(int(p) if p.isdigit() else p for p in exc.field.split("."))
                line = next((lines[path[:n]] for n in range(len(path), 0, -1) if path[:n] in lines), None)
                out.append((line, exc.field, f"got {exc.value!r}; allowed: {exc.allowed}"))
    return out


def vehicle_interface(sc: Scenario, base_dir: Path | None) -> tuple[Any, str]:
    """(:class:`cosim.vehicle.variable_map.FmuInterface`, the FMU as the scenario names it) of the
    scenario's vehicle; raises ValueError with the reason when the FMU cannot be read."""
    from cosim.vehicle.variable_map import FmuInterface

    if sc.vehicle.fmu == "builtin":
        return FmuInterface.builtin(), "the builtin FMU"
    path = (base_dir or Path.cwd()) / sc.vehicle.fmu
    if not path.is_file():
        raise ValueError(f"{path}: no such file")
    from fmpy import read_model_description

    try:
        md = read_model_description(str(path))
    except Exception as exc:  # fmpy raises plain exceptions on unreadable archives and bad XML
        raise ValueError(f"{path}: not a readable FMU ({exc})") from None
    if md.coSimulation is None:
        raise ValueError(f"{path}: has no co-simulation interface")
    return FmuInterface.of_model_description(md), path.name


def _vehicle_problems(sc: Scenario, lines: dict[tuple, int], base_dir: Path | None) -> list[Problem]:
    """The vehicle FMU checked against what the run needs of it (:mod:`cosim.vehicle.variable_map`):
    every role bound with a convertible unit, the payload roles when coupling is added-mass,
    the parameter overrides known to the FMU."""
    from cosim.vehicle.variable_map import recorded_outputs, resolve

    try:
        fmu, label = vehicle_interface(sc, base_dir)
    except ValueError as exc:
        return [(lines.get(("vehicle", "fmu")), "vehicle.fmu", str(exc))]
    roles, why = resolve(sc.vehicle.variable_spec(), fmu)
    fmu_line = lines.get(("vehicle", "fmu"), lines.get(("vehicle",)))
    out = [(lines.get(("vehicle", "variables", r), fmu_line), f"vehicle.variables.{r}", f"{label}: {msg}")
           for r, msg in why.items()]
    if any(msg.startswith("no variable") for msg in why.values()):
        out.append((fmu_line, "vehicle.fmu", f"{label} has inputs: {fmu.listing(('input',))}; outputs: "
                                             f"{fmu.listing(('output',))}; parameters: {fmu.listing(('parameter',))}"))
    if sc.coupling.mode == "added-mass" and roles.missing("added-mass"):
        out.append((lines.get(("coupling", "mode")), "coupling.mode",
                    f"added-mass needs the rigid-payload parameters and outputs, which {label} does not give "
                    f"({', '.join(roles.missing('added-mass'))}): map them in vehicle.variables, or use "
                    "coupling.mode: implicit (iterates each step with FMU rollback)"))
    if sc.coupling.mode == "implicit" and not fmu.can_get_set_state:
        out.append((lines.get(("coupling", "mode")), "coupling.mode",
                    f"implicit rolls the FMU back each step, and {label} cannot get/set its state "
                    "(canGetAndSetFMUstate): use added-mass or explicit"))
    for name in sc.vehicle.parameters:
        v = fmu.variables.get(name)
        if v is None or v.causality not in ("parameter", "input"):
            out.append((lines.get(("vehicle", "parameters", name)), f"vehicle.parameters.{name}",
                        f"{label} has no parameter {name!r}; its parameters: {fmu.listing(('parameter',))}"))
    if sc.vehicle.fmu != "builtin" and not why:  # event signals: now that the FMU's outputs are known
        out += _name_problems(sc, lines, recorded_outputs(fmu, roles), metrics_too=False)
    for i, ev in enumerate(sc.events):
        if ev.when.signal == "wheel_lift" and not roles.has("wheel_lift"):
            out.append((lines.get(("events", i, "when", "signal")), f"events.{i}.when.signal",
                        f"{label} gives no wheel lift: the event would never fire (map the role wheel_lift in "
                        "vehicle.variables)"))
    return out


def _params_file_problems(sc: Scenario, lines: dict[tuple, int], base_dir: Path) -> list[Problem]:
    """The parameter files a scenario names (``fluid.params_file``, ``observer.model_params_files``)
    checked before t = 0: present, a mapping, of the kind they are given for, fitted at the
    scenario's fill (when the file says). One rule for the fluid and the observers."""
    from cosim.pendulum.params_file import ParamsFileError, read_params_file

    wanted: list[tuple[tuple, str, str]] = []  # (key path, file, kind)
    extra = sc.fluid.model_extra or {}
    if isinstance(extra.get("params_file"), str):
        wanted.append((("fluid", "params_file"), extra["params_file"], sc.fluid.backend))
    if sc.observer is not None:
        for kind, name in (sc.observer.model_params_files or {}).items():
            wanted.append((("observer", "model_params_files", kind), name, kind))
    out: list[Problem] = []
    for key, name, kind in wanted:
        where = ".".join(key)
        try:
            read_params_file((base_dir / name).resolve(), where, kind, sc.tank.fill)
        except ParamsFileError as exc:
            out.append((lines.get(key), where, exc.reason))
    return out


def _registered_observers() -> set[str]:
    """Observer names registered beyond the built-in ones (only if the observer stack is loaded)."""
    import sys

    base = sys.modules.get("cosim.observers.base")
    return set(base.available()) if base is not None else set()


def _backend_problems(fluid: dict[str, Any], lines: dict[tuple, int]) -> list[Problem]:
    """Problems in the backend name or in the backend's own options."""
    from cosim.adapters.registry import options_model

    name = fluid.get("backend", FluidSpec.model_fields["backend"].default)
    try:
        model = options_model(str(name))
    except ValueError as exc:
        return [(lines.get(("fluid", "backend")), "fluid.backend", str(exc).split(": ", 1)[1])]
    options = {k: v for k, v in fluid.items() if k != "backend"}
    try:
        model.model_validate(options)
    except ValidationError as exc:
        out = []
        for line, loc, msg in _problems_from(exc, lines, prefix=("fluid",)):
            if msg.startswith("unknown key"):
                msg = f"unknown key; allowed for backend {name!r}: backend, {', '.join(sorted(model.model_fields))}"
            out.append((line, loc, msg))
        return out
    return []


def json_schema() -> dict[str, Any]:
    """JSON Schema of scenario files (for editor completion and checking). The ``fluid``
    section is one variant per registered backend (plugins included): ``backend`` and that
    backend's own options, nothing else."""
    schema = Scenario.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "slosh-cosim scenario"
    schema["$defs"]["FluidSpec"] = _fluid_schema(schema["$defs"])
    schema["properties"]["manoeuvre"] = _manoeuvre_schema(schema["$defs"], schema["properties"]["manoeuvre"])
    return schema


def _manoeuvre_schema(defs: dict[str, Any], generated: dict[str, Any]) -> dict[str, Any]:
    """``manoeuvre``: one variant per builtin type and per installed plugin's, by ``type``."""
    defs.pop("PluginManoeuvreSpec", None)
    variants = [{"$ref": f"#/$defs/{m.__name__}"} for m in BUILTIN_MANOEUVRES]
    for name, cls in sorted(plugin_manoeuvres().items()):
        key = f"manoeuvre_{name}"
        sub = cls.model_json_schema(ref_template="#/$defs/" + key + "_{model}")
        for k, v in sub.pop("$defs", {}).items():
            defs[f"{key}_{k}"] = v
        sub["properties"]["type"] = {"const": name, "description": "manoeuvre plugin (`slosh-cosim list`)"}
        sub["required"] = sorted(set(sub.get("required", [])) | {"type"})
        defs[key] = sub
        variants.append({"$ref": f"#/$defs/{key}"})
    out = {"title": "Manoeuvre", "description": "a builtin manoeuvre or a plugin's, by type", "oneOf": variants}
    if "default" in generated:
        out["default"] = generated["default"]
    return out


def _fluid_schema(defs: dict[str, Any]) -> dict[str, Any]:
    from cosim.adapters.registry import available, options_model

    default = FluidSpec.model_fields["backend"].default
    variants = []
    for name, description in available().items():
        prefix = f"fluid_{name}_"
        opt = options_model(name).model_json_schema(ref_template="#/$defs/" + prefix + "{model}")
        for k, v in opt.pop("$defs", {}).items():
            defs[prefix + k] = v
        variant: dict[str, Any] = {
            "title": f"fluid backend {name}", "description": description, "type": "object",
            "properties": {"backend": {"const": name, "description": "registered backend name (`slosh-cosim list`)"},
                           **opt.get("properties", {})},
            "additionalProperties": False}
        if name != default:
            variant["required"] = ["backend"]
        variants.append(variant)
    return {"title": "FluidSpec", "description": FluidSpec.__doc__, "oneOf": variants}


def dump_scenario(sc: Scenario) -> str:
    """The resolved scenario (all defaults filled in) as YAML."""
    return yaml.safe_dump(sc.model_dump(mode="json"), sort_keys=False)



