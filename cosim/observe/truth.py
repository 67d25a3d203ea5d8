"""Truth files: what a fluid did under known tank motion, for scoring observers.

Any CFD (or experiment) can be scored by ``slosh-cosim observe`` once it writes this HDF5
layout (all SI, tank axes: origin at the tank centre, y left, z up; see the README's
Conventions)::

    /                  attrs: format ("slosh-cosim truth 1"), tank_a_m, tank_b_m, tank_length_m,
                       fill (area fill ratio), density_kgpm3; optional: name, description,
                       source (JSON: how it was made), versions (JSON)
    t_s                (n,)   sample times [s], uniformly spaced, increasing
    u                  (n, 5) tank-centre kinematics [Y'' m/s^2, Z'' m/s^2, phi rad, phi' rad/s,
                              phi'' rad/s^2]: lateral and vertical acceleration in the road-plane
                              frame, roll angle, rate, acceleration
    loads              (n, 3) Fy [N], Fz [N], Mx [N m] of the liquid on the tank, whole tank,
                              tank axes, Mx about the tank centre, Fz including the weight
    surface/t_s        (m,)   times of the free-surface samples [s] (a subset of t_s)
    surface/lengths    (m,)   number of polyline points of each sample
    surface/points     (sum(lengths), 2) polyline points (y, z) [m], each sample's by increasing y

A dataset file (:mod:`cosim.dataset.store`) whose cases recorded surfaces holds the same
arrays per case, and so does a run directory whose scenario set ``outputs.surface_rate_Hz``
(two-way co-simulation: the liquid's loads and surface under the vehicle's motion);
:func:`read_truth` reads any of the three (a dataset needs the case name) and
:func:`write_truth` writes the flat file (``slosh-cosim dataset export``).
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from cosim.common.errors import SloshCosimError
from cosim.physics.tank import EllipticalTank
from cosim.run.record import h5_attr, open_hdf5
from cosim.sensing.surface import SurfacePolyline

FORMAT = "slosh-cosim truth 1"
ATTRS = ("tank_a_m", "tank_b_m", "tank_length_m", "fill", "density_kgpm3")


class TruthError(SloshCosimError):
    """A truth file that cannot be used (the message names the file and what is wrong)."""


@dataclass
class Truth:
    """One truth run (the module docstring gives units and frames)."""

    name: str
    tank: EllipticalTank
    fill: float
    t_s: np.ndarray
    u: np.ndarray
    loads: np.ndarray
    surface_t_s: np.ndarray
    surface_lengths: np.ndarray
    surface_points: np.ndarray
    attrs: dict[str, Any] = field(default_factory=dict)

    @property
    def rate_Hz(self) -> float:
        return float(1.0 / (self.t_s[1] - self.t_s[0]))

    @property
    def surface_rate_Hz(self) -> float:
        return float(1.0 / (self.surface_t_s[1] - self.surface_t_s[0])) if self.surface_t_s.size > 1 else 0.0

    def surfaces(self) -> Iterator[tuple[float, SurfacePolyline]]:
        """(time [s], polyline) of every surface sample, in time order."""
        ends = np.cumsum(self.surface_lengths.astype(int))
        start = 0
        for t, end in zip(self.surface_t_s, ends, strict=True):
            p = self.surface_points[start:end]
            start = end
            y, idx = np.unique(p[:, 0], return_index=True)  # a graph z(y): strictly increasing y
            yield float(t), SurfacePolyline(y, p[idx, 1])


def _fail(path: Path, what: str) -> TruthError:
    return TruthError(f"{path}: {what} (truth-file layout: see cosim.observe.truth or the README's 'Truth files')")


def _check(path: Path, name: str, t: np.ndarray, u: np.ndarray, loads: np.ndarray, st: np.ndarray,
           sl: np.ndarray, sp: np.ndarray) -> None:
    n = t.shape[0] if t.ndim == 1 else -1
    if n < 3 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise _fail(path, f"{name}t_s must be >= 3 finite increasing times, got shape {t.shape}")
    if not np.allclose(np.diff(t), t[1] - t[0], rtol=1e-6, atol=1e-9):
        raise _fail(path, f"{name}t_s must be uniformly spaced")
    if u.shape != (n, 5) or not np.all(np.isfinite(u)):
        raise _fail(path, f"{name}u must be ({n}, 5) finite values, got {u.shape}")
    if loads.shape != (n, 3) or not np.all(np.isfinite(loads)):
        raise _fail(path, f"{name}loads must be ({n}, 3) finite values, got {loads.shape}")
    m = st.shape[0] if st.ndim == 1 else -1
    if m < 2 or sl.shape != (m,) or np.any(sl < 2) or sp.shape != (int(sl.sum()), 2) or not np.all(np.isfinite(sp)):
        raise _fail(path, f"{name}surface/ must hold t_s (m >= 2), lengths (m,) each >= 2 and points "
                          f"(sum(lengths), 2); got {st.shape}, {sl.shape}, {sp.shape}")
    if st[0] < t[0] - 1e-9 or st[-1] > t[-1] + 1e-9 or np.any(np.diff(st) <= 0):
        raise _fail(path, f"{name}surface/t_s must be increasing and inside t_s")


RUN_SIGNALS = {"u": ("tank_ay_mps2", "tank_az_mps2", "trailer_roll_rad", "trailer_roll_rate_radps",
                     "trailer_roll_acc_radps2"),
               "loads": ("liquid_Fy_N", "liquid_Fz_N", "liquid_Mx_Nm")}
"""Signals of a run's ``timeseries.h5`` that make the truth's ``u`` and ``loads``."""


def read_truth(path: str | Path, case: str | None = None) -> Truth:
    """A truth file, the case ``case`` of a dataset file whose cases recorded surfaces, or a
    run directory that recorded surfaces (``outputs.surface_rate_Hz``)."""
    import h5py

    p = Path(path)
    if p.is_dir():
        if case is not None:
            raise TruthError(f"{p}: a run directory holds one run; --case {case} is for dataset files")
        return _from_run(p)
    with open_hdf5(p, TruthError, "no such truth file") as f:
        fmt = h5_attr(f.attrs.get("format"))
        if fmt != FORMAT:
            from cosim.dataset.store import FORMAT as DATASET_FORMAT
            if fmt != DATASET_FORMAT:
                raise _fail(p, f"format attribute is {fmt!r}, expected {FORMAT!r} (or a dataset file)")
    if fmt != FORMAT:
        return _from_dataset(p, case)
    if case is not None:
        raise TruthError(f"{p}: a truth file holds one run; --case {case} is for dataset files")
    with h5py.File(p, "r") as f:
        attrs = {k: h5_attr(v) for k, v in f.attrs.items()}
        missing = [k for k in ATTRS if k not in attrs]
        if missing:
            raise _fail(p, f"missing attribute(s) {', '.join(missing)}")
        try:
            arrays = [np.asarray(f[k][()], float) for k in ("t_s", "u", "loads", "surface/t_s",
                                                             "surface/lengths", "surface/points")]
        except KeyError as exc:
            raise _fail(p, f"missing dataset {exc}") from None
    _check(p, "", *arrays)
    tank = EllipticalTank(float(attrs["tank_a_m"]), float(attrs["tank_b_m"]), float(attrs["tank_length_m"]),
                          float(attrs["density_kgpm3"]))
    fill = float(attrs["fill"])
    if not 0.0 < fill < 1.0:
        raise _fail(p, f"attribute fill = {fill} outside 0 < fill < 1")
    t_s, u, loads, surface_t_s, surface_lengths, surface_points = arrays
    return Truth(str(attrs.get("name", p.stem)), tank, fill, t_s, u, loads, surface_t_s, surface_lengths,
                 surface_points, attrs)


def _from_dataset(p: Path, case: str | None) -> Truth:
    from cosim.dataset.store import load_dataset

    ds = load_dataset(p)
    with_surface = [c.name for c in ds.cases if c.surface is not None]
    if case is None:
        raise TruthError(f"{p}: a dataset file: name the case (--case); cases with surfaces: "
                         f"{', '.join(with_surface) or 'none'}")
    c = ds.case(case)
    if c.surface is None:
        raise TruthError(f"{p}: case {case} recorded no free surface (dataset surface_rate_Hz: 0); cases with "
                         f"surfaces: {', '.join(with_surface) or 'none'}")
    s = c.surface
    _check(p, f"cases/{case}/", c.t_s, c.u, c.loads, s["t_s"], s["lengths"], s["points"])
    attrs = {"name": case, "description": ds.meta.get("description", ""), "kind": c.kind,
             "source": json.dumps({"dataset": p.name, "case": case, "fluid": ds.fluid,
                                   "case_attrs": {k: v for k, v in c.attrs.items()}}, default=str),
             "versions": json.dumps(ds.meta.get("versions", {}))}
    return Truth(case, ds.tank, c.fill, c.t_s, c.u, c.loads, s["t_s"], s["lengths"], s["points"], attrs)


def _from_run(run: Path) -> Truth:
    import h5py

    from cosim.common.yamlio import load_yaml
    from cosim.config.scenario import TankSpec

    h5, sc_file = run / "timeseries.h5", run / "scenario.resolved.yaml"
    if not h5.is_file() or not sc_file.is_file():
        raise TruthError(f"{run}: not a run directory with timeseries.h5 and scenario.resolved.yaml")
    with h5py.File(h5, "r") as f:
        if "surface" not in f:
            raise TruthError(f"{run}: the run recorded no free surface (set outputs.surface_rate_Hz, e.g. 50, "
                             f"and outputs.formats with hdf5)")
        sig = f["signals"]
        missing = [n for names in RUN_SIGNALS.values() for n in names if n not in sig] + \
            [n for n in ("time_s", "liquid_Mx_rollcentre_Nm") if n not in sig]
        if missing:
            raise TruthError(f"{run}: timeseries.h5 lacks the signal(s) {', '.join(missing)} (outputs.signals: all)")
        t = np.asarray(sig["time_s"][()], float)
        u = np.column_stack([sig[n][()] for n in RUN_SIGNALS["u"]])
        loads = np.column_stack([sig[n][()] for n in RUN_SIGNALS["loads"]])
        mx_rc = np.asarray(sig["liquid_Mx_rollcentre_Nm"][()], float)
        st, sl, sp = (np.asarray(f["surface"][k][()], float) for k in ("t_s", "lengths", "points"))
    _check(run, "timeseries.h5: ", t, u, loads, st, sl, sp)
    doc = load_yaml(sc_file.read_text())
    tank_spec = TankSpec.model_validate(doc.get("tank", {}))
    fy = loads[:, 0]
    d_rc = float(np.dot(loads[:, 2] - mx_rc, fy) / max(float(np.dot(fy, fy)), 1e-30))
    info = json.loads((run / "run.json").read_text()) if (run / "run.json").is_file() else {}
    attrs = {"name": doc.get("name", run.name), "description": doc.get("description", ""),
             "roll_centre_depth_m": d_rc,
             "source": json.dumps({"run_dir": run.name, "scenario": doc.get("name"), "fluid": doc.get("fluid"),
                                   "status": info.get("status")}, default=str),
             "versions": json.dumps(info.get("versions", {}))}
    return Truth(str(attrs["name"]), tank_spec.tank(), tank_spec.fill, t, u, loads, st, sl, sp, attrs)


def write_truth(path: str | Path, truth: Truth) -> Path:
    """Write ``truth`` as a flat truth file (atomically: temp name, then rename)."""
    import h5py

    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp = p.with_name(f".{p.name}.tmp-{os.getpid()}")
    tk = truth.tank
    with h5py.File(tmp, "w") as f:
        f.attrs["format"] = FORMAT
        for k, v in {"tank_a_m": tk.a_m, "tank_b_m": tk.b_m, "tank_length_m": tk.length_m, "fill": truth.fill,
                     "density_kgpm3": tk.rho_kgpm3}.items():
            f.attrs[k] = float(v)
        for k, v in truth.attrs.items():
            if k not in f.attrs and k != "format":
                f.attrs[k] = v
        f.attrs["name"] = truth.name
        for k, a in (("t_s", truth.t_s), ("u", truth.u), ("loads", truth.loads), ("surface/t_s", truth.surface_t_s),
                     ("surface/lengths", truth.surface_lengths), ("surface/points", truth.surface_points)):
            f.create_dataset(k, data=np.asarray(a, float), compression="gzip", compression_opts=4, shuffle=True)
    os.replace(tmp, p)
    return p
