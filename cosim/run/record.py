"""Recorder and run directory: time series, inputs, versions and metrics next to each other.

Layout of a run directory::

    scenario.yaml            the file as given
    scenario.resolved.yaml   every default filled in
    run.json                 status (complete / incomplete / failed), times, versions, message, resume hint
    timeseries.csv           one column per signal, header "name [unit]"
    timeseries.h5            one dataset per signal, attributes unit and description
    timeseries.parquet       (outputs.formats parquet) one column per signal, unit and description
                             in each field's metadata
    metrics.json             figures of merit (cosim.analysis.metrics)
    events.json              fired events, gates passed / failed
    plots/*.png              (cosim.analysis.report)

Every file is written to a temporary name and renamed, so a reader never sees half a file;
an interrupted run still writes everything it recorded, with ``status: incomplete``.
"""

from __future__ import annotations

import csv
import io
import json
import os
import platform
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np


def write_atomic(path: Path, data: bytes | str) -> None:
    """Write ``data`` to ``path`` via a temporary file and a rename."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    mode = "wb" if isinstance(data, bytes) else "w"
    with open(tmp, mode) as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


@dataclass
class SignalInfo:
    name: str
    unit: str
    description: str = ""


@dataclass
class Recorder:
    """Rows of signal values at the output rate, in memory until :meth:`write`."""

    signals: list[SignalInfo]
    rows: list[np.ndarray] = field(default_factory=list)

    def __post_init__(self) -> None:
        names = [s.name for s in self.signals]
        if len(set(names)) != len(names):
            dup = sorted({n for n in names if names.count(n) > 1})
            raise ValueError(f"recorder: duplicate signal names {dup}")
        self.index = {s.name: i for i, s in enumerate(self.signals)}

    def append(self, row: np.ndarray) -> None:
        """Keep one row: one value per signal, in :attr:`signals` order (a row of another length
        would label every later column wrongly, so it is refused)."""
        a = np.array(row, dtype=float)
        if a.shape != (len(self.signals),):
            raise ValueError(f"recorder: a row of shape {a.shape} for {len(self.signals)} signals "
                             f"({self.signals[0].name} .. {self.signals[-1].name}); the stage that "
                             "built it and its signal list disagree")
        self.rows.append(a)

    def array(self) -> np.ndarray:
        if not self.rows:
            return np.zeros((0, len(self.signals)))
        return np.vstack(self.rows)

    def column(self, name: str) -> np.ndarray:
        return self.array()[:, self.index[name]]

    def as_dict(self, only: list[str] | None = None) -> dict[str, np.ndarray]:
        data = self.array()
        keep = self.signals if only is None else [self.signals[self.index[n]] for n in only]
        return {s.name: data[:, self.index[s.name]] for s in keep}

    def write_csv(self, path: Path, only: list[str] | None = None) -> None:
        keep = self.signals if only is None else [self.signals[self.index[n]] for n in only]
        data = self.array()
        buf = io.StringIO()
        w = csv.writer(buf)
        w.writerow([f"{s.name} [{s.unit}]" if s.unit else s.name for s in keep])
        cols = [self.index[s.name] for s in keep]
        # repr: the shortest text that reads back as the same float (what csv.writer would write)
        buf.writelines(",".join(map(repr, row)) + "\r\n" for row in data[:, cols].tolist())
        write_atomic(path, buf.getvalue())

    def write_parquet(self, path: Path, only: list[str] | None = None, attrs: dict[str, Any] | None = None) -> None:
        keep = self.signals if only is None else [self.signals[self.index[n]] for n in only]
        data = self.array()
        write_parquet(path, {s.name: data[:, self.index[s.name]] for s in keep}, {s.name: s for s in keep}, attrs)

    def write_hdf5(self, path: Path, only: list[str] | None = None, attrs: dict[str, Any] | None = None,
                   frames: tuple[np.ndarray, np.ndarray] | None = None,
                   extra: dict[str, np.ndarray] | None = None) -> None:
        """One dataset per signal (attributes unit, description) under ``/signals``; sensor
        frames (n, h, w) uint8 with their times under ``/frames`` if given; ``extra`` arrays
        at their paths (e.g. ``surface/t_s``)."""
        import h5py

        keep = self.signals if only is None else [self.signals[self.index[n]] for n in only]
        data = self.array()
        tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
        with h5py.File(tmp, "w") as h5:
            for k, v in (attrs or {}).items():
                h5.attrs[k] = v
            grp = h5.create_group("signals")
            for s in keep:
                # uncompressed: gzip took most of the write time and saved little on float signals
                ds = grp.create_dataset(s.name, data=data[:, self.index[s.name]])
                ds.attrs["unit"] = s.unit
                ds.attrs["description"] = s.description
            if frames is not None:
                from cosim.sensing.render import frames_to_hdf5

                frames_to_hdf5(h5.create_group("frames"), frames[0], frames[1])
            for k, v in (extra or {}).items():
                h5.create_dataset(k, data=v, compression="gzip")
        os.replace(tmp, path)


def write_parquet(path: Path, columns: dict[str, np.ndarray], infos: dict[str, SignalInfo],
                  attrs: dict[str, Any] | None = None) -> None:
    """One float64 column per signal; each field's metadata holds ``unit`` and ``description``,
    the file's metadata ``attrs`` (JSON). Needs pyarrow (``pip install 'slosh-cosim[parquet]'``)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    fields = [pa.field(n, pa.float64(), metadata={"unit": infos[n].unit, "description": infos[n].description})
              for n in columns]
    meta = {"slosh-cosim": json.dumps(attrs or {}, default=_jsonable)}
    table = pa.Table.from_arrays([pa.array(np.asarray(v, dtype=float)) for v in columns.values()],
                                 schema=pa.schema(fields, metadata=meta))
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    pq.write_table(table, tmp)
    os.replace(tmp, path)


def read_signal_infos(run_dir: Path) -> dict[str, SignalInfo]:
    """Unit and description of each signal of a run directory (HDF5 attributes, else the CSV
    header's ``name [unit]``)."""
    h5 = run_dir / "timeseries.h5"
    if h5.exists():
        import h5py

        with h5py.File(h5, "r") as f:
            return {k: SignalInfo(k, h5_attr(d.attrs.get("unit", "")), h5_attr(d.attrs.get("description", "")))
                    for k, d in f["signals"].items()}
    if not (run_dir / "timeseries.csv").exists() and (run_dir / "timeseries.parquet").exists():
        import pyarrow.parquet as pq

        schema = pq.read_schema(run_dir / "timeseries.parquet")
        return {f.name: SignalInfo(f.name, (f.metadata or {}).get(b"unit", b"").decode(),
                                   (f.metadata or {}).get(b"description", b"").decode()) for f in schema}
    with open(run_dir / "timeseries.csv") as fh:
        header = next(csv.reader(fh))
    out = {}
    for h in header:
        name, _, unit = h.partition(" [")
        out[name] = SignalInfo(name, unit.rstrip("]"))
    return out


def open_hdf5(path: Path, error: type[Exception], missing: str) -> Any:
    """``h5py.File(path, "r")``, or ``error`` naming the file: ``missing`` when there is no
    such file, what HDF5 says when it is not one."""
    import h5py

    if not path.is_file():
        raise error(f"{path}: {missing}")
    try:
        return h5py.File(path, "r")
    except OSError as exc:
        raise error(f"{path}: not an HDF5 file ({exc})") from None


def h5_attr(v: Any) -> Any:
    """An HDF5 attribute as a plain Python value (bytes decoded, numpy scalars unwrapped)."""
    if isinstance(v, bytes):
        v = v.decode()
    if isinstance(v, np.generic):
        return v.item()
    return v


def read_timeseries(run_dir: Path) -> dict[str, np.ndarray]:
    """Signals of a run directory (from the HDF5 file if present, else Parquet, else the CSV)."""
    h5 = run_dir / "timeseries.h5"
    if h5.exists():
        import h5py

        with h5py.File(h5, "r") as f:
            return {k: f["signals"][k][()] for k in f["signals"]}
    if (run_dir / "timeseries.parquet").exists() and not (run_dir / "timeseries.csv").exists():
        import pyarrow.parquet as pq

        table = pq.read_table(run_dir / "timeseries.parquet")
        return {n: table.column(n).to_numpy() for n in table.column_names}
    with open(run_dir / "timeseries.csv") as fh:
        r = csv.reader(fh)
        header = [h.split(" [")[0] for h in next(r)]
        rows = np.array([[float(v) for v in row] for row in r])
    return {h: (rows[:, i] if rows.size else np.zeros(0)) for i, h in enumerate(header)}


def versions() -> dict[str, str]:
    """Versions of the package, Python and the libraries a result depends on."""
    from importlib.metadata import PackageNotFoundError, version

    import cosim

    out = {"slosh-cosim": cosim.__version__, "python": sys.version.split()[0], "platform": platform.platform()}
    for pkg in ("numpy", "scipy", "fmpy"):  # from the installed metadata: no need to import SciPy for it
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            out[pkg] = "not installed"
    try:
        import subprocess

        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                             cwd=Path(__file__).resolve().parent, timeout=5)
        if rev.returncode == 0:
            out["git"] = rev.stdout.strip()
    except (OSError, subprocess.SubprocessError):
        pass
    return out


def write_json(path: Path, obj: Any) -> None:
    write_atomic(path, json.dumps(obj, indent=2, default=_jsonable) + "\n")


def _jsonable(o: Any) -> Any:
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")
