"""Checkpoints of a run on disk, so that an interrupted, failed or killed run resumes.

Two files in the run directory:

    checkpoint.snap   the coordinator's latest snapshot: ``SLOSHCK1``, the length of a JSON
                      header (8 bytes, little-endian) holding the metadata and where each array
                      lies (name, dtype, shape, offset, bytes), then the arrays' bytes; replaced
                      atomically: a run killed while writing it keeps the previous one
    checkpoint.rows   the recorded rows as raw float64, appended at each checkpoint (the
                      snapshot says how many rows are its own: anything past them is ignored)
    checkpoint.frames the stored sensor frames (``sensing.store_frames``) as raw uint8, appended
                      the same way
    checkpoint.surfaces  the recorded free-surface polylines (``outputs.surface_rate_Hz``) as
                      float64 records ``t, n, y_1..y_n, z_1..z_n``, appended the same way

Rows, frames and surfaces go to their own append-only files because they grow with the run:
rewriting them all at each checkpoint would cost O(n^2) over a long run (frames: megabytes
each time). All of them are removed when the run
completes. Loading needs no pickle: only numbers and fixed-width text are read back.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from cosim.common.errors import ParameterError
from cosim.run.record import Recorder

if TYPE_CHECKING:
    from cosim.sensing.surface import SurfaceTrack

CHECKPOINT = "checkpoint.snap"
MAGIC = b"SLOSHCK1"
_KINDS = "biufcUS"
"""dtype kinds a snapshot's arrays may have: numbers and fixed-width text, never objects."""
ROWS = "checkpoint.rows"
FRAMES = "checkpoint.frames"
SURFACES = "checkpoint.surfaces"
FILES = (CHECKPOINT, ROWS, FRAMES, SURFACES)

Snapshot = tuple[dict[str, np.ndarray], dict[str, Any]]
"""(arrays, JSON-able metadata) of :meth:`cosim.run.coordinator.Coordinator.snapshot`."""


class _Stream:
    """One append-only file: the items of a growing list that are not on disk yet.

    ``items()`` gives the live list, ``encode`` one item's bytes, ``count_key`` the snapshot
    metadata's count of the items the snapshot owns; ``on_disk`` items are there already (the
    file is cut back to them: a killed run may have appended more)."""

    def __init__(self, path: Path, items: Callable[[], Sequence[Any]], encode: Callable[[Any], bytes],
                 count_key: str, on_disk: int) -> None:
        self.path, self.items, self.encode, self.count_key, self.on_disk = path, items, encode, count_key, on_disk
        with open(path, "ab") as f:
            f.truncate(sum(len(encode(item)) for item in items()[:on_disk]))

    def append(self, meta: dict[str, Any]) -> None:
        n = int(meta.get(self.count_key, 0))
        if n > self.on_disk:
            with open(self.path, "ab") as f:
                f.write(b"".join(self.encode(item) for item in self.items()[self.on_disk:n]))
            self.on_disk = n


def _surface_record(item: tuple[float, np.ndarray]) -> bytes:
    t, p = item
    return np.concatenate([[t, p.shape[0]], p[:, 0], p[:, 1]]).astype("<f8").tobytes()


class CheckpointWriter:
    """Writes each snapshot it is given into ``run_dir`` (call it as ``writer(snapshot)``).

    ``rows_on_disk``, ``frames_on_disk``, ``surfaces_on_disk``: what a resumed run's checkpoint
    already holds of the recorded rows, the stored sensor frames and the recorded free surfaces
    (``frames`` and ``surfaces``: callables giving the live list and track). ``scenario``: the
    run's resolved scenario text; its hash is saved so that a resume with another scenario is
    refused.
    """

    def __init__(self, run_dir: Path, recorder: Recorder, scenario: str, rows_on_disk: int = 0,
                 frames: Callable[[], list[np.ndarray]] | None = None, frames_on_disk: int = 0,
                 surfaces: Callable[[], SurfaceTrack | None] | None = None, surfaces_on_disk: int = 0) -> None:
        self.run_dir = run_dir
        self.scenario_sha256 = scenario_hash(scenario)
        self.n_cols = len(recorder.signals)

        def track_items() -> list[tuple[float, np.ndarray]]:
            track = surfaces() if surfaces is not None else None
            return list(zip(track.t, track.pts, strict=True)) if track is not None else []

        self.streams = [
            _Stream(run_dir / ROWS, lambda: recorder.rows, lambda r: np.asarray(r, "<f8").tobytes(), "n_rows",
                    rows_on_disk),
            _Stream(run_dir / FRAMES, frames or list, lambda f: np.ascontiguousarray(f, np.uint8).tobytes(),
                    "n_frames", frames_on_disk),
            _Stream(run_dir / SURFACES, track_items, _surface_record, "n_surfaces", surfaces_on_disk),
        ]

    def __call__(self, snap: Snapshot) -> None:
        arrays, meta = snap
        for stream in self.streams:
            stream.append(meta)
        tmp = self.run_dir / f".{CHECKPOINT}.tmp"
        meta = {**meta, "n_cols": self.n_cols, "scenario_sha256": self.scenario_sha256}
        tmp.write_bytes(encode(arrays, meta))
        os.replace(tmp, self.run_dir / CHECKPOINT)


def encode(arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> bytes:
    """A snapshot file's bytes (module docstring): one header, one buffer (np.savez took ~10x
    longer on the ~50 small arrays of a run's snapshot)."""
    index, parts, offset = [], [], 0
    for name, a in arrays.items():
        a = np.asarray(a)  # (not ascontiguousarray: it makes a 0-d array 1-d; tobytes is C order anyway)
        if a.dtype.kind not in _KINDS:
            raise TypeError(f"checkpoint: array {name!r} has dtype {a.dtype} (numbers and text only)")
        b = a.tobytes()
        index.append([name, a.dtype.str, list(a.shape), offset, len(b)])
        parts.append(b)
        offset += len(b)
    head = json.dumps({"meta": meta, "arrays": index}).encode()
    return b"".join([MAGIC, len(head).to_bytes(8, "little"), head, *parts])


def decode(data: bytes) -> Snapshot:
    """(arrays, metadata) of a snapshot file's bytes; ValueError when it is not one."""
    if data[:len(MAGIC)] != MAGIC:
        raise ValueError("not a slosh-cosim snapshot")
    n = int.from_bytes(data[len(MAGIC):len(MAGIC) + 8], "little")
    start = len(MAGIC) + 8 + n
    if len(data) < start:
        raise ValueError("truncated header")
    head = json.loads(data[len(MAGIC) + 8:start])
    arrays = {}
    for name, dtype, shape, offset, size in head["arrays"]:
        dt = np.dtype(dtype)
        if dt.kind not in _KINDS or start + offset + size > len(data):
            raise ValueError(f"array {name!r}: dtype {dtype} or extent past the end")
        count = size // dt.itemsize
        arrays[name] = np.frombuffer(data, dt, count, start + offset).reshape(tuple(shape)).copy()
    return arrays, head["meta"]


def scenario_hash(resolved_scenario: str) -> str:
    return hashlib.sha256(resolved_scenario.encode()).hexdigest()


def load(run_dir: Path, scenario: str | None = None) -> Snapshot:
    """The run directory's checkpoint: (arrays incl. ``rows``, metadata); a ParameterError
    (exit 2) when it is missing, unreadable or (``scenario`` given: the resolved scenario
    text) was written by a run of another scenario."""
    path = run_dir / CHECKPOINT
    if not path.exists():
        raise ParameterError("--resume", str(run_dir), f"a run directory with a {CHECKPOINT} (this run saved none: "
                                                       "run its scenario again)")
    try:
        arrays, meta = decode(path.read_bytes())
        n, n_cols = int(meta["n_rows"]), int(meta["n_cols"])
        flat = np.fromfile(run_dir / ROWS, dtype="<f8", count=n * n_cols)
        if flat.size != n * n_cols:
            raise ValueError(f"{ROWS} holds {flat.size // max(n_cols, 1)} rows, the checkpoint needs {n}")
        n_frames, (h, w) = int(meta.get("n_frames", 0)), meta.get("frame_shape", (0, 0))
        frames = (np.fromfile(run_dir / FRAMES, dtype=np.uint8, count=n_frames * h * w) if n_frames
                  else np.zeros(0, np.uint8))
        if frames.size != n_frames * h * w:
            raise ValueError(f"{FRAMES} holds {frames.size // max(h * w, 1)} frames, the checkpoint needs {n_frames}")
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ParameterError("--resume", str(path), f"a readable checkpoint ({type(exc).__name__}: {exc})") from None
    if scenario is not None and meta.get("scenario_sha256") != scenario_hash(scenario):
        raise ParameterError("--resume", str(path), "a checkpoint of this run's scenario (scenario.yaml was changed "
                                                   "after the checkpoint was written: run it anew with --overwrite)")
    arrays["rows"] = flat.reshape(n, n_cols)
    arrays["frames"] = frames.reshape(n_frames, h, w)
    if "n_surfaces" in meta:
        arrays.update(_read_surfaces(run_dir / SURFACES, int(meta["n_surfaces"]), path))
    return arrays, meta


def _read_surfaces(path: Path, n: int, checkpoint_path: Path) -> dict[str, np.ndarray]:
    """The first ``n`` polyline records of ``checkpoint.surfaces`` in the layout of
    :meth:`cosim.sensing.surface.SurfaceTrack.arrays`."""
    data = np.fromfile(path, dtype="<f8") if n else np.zeros(0)
    t: list[float] = []
    lengths: list[int] = []
    pts: list[np.ndarray] = []
    i = 0
    for _ in range(n):
        if i + 2 > data.size or i + 2 + 2 * int(data[i + 1]) > data.size:
            raise ParameterError("--resume", str(checkpoint_path), f"a readable checkpoint ({SURFACES} holds "
                                                                    f"{len(t)} surfaces, the checkpoint needs {n})")
        m = int(data[i + 1])
        t.append(data[i])
        lengths.append(m)
        pts.append(np.column_stack([data[i + 2:i + 2 + m], data[i + 2 + m:i + 2 + 2 * m]]))
        i += 2 + 2 * m
    return {"surface/t_s": np.array(t, float), "surface/lengths": np.array(lengths, float),
            "surface/points": np.vstack(pts) if pts else np.zeros((0, 2))}


def saved_step(run_dir: Path) -> int | None:
    """Macro step k of the run directory's checkpoint, None when there is none or it is
    unusable (unreadable, or its rows file shorter than it says). Reads only the metadata."""
    try:
        with open(run_dir / CHECKPOINT, "rb") as f:
            head = f.read(len(MAGIC) + 8)
            if head[:len(MAGIC)] != MAGIC:
                return None
            meta = json.loads(f.read(int.from_bytes(head[len(MAGIC):], "little")))["meta"]
        if (run_dir / ROWS).stat().st_size < int(meta["n_rows"]) * int(meta["n_cols"]) * 8:
            return None
        return int(meta["k"])
    except (OSError, KeyError, ValueError, TypeError):
        return None


def remove(run_dir: Path) -> None:
    for name in FILES:
        (run_dir / name).unlink(missing_ok=True)
