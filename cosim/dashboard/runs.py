"""What the dashboard reads from a run directory: summary, signals (decimated for the view),
the tank cross-section over time, downloadable files; and the sweeps under a directory.

A run directory is what ``slosh-cosim run`` writes (``run.json``, ``metrics.json``,
``scenario.resolved.yaml``, ``timeseries.h5`` with one dataset per signal under ``/signals``,
``report.html`` ...). Everything here only reads; nothing follows a path the caller gave
except through :func:`file_path` (names from :data:`DOWNLOADS` only).
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

DOWNLOADS = ("timeseries.csv", "timeseries.h5", "timeseries.parquet", "report.html", "metrics.json", "run.json",
             "scenario.yaml", "scenario.resolved.yaml", "events.json")
"""The files of a run directory the dashboard serves for download (nothing else is served)."""

DEFAULT_POINTS = 2000
"""Points per signal sent for a view: a min/max pair per bucket keeps every peak visible."""

ANIMATION_FPS = 25.0
"""Frames per simulated second of the cross-section animation."""

SAFE_NAME = re.compile(r"^[A-Za-z0-9_.-]{1,128}$")
"""A name the dashboard accepts in a URL for a job, sweep or sweep case (no path separators)."""


class RunDataError(LookupError):
    """A run, signal or file that is not there (the message names what is missing)."""


def _json(path: Path) -> dict[str, Any]:
    try:
        out = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    return out if isinstance(out, dict) else {}


def _finite(x: Any) -> Any:
    """JSON-safe: NaN and infinities become None (the browser's JSON has neither)."""
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_finite(v) for v in x]
    return x


@dataclass(frozen=True)
class RunDir:
    """One run directory (read-only view)."""

    path: Path

    def exists(self) -> bool:
        return (self.path / "run.json").is_file() or (self.path / "metrics.json").is_file()

    def summary(self) -> dict[str, Any]:
        """Status, message, metrics, ``expect:`` results, the resolved scenario text, the
        tank, the recorded signals (name, unit, description) and the downloadable files."""
        info = _json(self.path / "run.json")
        metrics = _json(self.path / "metrics.json")
        resolved = self.path / "scenario.resolved.yaml"
        return _finite({
            "name": str(info.get("scenario") or self.path.name),
            "status": info.get("status", "unknown"), "message": info.get("message", ""),
            "started_utc": info.get("started_utc"), "wall_time_s": info.get("wall_time_s"),
            "simulated_time_s": info.get("simulated_time_s"), "stop_time_s": info.get("stop_time_s"),
            "expectations": info.get("expectations") or [], "versions": info.get("versions") or {},
            "metrics": {k: v for k, v in metrics.items() if isinstance(v, (int, float, str, bool)) or v is None},
            "scenario_yaml": resolved.read_text() if resolved.is_file() else "",
            "tank": self.tank(), "signals": self.signals(),
            "files": [{"name": n, "bytes": (self.path / n).stat().st_size} for n in DOWNLOADS
                      if (self.path / n).is_file()],
        })

    def tank(self) -> dict[str, float] | None:
        """The tank section and fill of the run (from ``scenario.resolved.yaml``)."""
        from cosim.common.yamlio import load_yaml

        try:
            sc = load_yaml((self.path / "scenario.resolved.yaml").read_text())
        except Exception:  # noqa: BLE001 - missing or unreadable: the run page goes without the tank
            return None
        t = sc.get("tank") if isinstance(sc, dict) else None
        if not isinstance(t, dict):
            return None
        try:
            return {"a_m": float(t["a_m"]), "b_m": float(t["b_m"]), "fill": float(t["fill"])}
        except (KeyError, TypeError, ValueError):
            return None

    def _h5(self) -> Path:
        p = self.path / "timeseries.h5"
        if not p.is_file():
            raise RunDataError(f"{self.path.name}: no timeseries.h5 (the run wrote no HDF5 time series)")
        return p

    def signals(self) -> list[dict[str, str]]:
        """(name, unit, description) of every recorded signal, by name."""
        import h5py

        try:
            with h5py.File(self._h5(), "r") as h5:
                grp = h5.get("signals")
                if grp is None:
                    return []
                return [{"name": n, "unit": str(grp[n].attrs.get("unit", "")),
                         "description": str(grp[n].attrs.get("description", ""))} for n in grp]
        except (RunDataError, OSError):
            return []

    def series(self, names: list[str], t0: float | None = None, t1: float | None = None,
               points: int = DEFAULT_POINTS) -> dict[str, Any]:
        """The signals ``names`` over ``[t0, t1]`` [s] (whole run if None): every sample when
        the range holds at most ``points``, else a min/max pair per bucket of each signal
        (:func:`decimate`). Returns ``{t, series: {name: values}, n_total, decimated}``."""
        import h5py

        with h5py.File(self._h5(), "r") as h5:
            grp = h5["signals"]
            if "time_s" not in grp:
                raise RunDataError(f"{self.path.name}: no time_s signal")
            missing = [n for n in names if n not in grp]
            if missing:
                raise RunDataError(f"{self.path.name}: no signal(s) {', '.join(missing)}")
            t = grp["time_s"][()]
            lo = 0 if t0 is None else int(np.searchsorted(t, t0, side="left"))
            hi = t.size if t1 is None else int(np.searchsorted(t, t1, side="right"))
            lo, hi = max(lo - 1, 0), min(hi + 1, t.size)  # one sample beyond each end: lines reach the edges
            data = {n: grp[n][lo:hi] for n in names}
        t = t[lo:hi]
        idx = decimate(np.stack(list(data.values())) if data else np.zeros((0, t.size)), points)
        return _finite({"t": t[idx].tolist(), "series": {n: v[idx].tolist() for n, v in data.items()},
                        "n_total": int(t.size), "decimated": bool(idx.size < t.size)})

    def animation(self, fps: float = ANIMATION_FPS) -> dict[str, Any]:
        """The liquid's cross-section over time, ``fps`` frames per simulated second: per frame
        the surface angle [rad] (tank axes) and the signed offset [m] of the straight surface
        holding the fill (:meth:`cosim.physics.tank.EllipticalTank.surface_offset_m`), from the recorded
        ``fluid_surface_angle_rad``; and, when the run recorded the free surface itself
        (``outputs.surface_rate_Hz``: a CFD's, or a model's with its wave), ``surface``: per
        frame the nearest recorded polyline as a flat ``[y0, z0, y1, z1, ...]`` [m] of at most
        :data:`SURFACE_POINTS` points."""
        import h5py

        from cosim.physics.tank import EllipticalTank

        tank = self.tank()
        if tank is None:
            raise RunDataError(f"{self.path.name}: scenario.resolved.yaml names no tank")
        with h5py.File(self._h5(), "r") as h5:
            grp = h5["signals"]
            if "fluid_surface_angle_rad" not in grp:
                raise RunDataError(f"{self.path.name}: no fluid_surface_angle_rad signal")
            t, theta = grp["time_s"][()], grp["fluid_surface_angle_rad"][()]
            surf = ({k: h5["surface"][k][()] for k in ("t_s", "lengths", "points")}
                    if "surface" in h5 and all(k in h5["surface"] for k in ("t_s", "lengths", "points")) else None)
        n = max(int((t[-1] - t[0]) * fps) + 1, 1) if t.size else 0
        tf = t[0] + np.arange(n) / fps if n else np.zeros(0)
        th = np.interp(tf, t, theta) if n else np.zeros(0)
        th = np.clip(np.nan_to_num(th), -1.5, 1.5)
        geo = EllipticalTank(a_m=tank["a_m"], b_m=tank["b_m"], length_m=1.0)
        off = [geo.surface_offset_m(tank["fill"], float(a)) for a in th]
        out: dict[str, Any] = {"tank": tank, "fps": fps, "t": tf.tolist(), "theta_rad": th.tolist(), "offset_m": off}
        if surf is not None and surf["t_s"].size:
            out["surface"] = _polylines_at(surf, tf)
        return out

    def file_path(self, name: str) -> Path:
        """The path of a downloadable file (:data:`DOWNLOADS` only)."""
        if name not in DOWNLOADS or not (self.path / name).is_file():
            raise RunDataError(f"{self.path.name}: no downloadable file {name!r}")
        return self.path / name


SURFACE_POINTS = 64
"""Most points per free-surface polyline sent to the animation (a uniform subset, ends kept)."""


def _polylines_at(surf: dict[str, np.ndarray], times: np.ndarray) -> list[list[float]]:
    """The recorded polyline nearest in time to each of ``times`` [s], flattened (y, z) pairs
    rounded to 0.1 mm, thinned to :data:`SURFACE_POINTS`."""
    ends = np.cumsum(surf["lengths"].astype(int))
    starts = np.concatenate([[0], ends[:-1]])
    ts = surf["t_s"]
    k = np.clip(np.searchsorted(ts, times), 1, max(ts.size - 1, 1)) if ts.size > 1 else np.zeros(times.size, int)
    if ts.size > 1:
        k = np.where(np.abs(ts[k - 1] - times) <= np.abs(ts[k] - times), k - 1, k)
    cache: dict[int, list[float]] = {}
    out = []
    for i in k.tolist():
        if i not in cache:
            pts = surf["points"][starts[i]:ends[i]]
            if pts.shape[0] > SURFACE_POINTS:
                pts = pts[np.unique(np.linspace(0, pts.shape[0] - 1, SURFACE_POINTS).round().astype(int))]
            cache[i] = np.round(pts, 4).ravel().tolist()
        out.append(cache[i])
    return out


def decimate(values: np.ndarray, points: int) -> np.ndarray:
    """Sample indices that keep a view of ``values`` (signals x samples) faithful with about
    ``points`` samples: all of them when there are few enough, else per bucket the first
    sample and, for each signal, its minimum and maximum (in time order), so that no peak of
    any signal is lost between the kept samples."""
    n = values.shape[1] if values.ndim == 2 else 0
    if n <= points or n == 0:
        return np.arange(n)
    nb = max(points // (1 + 2 * max(values.shape[0], 1)), 1)
    edges = np.linspace(0, n, nb + 1).astype(int)
    keep = [edges[:-1], [n - 1]]
    finite = np.where(np.isfinite(values), values, np.nan)
    for row in finite:
        for a, b in zip(edges[:-1], edges[1:], strict=True):
            seg = row[a:b]
            if seg.size and np.isfinite(seg).any():
                keep.append([a + int(np.nanargmin(seg)), a + int(np.nanargmax(seg))])
    return np.unique(np.concatenate([np.asarray(k, int) for k in keep]))


def find_sweeps(root: Path, depth: int = 3) -> dict[str, Path]:
    """Sweep output directories (holding ``summary.json``) under ``root``, down to ``depth``
    levels, by directory name (the first found wins a name)."""
    out: dict[str, Path] = {}
    if not root.is_dir():
        return out
    frontier = [root]
    for _ in range(depth + 1):
        nxt = []
        for d in frontier:
            if (d / "summary.json").is_file() and SAFE_NAME.match(d.name) and d.name not in out:
                out[d.name] = d
                continue
            try:
                nxt += sorted(p for p in d.iterdir() if p.is_dir() and not p.name.startswith("."))
            except OSError:
                continue
        frontier = nxt
    return out


def sweep_table(path: Path) -> dict[str, Any]:
    """A sweep's summary rows (``summary.json``), each with ``run`` (the case's run id for
    :func:`sweep_case_dir`, when its directory exists)."""
    try:
        rows = json.loads((path / "summary.json").read_text())
    except (OSError, ValueError) as exc:
        raise RunDataError(f"sweep {path.name}: unreadable summary.json ({exc})") from None
    if not isinstance(rows, list):
        raise RunDataError(f"sweep {path.name}: summary.json is not a list of rows")
    for r in rows:
        h = str(r.get("hash", "")) if isinstance(r, dict) else ""
        if isinstance(r, dict):
            r["run"] = f"sweep~{path.name}~{h}" if SAFE_NAME.match(h) and (path / h).is_dir() else None
    plot = "summary.png" if (path / "summary.png").is_file() else None
    return _finite({"name": path.name, "rows": rows, "plot": plot})
