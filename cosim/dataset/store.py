"""The dataset file (HDF5): one group per case plus the settings that made it.

Layout::

    /                       attrs: format ("slosh-cosim dataset 1"), name, description, status
                            (complete / incomplete), spec_yaml (the spec as given), spec_resolved
                            (JSON, defaults filled in), tank (JSON), fluid (JSON: backend and options),
                            versions (JSON), created (UTC ISO time), n_cases_planned
    /cases/<name>/          attrs: fill, kind (step / sine), amplitude_mps2, period_s, duration_s,
                            rate_Hz, wall_s (solver wall time), key (content address), and the
                            backend's numeric diagnostics as diag_*
        t_s                 (N,)   sample times [s]
        u                   (N, 5) imposed tank kinematics [Y'' m/s^2, Z'' m/s^2, phi rad,
                                   phi' rad/s, phi'' rad/s^2] (tank axes; see README Conventions)
        loads               (N, 3) Fy [N], Fz [N], Mx [N m] of the liquid on the tank, tank axes,
                                   Mx about the tank centre, Fz including the liquid's weight
        surface_angle_rad   (N,)   equivalent free-surface angle [rad] (+ rising towards +y)
        surface/            only with the spec's surface_rate_Hz > 0: free-surface polylines,
                            the truth-file layout of :mod:`cosim.observe.truth` (t_s, lengths, points)

Datasets are compressed (gzip 4, shuffle). Files are written to a temporary name and renamed.
"""

from __future__ import annotations

import copy
import json
import os
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from cosim.common.errors import SloshCosimError
from cosim.config.scenario import TankShapeSpec
from cosim.physics.tank import EllipticalTank
from cosim.run.record import h5_attr, open_hdf5

FORMAT = "slosh-cosim dataset 1"


class DatasetError(SloshCosimError):
    """A dataset file that cannot be read (missing, wrong format, unknown case)."""


@dataclass
class CaseData:
    """One case's time series (see the module doc for units and frames)."""

    name: str
    fill: float
    kind: str
    amplitude_mps2: float
    period_s: float
    t_s: np.ndarray
    u: np.ndarray
    loads: np.ndarray
    surface_angle_rad: np.ndarray
    attrs: dict[str, Any] = field(default_factory=dict)
    surface: dict[str, np.ndarray] | None = None
    """Recorded free-surface polylines (``t_s``, ``lengths``, ``points``), None if not recorded."""

    @property
    def rate_Hz(self) -> float:
        return float(1.0 / (self.t_s[1] - self.t_s[0]))

    @property
    def label(self) -> str:
        """``step A=3``, ``sine A=3 T=6`` or ``scenario slc.yaml``."""
        if self.kind == "scenario":
            return f"scenario {self.attrs.get('scenario', self.name)}"
        if self.kind == "step":
            return f"step A={self.amplitude_mps2:g}"
        return f"sine A={self.amplitude_mps2:g} T={self.period_s:g}"


@dataclass
class Dataset:
    """A loaded dataset: cases in file order and the metadata."""

    path: Path
    name: str
    tank: EllipticalTank
    fluid: dict[str, Any]
    cases: list[CaseData]
    meta: dict[str, Any]

    @property
    def fills(self) -> list[float]:
        return sorted({c.fill for c in self.cases})

    def select(self, fill: float | None = None, kind: str | None = None) -> list[CaseData]:
        """Cases at ``fill`` (to 1e-9) and/or of ``kind``."""
        return [c for c in self.cases
                if (fill is None or abs(c.fill - fill) < 1e-9) and (kind is None or c.kind == kind)]

    def case(self, name: str) -> CaseData:
        for c in self.cases:
            if c.name == name:
                return c
        raise DatasetError(f"{self.path}: no case {name!r}; cases: {', '.join(c.name for c in self.cases[:8])}"
                           + (" ..." if len(self.cases) > 8 else ""))


def write_dataset(path: Path, meta: dict[str, Any], cases: list[tuple[dict[str, Any], dict[str, np.ndarray]]]) -> None:
    """Write a dataset file atomically: ``meta`` becomes root attrs (dicts as JSON), each case
    ``(attrs, arrays)`` a group ``/cases/<attrs['name']>``."""
    import h5py

    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    with h5py.File(tmp, "w") as f:
        f.attrs["format"] = FORMAT
        for k, v in meta.items():
            f.attrs[k] = json.dumps(v) if isinstance(v, (dict, list)) else v
        g = f.create_group("cases")
        for attrs, arrays in cases:
            cg = g.create_group(attrs["name"])
            for k, v in attrs.items():
                if k != "name":
                    cg.attrs[k] = v
            for k, v in arrays.items():
                cg.create_dataset(k, data=np.asarray(v, dtype=np.float64), compression="gzip", compression_opts=4,
                                  shuffle=True)
    os.replace(tmp, path)


def load_dataset(path: str | Path) -> Dataset:
    """Read a dataset file (raises :class:`DatasetError` naming the file and what is wrong)."""
    p = Path(path)
    missing = "no such dataset file (make one with: slosh-cosim dataset generate SPEC.yaml)"
    with open_hdf5(p, DatasetError, missing) as f:
        if h5_attr(f.attrs.get("format")) != FORMAT:
            raise DatasetError(f"{p}: format attribute is {h5_attr(f.attrs.get('format'))!r}, expected {FORMAT!r}")
        meta = {k: h5_attr(v) for k, v in f.attrs.items()}
        for k in ("tank", "fluid", "versions", "spec_resolved"):
            if isinstance(meta.get(k), str):
                meta[k] = json.loads(meta[k])
        cases = []
        for name, g in f["cases"].items():
            a = {k: h5_attr(v) for k, v in g.attrs.items()}
            surf = {k: g["surface"][k][()] for k in ("t_s", "lengths", "points")} if "surface" in g else None
            cases.append(CaseData(name, float(a["fill"]), str(a["kind"]), float(a["amplitude_mps2"]),
                                  float(a["period_s"]), g["t_s"][()], g["u"][()], g["loads"][()],
                                  g["surface_angle_rad"][()], a, surf))
    order = {n: i for i, n in enumerate(meta.get("case_order", "").split(","))} if meta.get("case_order") else {}
    cases.sort(key=lambda c: order.get(c.name, len(order)))
    return Dataset(p, str(meta.get("name", p.stem)), TankShapeSpec.model_validate(meta["tank"]).tank(),
                   dict(meta.get("fluid", {})), cases, meta)


def merge_datasets(datasets: list[Dataset]) -> Dataset:
    """One dataset of the cases of several (one tank; case names must not repeat), e.g. to fit
    on steps and sines together: named ``A+B``, its ``meta["merged_from"]`` lists the files."""
    if len(datasets) == 1:
        return datasets[0]
    first = datasets[0]
    key = (first.tank.a_m, first.tank.b_m, first.tank.length_m, first.tank.rho_kgpm3)
    names: set[str] = set()
    for ds in datasets:
        if (ds.tank.a_m, ds.tank.b_m, ds.tank.length_m, ds.tank.rho_kgpm3) != key:
            raise DatasetError(f"{ds.path}: another tank than {first.path}; datasets fitted together share one tank")
        clash = names & {c.name for c in ds.cases}
        if clash:
            raise DatasetError(f"{ds.path}: case names {sorted(clash)[:4]} already in another dataset")
        names |= {c.name for c in ds.cases}
    # copies, not shared objects: a YAML dump of shared objects writes aliases, which the
    # project's YAML reader refuses (cosim.common.yamlio)
    merged_from = [copy.deepcopy({"path": str(d.path), "name": d.name, "created": d.meta.get("created"),
                                  "fluid": d.fluid}) for d in datasets]
    # each case keeps the name of its dataset (``attrs["dataset"]``: fits can weigh datasets alike)
    cases = [replace(c, attrs={**c.attrs, "dataset": d.name}) for d in datasets for c in d.cases]
    return Dataset(first.path, "+".join(d.name for d in datasets), first.tank, first.fluid, cases,
                   {**first.meta, "merged_from": merged_from})
