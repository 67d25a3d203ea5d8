"""Checkpoints of a run on disk, so that an interrupted, failed or killed run resumes.

Two files in the run directory:

    checkpoint.npz    the coordinator's latest snapshot (arrays, and its metadata as the JSON
                      string ``meta_json``), replaced atomically: a run killed while writing it
                      keeps the previous one
    checkpoint.rows   the recorded rows as raw float64, appended at each checkpoint (the
                      snapshot says how many rows are its own: anything past them is ignored)
    checkpoint.frames the stored sensor frames (``sensing.store_frames``) as raw uint8, appended
                      the same way
    checkpoint.surfaces  the recorded free-surface polylines (``outputs.surface_rate_Hz``) as
                      float64 records ``t, n, y_1..y_n, z_1..z_n``, appended the same way

Rows, frames and surfaces go to their own append-only files because they grow with the run:
rewriting them all at each checkpoint would cost O(n^2) over a long run (frames: megabytes
each time). All of them are removed when the run
completes. Loading needs no pickle (``allow_pickle=False``).
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from cosim.errors import ParameterError
from cosim.record import Recorder

if TYPE_CHECKING:
    from cosim.sensing.surface import SurfaceTrack

CHECKPOINT = "checkpoint.npz"
ROWS = "checkpoint.rows"
FRAMES = "checkpoint.frames"
SURFACES = "checkpoint.surfaces"
FILES = (CHECKPOINT, ROWS, FRAMES, SURFACES)

Snapshot = tuple[dict[str, np.ndarray], dict[str, Any]]
"""(arrays, JSON-able metadata) of :meth:`cosim.coordinator.Coordinator.snapshot`."""


class CheckpointWriter:
    """Writes each snapshot it is given into ``run_dir`` (call it as ``writer(snapshot)``).

    ``rows_on_disk``, ``frames_on_disk``: rows and frames a resumed run's checkpoint already
    holds (the files are cut back to them: a killed run may have appended more). ``frames``:
    the run's stored sensor frames (a callable giving the live list). ``scenario``: the run's
    resolved scenario text; its hash is saved so that a resume with another scenario is refused.
    """

    def __init__(self, run_dir: Path, recorder: Recorder, scenario: str, rows_on_disk: int = 0,
                 frames: Callable[[], list[np.ndarray]] | None = None, frames_on_disk: int = 0,
                 surfaces: Callable[[], SurfaceTrack | None] | None = None, surfaces_on_disk: int = 0) -> None:
        self.run_dir = run_dir
        self.scenario_sha256 = scenario_hash(scenario)
        self.recorder = recorder
        self.n_cols = len(recorder.signals)
        self.rows_on_disk = rows_on_disk
        self.frames, self.frames_on_disk = frames, frames_on_disk
        with open(run_dir / ROWS, "ab") as f:
            f.truncate(rows_on_disk * self.n_cols * 8)
        kept = frames() if frames is not None and frames_on_disk else []
        with open(run_dir / FRAMES, "ab") as f:
            f.truncate(frames_on_disk * (kept[0].size if kept else 0))
        self.surfaces, self.surfaces_on_disk = surfaces, surfaces_on_disk
        track = surfaces() if surfaces is not None else None
        kept_pts = track.pts[:surfaces_on_disk] if track is not None else []
        with open(run_dir / SURFACES, "ab") as f:
            f.truncate(sum(2 + 2 * p.shape[0] for p in kept_pts) * 8)

    def __call__(self, snap: Snapshot) -> None:
        arrays, meta = snap
        n = int(meta["n_rows"])
        if n > self.rows_on_disk:
            block = np.ascontiguousarray(np.vstack(self.recorder.rows[self.rows_on_disk:n]), dtype="<f8")
            with open(self.run_dir / ROWS, "ab") as f:
                f.write(block.tobytes())
            self.rows_on_disk = n
        n_frames = int(meta.get("n_frames", 0))
        if self.frames is not None and n_frames > self.frames_on_disk:
            new = self.frames()[self.frames_on_disk:n_frames]
            with open(self.run_dir / FRAMES, "ab") as f:
                f.write(np.ascontiguousarray(np.stack(new), dtype=np.uint8).tobytes())
            self.frames_on_disk = n_frames
        n_surf = int(meta.get("n_surfaces", 0))
        track = self.surfaces() if self.surfaces is not None else None
        if track is not None and n_surf > self.surfaces_on_disk:
            records = [np.concatenate([[t, p.shape[0]], p[:, 0], p[:, 1]])
                       for t, p in zip(track.t[self.surfaces_on_disk:n_surf], track.pts[self.surfaces_on_disk:n_surf])]
            with open(self.run_dir / SURFACES, "ab") as f:
                f.write(np.concatenate(records).astype("<f8").tobytes())
            self.surfaces_on_disk = n_surf
        tmp = self.run_dir / f".{CHECKPOINT}.tmp.npz"
        meta = {**meta, "n_cols": self.n_cols, "scenario_sha256": self.scenario_sha256}
        np.savez(tmp, **arrays, meta_json=np.array(json.dumps(meta)))
        os.replace(tmp, self.run_dir / CHECKPOINT)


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
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
        meta = json.loads(str(arrays.pop("meta_json")))
        n, n_cols = int(meta["n_rows"]), int(meta["n_cols"])
        flat = np.fromfile(run_dir / ROWS, dtype="<f8", count=n * n_cols)
        if flat.size != n * n_cols:
            raise ValueError(f"{ROWS} holds {flat.size // max(n_cols, 1)} rows, the checkpoint needs {n}")
        n_frames, (h, w) = int(meta.get("n_frames", 0)), meta.get("frame_shape", (0, 0))
        frames = np.fromfile(run_dir / FRAMES, dtype=np.uint8, count=n_frames * h * w) if n_frames else np.zeros(0, np.uint8)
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
    t, lengths, pts, i = [], [], [], 0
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
        with np.load(run_dir / CHECKPOINT, allow_pickle=False) as z:
            meta = json.loads(str(z["meta_json"]))
        if (run_dir / ROWS).stat().st_size < int(meta["n_rows"]) * int(meta["n_cols"]) * 8:
            return None
        return int(meta["k"])
    except (OSError, KeyError, ValueError, TypeError):
        return None


def remove(run_dir: Path) -> None:
    for name in FILES:
        (run_dir / name).unlink(missing_ok=True)
