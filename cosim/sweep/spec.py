"""Sweep files and their cases.

A sweep file (YAML)::

    name: smoke_sweep
    base: ../smoke.yaml            # scenario file, relative to the sweep file
    set: {expect: {}}              # overrides applied to every case (optional)
    axes:                          # cartesian product ...
      tank.fill: [0.3, 0.5, 0.7]
      manoeuvre.offset_m: {start: 2.5, stop: 3.5, num: 2}   # inclusive linspace
    # cases:                       # ... or an explicit list of overrides instead of axes
    #   - {tank.fill: 0.3, fluid.backend: rigid}
    metrics: [peak_LTR_trailer, peak_ay_trailer_mps2]
    plot: {x: tank.fill, hue: manoeuvre.offset_m}

Overrides are dotted paths into the scenario mapping (``tank.fill``, ``manoeuvre.speed_kmh``,
``fluid.backend``; integers index lists: ``events.0.when.value``); missing mappings are
created. Every case is validated with :func:`cosim.config.scenario.parse_scenario` before anything
runs; all problems are reported at once, each naming the case and the field path.

Content address of a case: the first 16 hex digits of SHA-256 over the resolved scenario
(:func:`cosim.config.scenario.dump_scenario`) and the package version; its run directory is
``<sweep out>/<hash>/``.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from cosim.common.errors import SloshCosimError
from cosim.common.yamlio import load_yaml

DEFAULT_METRICS = ["peak_LTR_trailer", "peak_ay_trailer_mps2", "rearward_amplification", "peak_liquid_Mx_Nm",
                   "max_path_error_m"]


class SweepError(SloshCosimError):
    """Problems in a sweep file or its cases; ``problems`` lists one string per problem."""

    def __init__(self, file: str, problems: list[str]) -> None:
        self.file = file
        self.problems = problems
        super().__init__("\n".join(f"{file}: {p}" for p in problems))


class LinSpace(BaseModel):
    """An axis given as ``num`` evenly spaced values from ``start`` to ``stop`` inclusive."""

    model_config = ConfigDict(extra="forbid")
    start: float
    stop: float
    num: int = Field(ge=1, le=1000)

    def values(self) -> list[float]:
        return [float(round(v, 12)) for v in np.linspace(self.start, self.stop, self.num)]


class PlotSpec(BaseModel):
    """Which metrics to plot over which axis (default: the first axis, lines per other axes)."""

    model_config = ConfigDict(extra="forbid")
    x: str | None = Field(None, description="override path on the horizontal axis")
    hue: str | None = Field(None, description="override path drawn as separate lines (default: all other axes)")
    metrics: list[str] | None = Field(None, description="metrics to plot (default: the sweep's metrics)")


class SweepFile(BaseModel):
    """The sweep file's schema (unknown keys are errors)."""

    model_config = ConfigDict(extra="forbid")
    name: str = Field(min_length=1, max_length=100)
    description: str = ""
    base: str = Field(description="base scenario file, relative to the sweep file")
    set: dict[str, Any] = Field(default_factory=dict, description="overrides applied to every case")
    axes: dict[str, list[Any] | LinSpace] | None = Field(None, description="cartesian product of these values")
    cases: list[dict[str, Any]] | None = Field(None, description="explicit list of overrides (instead of axes)")
    metrics: list[str] = Field(default_factory=lambda: list(DEFAULT_METRICS), description="metrics in the plot")
    plot: PlotSpec = PlotSpec()

    @model_validator(mode="after")
    def _one_kind(self) -> SweepFile:
        if (self.axes is None) == (self.cases is None):
            raise ValueError("give exactly one of axes (cartesian product) and cases (explicit list)")
        for k, v in (self.axes or {}).items():
            if isinstance(v, list) and not v:
                raise ValueError(f"axes.{k}: no values")
        if self.cases is not None and not self.cases:
            raise ValueError("cases: empty list")
        return self

    def axis_values(self) -> dict[str, list[Any]]:
        return {k: (v.values() if isinstance(v, LinSpace) else list(v)) for k, v in (self.axes or {}).items()}

    def axis_names(self) -> list[str]:
        if self.axes is not None:
            return list(self.axes)
        names: list[str] = []
        for c in self.cases or []:
            names += [k for k in c if k not in names]
        return names


@dataclass
class Case:
    """One resolved case of a sweep.

    Attributes:
        index: position in the sweep (0-based).
        overrides: dotted path -> value (the axes' values of this case).
        text: the resolved scenario YAML (what is run and hashed).
        hash: content address (16 hex digits).
        stop_time_s: simulated time [s].
    """

    index: int
    overrides: dict[str, Any]
    text: str
    hash: str
    stop_time_s: float
    label: str = field(default="")


def set_path(data: dict[str, Any], path: str, value: Any) -> None:
    """Set ``data[a][b][c] = value`` for ``path = "a.b.c"``; raises ValueError naming the path."""
    parts = path.split(".")
    if not path or any(not p for p in parts):
        raise ValueError(f"{path!r}: not a dotted path (e.g. tank.fill)")
    node: Any = data
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        where = ".".join(parts[: i + 1])
        if isinstance(node, dict):
            if last:
                node[part] = value
            else:
                if node.get(part) is None:
                    node[part] = {}
                node = node[part]
        elif isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise ValueError(f"{path}: {where}: index {part!r} not in a list of {len(node)}")
            if last:
                node[int(part)] = value
            else:
                node = node[int(part)]
        else:
            raise ValueError(f"{path}: {'.'.join(parts[:i]) or '(top)'} is a {type(node).__name__}, not a mapping")


def content_hash(resolved_yaml: str) -> str:
    """Content address of a resolved scenario (with the package version)."""
    from cosim import __version__

    return hashlib.sha256(f"{resolved_yaml}\n# slosh-cosim {__version__}\n".encode()).hexdigest()[:16]


def _label(ov: dict[str, Any]) -> str:
    return ", ".join(f"{k}={v}" for k, v in ov.items())


def load_sweep(path: str | Path) -> SweepFile:
    """Read and validate the sweep file itself (not yet its cases)."""
    p = Path(path)
    if not p.is_file():
        raise SweepError(str(p), ["no such file"])
    try:
        data = load_yaml(p.read_text())
    except (yaml.YAMLError, UnicodeDecodeError, OSError) as exc:
        raise SweepError(str(p), [f"(yaml): {exc}".replace("\n", " ")]) from None
    if not isinstance(data, dict):
        raise SweepError(str(p), ["a sweep file is a mapping (name, base, axes or cases, ...)"])
    try:
        return SweepFile.model_validate(data)
    except ValidationError as exc:
        raise SweepError(str(p), [f"{'.'.join(str(x) for x in e['loc']) or '(top level)'}: {e['msg']}"
                                  for e in exc.errors()]) from None


def expand_sweep(path: str | Path) -> tuple[SweepFile, list[Case], Path]:
    """The sweep, its validated cases and the base scenario's directory; raises :class:`SweepError`."""
    from cosim.config.scenario import ScenarioError, dump_scenario, parse_scenario

    p = Path(path)
    sw = load_sweep(p)
    base = (p.parent / sw.base).resolve()
    if not base.is_file():
        raise SweepError(str(p), [f"base: no such scenario file {base}"])
    try:
        base_data = load_yaml(base.read_text())
    except (yaml.YAMLError, UnicodeDecodeError, OSError) as exc:
        raise SweepError(str(p), [f"base: {base}: {exc}".replace("\n", " ")]) from None
    if not isinstance(base_data, dict):
        raise SweepError(str(p), [f"base: {base} is not a scenario mapping"])
    if sw.axes is not None:
        vals = sw.axis_values()
        combos = [dict(zip(vals, c, strict=True)) for c in itertools.product(*vals.values())]
    else:
        combos = [dict(c) for c in sw.cases or []]
    problems: list[str] = []
    cases: list[Case] = []
    seen: dict[str, int] = {}
    for i, ov in enumerate(combos):
        data = copy.deepcopy(base_data)
        label = _label(ov)
        try:
            for k, v in {**sw.set, **ov}.items():
                set_path(data, k, v)
        except ValueError as exc:
            problems.append(f"case {i} ({label}): {exc}")
            continue
        try:
            sc = parse_scenario(yaml.safe_dump(data, sort_keys=False), f"case {i}")
        except ScenarioError as exc:
            problems += [f"case {i} ({label}): {loc}: {msg}" for _, loc, msg in exc.problems]
            continue
        text = dump_scenario(sc)
        h = content_hash(text)
        if h in seen:
            problems.append(f"case {i} ({label}): same resolved scenario as case {seen[h]} "
                            "(an override had no effect?)")
            continue
        seen[h] = i
        cases.append(Case(i, ov, text, h, sc.stop_time_s, label))
    if problems:
        raise SweepError(str(p), problems)
    return sw, cases, base.parent
