"""Dataset spec files: which excitations, at which fills, through which fluid backend.

A dataset spec (YAML)::

    name: no1_step
    description: lateral step excitation (the seed's dataset No.1)
    tank: {a_m: 1.24, b_m: 0.90, length_m: 11.0}      # no fill here: fills are an axis
    fills: [0.25, 0.40, 0.50, 0.60, 0.75, 0.90]
    rate_Hz: 50                 # one sample (and one fluid macro step) every 1/rate_Hz s
    excitation:
      - {type: step, amplitudes_mps2: [1, 2, 3, 4, 5], duration_s: 10}
      - {type: sine, amplitudes_mps2: [1, 2], periods_s: [10, 2], duration_s: 10, min_periods: 2}
    fluid: {backend: openfoam, cell_size_m: 0.04}   # any registered backend and its options
    surface_rate_Hz: 0          # > 0: also record the free-surface polyline at this rate

Step and sine excitation is lateral tank acceleration a_y(t) [m/s^2] (tank axes, +y left), no
vertical acceleration and no roll. A step holds ``a_y = A`` from the first sample on (a linear
ramp over the first sample interval, which is what the fluid sees); a sine is
``a_y = A sin(2 pi t / T)``. A sine case lasts ``max(duration_s, min_periods * T)``.

``{type: scenario, scenario: ../scenarios/slc.yaml}`` imposes the tank kinematics of a vehicle
run (all five components of ``u``: lateral, vertical, roll angle, rate and acceleration; see
:func:`scenario_kinematics`): the scenario runs with its own fluid backend and the dataset's
tank at each fill, and the fluid of the dataset is driven one way with the tank motion it
produced (one-way truth runs for the observers, ``slosh-cosim observe``).

Every case is named ``f{fill %}_step_a{A}``, ``f{fill %}_sine_a{A}_T{T}`` or
``f{fill %}_{label}`` (scenario cases; label: ``name`` or the scenario's name).
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from cosim.config.scenario import (
    FluidSpec,
    ScenarioError,
    TankShapeSpec,
    _backend_problems,
    _problems_from,
    read_yaml_mapping,
)


class DatasetSpecError(ScenarioError):
    """Problems in a dataset spec file (``file:line: field: message`` per problem)."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class StepExcitation(_Strict):
    """Lateral acceleration steps a_y = A [m/s^2] from t = 0 on."""

    type: Literal["step"] = "step"
    amplitudes_mps2: list[float] = Field(min_length=1, description="step heights A [m/s^2], |A| <= 20")
    duration_s: float = Field(10.0, gt=0.0, le=600.0, description="simulated time per case [s]")

    @field_validator("amplitudes_mps2")
    @classmethod
    def _amps(cls, v: list[float]) -> list[float]:
        for a in v:
            if not (0.0 < abs(a) <= 20.0):
                raise ValueError(f"amplitude {a} m/s^2 outside 0 < |A| <= 20")
        return v


class SineExcitation(_Strict):
    """Lateral acceleration a_y = A sin(2 pi t / T)."""

    type: Literal["sine"] = "sine"
    amplitudes_mps2: list[float] = Field(min_length=1, description="amplitudes A [m/s^2], |A| <= 20")
    periods_s: list[float] = Field(min_length=1, description="periods T [s], 0.2 <= T <= 100")
    duration_s: float = Field(10.0, gt=0.0, le=600.0, description="shortest simulated time per case [s]")
    min_periods: float = Field(2.0, ge=0.0, le=100.0, description="simulate at least this many periods")

    @field_validator("amplitudes_mps2")
    @classmethod
    def _amps(cls, v: list[float]) -> list[float]:
        return StepExcitation._amps(v)

    @field_validator("periods_s")
    @classmethod
    def _periods(cls, v: list[float]) -> list[float]:
        for T in v:
            if not 0.2 <= T <= 100.0:
                raise ValueError(f"period {T} s outside 0.2 <= T <= 100")
        return v


class ScenarioExcitation(_Strict):
    """The tank kinematics of a vehicle run of a scenario file (path relative to the spec)."""

    type: Literal["scenario"] = "scenario"
    scenario: str = Field(min_length=1, description="scenario YAML, relative to the dataset spec")
    name: str | None = Field(None, min_length=1, max_length=60, pattern=r"^[A-Za-z0-9_-]+$",
                             description="case label; default: the scenario's name")


Excitation = Annotated[StepExcitation | SineExcitation | ScenarioExcitation, Field(discriminator="type")]


class DatasetSpec(_Strict):
    """The dataset spec file's schema (unknown keys are errors)."""

    name: str = Field(min_length=1, max_length=100, pattern=r"^[A-Za-z0-9_.-]+$")
    description: str = ""
    tank: TankShapeSpec = TankShapeSpec()
    fills: list[float] = Field(min_length=1, description="area fill ratios, each in (0, 1)")
    rate_Hz: float = Field(50.0, ge=1.0, le=10000.0, description="sample rate = fluid macro-step rate [Hz]")
    excitation: list[Excitation] = Field(min_length=1)
    fluid: FluidSpec = FluidSpec(backend="openfoam")
    surface_rate_Hz: float = Field(0.0, ge=0.0, le=1000.0,
                                   description="record the free-surface polyline at this rate [Hz] (0: none); "
                                               "must divide rate_Hz a whole number of times")

    @field_validator("fluid", mode="before")
    @classmethod
    def _openfoam_by_default(cls, v: Any) -> Any:
        return {"backend": "openfoam", **v} if isinstance(v, dict) and "backend" not in v else v

    @field_validator("fills")
    @classmethod
    def _fills(cls, v: list[float]) -> list[float]:
        for f in v:
            if not 0.0 < f < 1.0:
                raise ValueError(f"fill {f} outside 0 < fill < 1")
        if len(set(v)) != len(v):
            raise ValueError("fills repeat")
        return v


@dataclass(frozen=True)
class CaseDef:
    """One excitation case of a dataset.

    Attributes:
        name: unique case name (``f50_step_a3``, ``f50_sine_a3_T6``, ``f50_slc``).
        fill: area fill ratio; kind: ``step``, ``sine`` or ``scenario``.
        amplitude_mps2: A [m/s^2]; period_s: T [s] (0 for steps and scenarios).
        duration_s: simulated time [s]; rate_Hz: samples per second.
        scenario: scenario cases: the scenario file (absolute path); "" otherwise.
        scenario_sha: scenario cases: SHA-256 (16 hex) of the scenario file's text.
    """

    name: str
    fill: float
    kind: str
    amplitude_mps2: float
    period_s: float
    duration_s: float
    rate_Hz: float
    scenario: str = ""
    scenario_sha: str = ""
    tank: TankShapeSpec | None = None

    @property
    def n_samples(self) -> int:
        """Samples including t = 0."""
        return round(self.duration_s * self.rate_Hz) + 1

    def times(self) -> np.ndarray:
        """Sample times [s]."""
        return np.arange(self.n_samples) / self.rate_Hz

    def lateral_acceleration(self) -> np.ndarray:
        """a_y [m/s^2] at the sample times (linear in between is what the fluid is given)."""
        t = self.times()
        if self.kind == "step":
            a = np.full(t.shape, self.amplitude_mps2)
            a[0] = 0.0
            return a
        return self.amplitude_mps2 * np.sin(2.0 * math.pi * t / self.period_s)

    def kinematics(self) -> np.ndarray:
        """Tank kinematics u = [Y'', Z'', phi, phi', phi''] (n_samples, 5) at the sample times
        (scenario cases: the vehicle run, :func:`scenario_kinematics`)."""
        if self.kind == "scenario":
            assert self.tank is not None
            u = scenario_kinematics(Path(self.scenario), self.tank, self.fill, self.rate_Hz)
            if u.shape[0] != self.n_samples:
                raise ValueError(f"case {self.name}: the vehicle run of {self.scenario} gave {u.shape[0]} samples, "
                                 f"expected {self.n_samples} (did a stop event end it early?)")
            return u
        u = np.zeros((self.n_samples, 5))
        u[:, 0] = self.lateral_acceleration()
        return u

    def attrs(self) -> dict[str, Any]:
        out = {"fill": self.fill, "kind": self.kind, "amplitude_mps2": self.amplitude_mps2,
               "period_s": self.period_s, "duration_s": self.duration_s, "rate_Hz": self.rate_Hz}
        if self.kind == "scenario":
            out |= {"scenario": Path(self.scenario).name, "scenario_sha": self.scenario_sha}
        return out


def scenario_kinematics(path: Path, tank: TankShapeSpec, fill: float, rate_Hz: float) -> np.ndarray:
    """Tank-centre kinematics ``u = [Y'', Z'', phi, phi', phi'']`` (n, 5; SI, see the README's
    Conventions) of a vehicle run of the scenario ``path`` with ``tank`` at ``fill``, sampled at
    ``rate_Hz`` from t = 0 to the scenario's stop time (or an earlier stop event).

    The scenario runs as written (its own fluid backend carries the liquid for the vehicle)
    but without its sensing and observer stages and expectations.
    """
    from cosim.config.scenario import TankSpec, load_scenario
    from cosim.run.coordinator import KINEMATICS, Coordinator

    sc = load_scenario(path)
    sc = sc.model_copy(update={"tank": TankSpec(**tank.model_dump(), fill=fill), "sensing": None,
                               "observer": None, "expect": {},
                               "outputs": sc.outputs.model_copy(update={"rate_Hz": rate_Hz})})
    sc.steps_in(1.0 / rate_Hz, "rate_Hz")  # the recorder samples every whole number of macro steps
    coord = Coordinator(sc, path.parent)
    try:
        coord.run()
        sig = coord.recorder.as_dict()
    finally:
        coord.close()
    return np.column_stack([sig[name] for name in KINEMATICS])


def _num(v: float) -> str:
    return f"{v:g}".replace("-", "m").replace(".", "p")


def case_name(fill: float, kind: str, amplitude: float, period: float = 0.0) -> str:
    """The canonical case name (see the module doc)."""
    base = f"f{_num(round(fill * 100, 6))}_{kind}_a{_num(amplitude)}"
    return base + (f"_T{_num(period)}" if kind == "sine" else "")


def expand_cases(spec: DatasetSpec, base_dir: Path | None = None) -> list[CaseDef]:
    """Every case of the spec, fills outermost, in file order (``base_dir``: the spec file's
    folder, where scenario excitations' paths start)."""
    out: list[CaseDef] = []
    for f in spec.fills:
        for ex in spec.excitation:
            if isinstance(ex, ScenarioExcitation):
                out.append(_scenario_case(spec, ex, f, base_dir or Path.cwd()))
            elif isinstance(ex, StepExcitation):
                out += [CaseDef(case_name(f, "step", a), f, "step", a, 0.0, ex.duration_s, spec.rate_Hz)
                        for a in ex.amplitudes_mps2]
            else:
                for T in ex.periods_s:
                    dur = max(ex.duration_s, ex.min_periods * T)
                    dur = math.ceil(dur * spec.rate_Hz - 1e-9) / spec.rate_Hz
                    out += [CaseDef(case_name(f, "sine", a, T), f, "sine", a, T, dur, spec.rate_Hz)
                            for a in ex.amplitudes_mps2]
    return out


def _scenario_case(spec: DatasetSpec, ex: ScenarioExcitation, fill: float, base_dir: Path) -> CaseDef:
    from cosim.config.scenario import load_scenario

    path = (base_dir / ex.scenario).resolve()
    sc = load_scenario(path)  # raises a ScenarioError naming the file
    label = ex.name or sc.name.replace(".", "_")
    return CaseDef(f"f{_num(round(fill * 100, 6))}_{label}", fill, "scenario", 0.0, 0.0, sc.stop_time_s,
                   spec.rate_Hz, str(path), hashlib.sha256(path.read_bytes()).hexdigest()[:16], spec.tank)


def case_key(spec: DatasetSpec, case: CaseDef) -> str:
    """Content address of a case's result: SHA-256 (16 hex) over the case, tank and fluid settings.

    A finished case is reused only when this matches, so changing e.g. the cell size re-runs it.
    """
    settings: dict[str, Any] = {"case": case.attrs(), "tank": spec.tank.model_dump(mode="json"),
                                "fluid": spec.fluid.model_dump(mode="json")}
    if spec.surface_rate_Hz:
        settings["surface_rate_Hz"] = spec.surface_rate_Hz
    blob = json.dumps(settings, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def parse_dataset_spec(text: str, file: str = "<string>") -> DatasetSpec:
    """Validate dataset spec YAML; raises :class:`DatasetSpecError` listing every problem."""
    data, lines = read_yaml_mapping(text, file, DatasetSpecError,
                                    "a dataset spec is a mapping (name, fills, excitation, ...)")
    problems: list[tuple[int | None, str, str]] = []
    spec = None
    try:
        spec = DatasetSpec.model_validate(data)
    except ValidationError as exc:
        problems += _problems_from(exc, lines, root=DatasetSpec)
    fluid = data.get("fluid", {"backend": "openfoam"})
    if isinstance(fluid, dict):
        problems += _backend_problems({"backend": "openfoam", **fluid}, lines)
    if spec is not None and spec.surface_rate_Hz:
        from cosim.contract import whole_steps

        if whole_steps(1.0 / spec.rate_Hz, 1.0 / spec.surface_rate_Hz) is None:
            problems.append((lines.get(("surface_rate_Hz",)), "surface_rate_Hz",
                             f"{spec.surface_rate_Hz:g} Hz must divide rate_Hz {spec.rate_Hz:g} Hz "
                             "a whole number of times"))
    if spec is not None and not problems:
        base = Path(file).parent if file != "<string>" else Path.cwd()
        for i, ex in enumerate(spec.excitation):
            if isinstance(ex, ScenarioExcitation):
                path = (base / ex.scenario).resolve()
                if not path.is_file():
                    problems.append((lines.get(("excitation", i, "scenario")), f"excitation.{i}.scenario",
                                     f"no such scenario file {path}"))
    if spec is not None and not problems:
        names = [c.name for c in expand_cases(spec, Path(file).parent if file != "<string>" else None)]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            problems.append((lines.get(("excitation",)), "excitation", f"cases repeat: {', '.join(dup[:5])}"))
    if problems or spec is None:
        raise DatasetSpecError(file, problems)
    return spec


def load_dataset_spec(path: str | Path) -> DatasetSpec:
    """Read and validate a dataset spec file."""
    p = Path(path)
    if not p.is_file():
        raise DatasetSpecError(str(p), [(None, "(file)", "no such file")])
    return parse_dataset_spec(p.read_text(), str(p))
