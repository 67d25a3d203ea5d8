"""``slosh-cosim dataset generate``: run a spec's excitation cases through a fluid backend.

Each case drives one fresh fluid adapter (``start`` -> ``step`` per sample -> ``close``) with
the prescribed tank kinematics, linear between samples, and records the loads and the surface
angle at every sample. Cases run in parallel on Dask workers (:func:`cosim.sweep.runner.run_parallel`).

Resumable: a finished case is written at once to ``<out>.parts/<name>-<key>.npz`` (``key``:
content address of the case and the tank/fluid settings, :func:`cosim.dataset.spec.case_key`);
running the same command again skips it. The dataset file is (re)assembled from the parts at
the end, also when some cases failed (``status: incomplete``, the message says how to resume).
"""

from __future__ import annotations

import json
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from cosim.dataset.spec import (
    CaseDef,
    DatasetSpec,
    case_key,
    expand_cases,
    load_dataset_spec,
)
from cosim.dataset.store import write_dataset
from cosim.run.record import versions, write_atomic, write_json
from cosim.sensing.surface import SurfaceTrack


def part_path(parts: Path, case: CaseDef, key: str) -> Path:
    return parts / f"{case.name}-{key}.npz"


def run_case(spec_json: str, case: CaseDef, part: str, base_dir: str) -> dict[str, Any]:
    """Run one case into the part file ``part`` (on a Dask worker); returns a status row.

    Never raises for a failing case: the row then has ``status: failed`` and the error.
    """
    from cosim import adapters
    from cosim.contract import FluidInit

    t0 = time.perf_counter()
    spec = DatasetSpec.model_validate(json.loads(spec_json))
    tank = spec.tank.tank()
    u = case.kinematics()
    t = case.times()
    n = t.size
    loads = np.full((n, 3), np.nan)
    angle = np.full(n, np.nan)
    surf_every = round(case.rate_Hz / spec.surface_rate_Hz) if spec.surface_rate_Hz else 0
    surfaces = SurfaceTrack(tank, case.fill)
    diag: dict[str, float] = {}
    work = Path(part).with_suffix("")
    fluid = None
    try:
        fluid = adapters.create(spec.fluid.backend, options=spec.fluid.options(), base_dir=Path(base_dir))
        dt = 1.0 / case.rate_Hz
        reply = fluid.start(FluidInit(tank, case.fill, 0.0, dt, spec.fluid.options(), work))
        loads[0], angle[0] = reply.loads_end, reply.surface_angle_rad
        if surf_every:
            surfaces.add(float(t[0]), fluid.surface())
        for k in range(n - 1):
            reply = fluid.step(k, float(t[k]), dt, u[k], u[k + 1])
            if not np.all(np.isfinite(reply.loads_end)):
                raise RuntimeError(f"non-finite loads {reply.loads_end.tolist()} at step {k} (t={t[k]:.4f} s)")
            loads[k + 1], angle[k + 1] = reply.loads_end, reply.surface_angle_rad
            if surf_every and (k + 1) % surf_every == 0:
                surfaces.add(float(t[k + 1]), fluid.surface())
            for key_, v in reply.diagnostics.items():
                diag[key_] = diag.get(key_, 0.0) + float(v)
        fluid.close()
        fluid = None
        wall = time.perf_counter() - t0
        attrs = {"name": case.name, **case.attrs(), "wall_s": wall, "backend": spec.fluid.backend,
                 **{f"diag_{k}": v for k, v in diag.items()}}
        arrays = {"t_s": t, "u": u, "loads": loads, "surface_angle_rad": angle}
        if surf_every:
            arrays |= surfaces.arrays()
        buf = _npz_bytes(**arrays, attrs=np.array(json.dumps(attrs)))
        write_atomic(Path(part), buf)
        return {"case": case.name, "status": "complete", "error": "", "wall_s": wall}
    except Exception as exc:  # noqa: BLE001 - one bad case must not stop the dataset
        return {"case": case.name, "status": "failed", "wall_s": time.perf_counter() - t0,
                "error": f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=3)}".strip()}
    finally:
        if fluid is not None:
            try:
                fluid.close()
            except Exception:  # noqa: BLE001 - the original error matters more
                pass


def _npz_bytes(**arrays: np.ndarray) -> bytes:
    import io

    b = io.BytesIO()
    np.savez_compressed(b, **arrays)  # type: ignore[arg-type]  # numpy's stub
    return b.getvalue()


def read_part(path: Path) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """(attrs, arrays) of a part file."""
    with np.load(path) as z:
        attrs = json.loads(str(z["attrs"]))
        return attrs, {k: z[k] for k in z.files if k != "attrs"}


@dataclass
class GenerateResult:
    """What ``generate`` produced."""

    spec: DatasetSpec
    path: Path
    parts: Path
    n_cases: int
    n_ran: int
    n_skipped: int
    failed: list[dict[str, Any]] = field(default_factory=list)
    wall_s: float = 0.0

    @property
    def complete(self) -> bool:
        return not self.failed


def generate_dataset(spec_path: str | Path, out: str | Path | None = None, n_workers: int = 2,
                     scheduler: str | None = None, progress: bool | Callable[[int, int, str], None] = True,
                     only: list[str] | None = None) -> GenerateResult:
    """Run every unfinished case of the spec and write the dataset file.

    Args:
        spec_path: dataset spec YAML (:mod:`cosim.dataset.spec`).
        out: dataset file (default ``datasets/<name>.h5``); parts go to ``<out>.parts/``.
        n_workers: LocalCluster worker processes (ignored with ``scheduler``).
        scheduler: address of an existing Dask scheduler.
        progress: True for a stderr bar, a callable ``(done, failed, last_case)`` or False.
        only: run just these case names (others that are finished are still assembled).
    """
    from cosim.sweep.runner import ProgressBar, run_parallel

    t0 = time.perf_counter()
    sp = Path(spec_path)
    spec = load_dataset_spec(sp)
    path = Path(out) if out else Path("datasets") / f"{spec.name}.h5"
    parts = path.with_name(path.name + ".parts")
    parts.mkdir(parents=True, exist_ok=True)
    cases = expand_cases(spec, sp.parent)
    if only:
        unknown = sorted(set(only) - {c.name for c in cases})
        if unknown:
            raise ValueError(f"--case: unknown case(s) {', '.join(unknown)}; e.g. {cases[0].name}")
    keys = {c.name: case_key(spec, c) for c in cases}
    todo = [c for c in cases if not part_path(parts, c, keys[c.name]).is_file() and (not only or c.name in only)]
    spec_json = spec.model_dump_json()
    write_atomic(parts / "spec.yaml", sp.read_text())
    bar: Callable[[int, int, str], None] | None
    bar = ProgressBar(spec.name, len(todo), kind="dataset") if progress is True else (progress or None)
    failed: list[dict[str, Any]] = []
    done = 0
    if bar and todo:
        bar(0, 0, "")
    jobs = [(spec_json, c, str(part_path(parts, c, keys[c.name]).resolve()), str(sp.parent.resolve())) for c in todo]
    # longest cases first: better packing of the workers
    order = sorted(range(len(jobs)), key=lambda i: -todo[i].duration_s)
    try:
        for job, row, exc in run_parallel(run_case, [jobs[i] for i in order],
                                          [f"slosh-dataset-{keys[todo[i].name]}" for i in order],
                                          scheduler, n_workers):
            if exc is not None:
                row = {"case": job[1].name, "status": "failed", "error": f"{type(exc).__name__}: {exc}"}
            if row["status"] != "complete":
                failed.append(row)
            done += 1
            if bar:
                bar(done, len(failed), job[1].name)
    except KeyboardInterrupt:
        failed.append({"case": "(interrupted)", "status": "interrupted", "error": "interrupted by the user"})
    res = GenerateResult(spec, path, parts, len(cases), len(todo), len(cases) - len(todo), failed)
    assemble(spec, sp, cases, keys, parts, path, complete=not failed)
    write_json(parts / "failed.json", failed)
    res.wall_s = time.perf_counter() - t0
    return res


def assemble(spec: DatasetSpec, spec_path: Path, cases: list[CaseDef], keys: dict[str, str], parts: Path,
             path: Path, complete: bool) -> int:
    """Write the dataset file from the finished parts; returns the number of cases in it."""
    found = []
    for c in cases:
        p = part_path(parts, c, keys[c.name])
        if p.is_file():
            attrs, arrays = read_part(p)
            attrs["key"] = keys[c.name]
            found.append((attrs, arrays))
    status = "complete" if complete and len(found) == len(cases) else "incomplete"
    meta = {"name": spec.name, "description": spec.description, "status": status,
            "spec_yaml": spec_path.read_text(), "spec_resolved": spec.model_dump(mode="json"),
            "tank": spec.tank.model_dump(mode="json"), "fluid": spec.fluid.model_dump(mode="json"),
            "versions": versions(), "created": datetime.now(UTC).isoformat(timespec="seconds"),
            "n_cases_planned": len(cases), "case_order": ",".join(a["name"] for a, _ in found),
            "resume": f"slosh-cosim dataset generate {spec_path} --out {path}"}
    write_dataset(path, meta, found)
    return len(found)
