"""One call for the common case: ``run_scenario(path)`` runs a scenario into a run directory.

The pieces stay public (``cosim.config.scenario.load_scenario``, ``cosim.run.coordinator.Coordinator``
and its ``step``). Exit semantics used by the CLI: a run is ``complete``, ``incomplete``
(interrupted: Ctrl-C or a stop request) or ``failed`` (a component raised); whatever was
recorded is written in every case.
"""

from __future__ import annotations

import contextlib
import dataclasses
import datetime as _dt
import json
import os
import shlex
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from cosim.analysis.metrics import (
    SATURATION_WARN,
    check_expectations,
    compute_metrics,
    fusion_comparison_metrics,
    observer_run_metrics,
    sensing_metrics,
)
from cosim.common.errors import ParameterError, ScenarioError
from cosim.config.scenario import Scenario, dump_scenario, load_scenario, parse_scenario, read_text_file
from cosim.contract import truth_model_of
from cosim.run import checkpoint
from cosim.run.coordinator import Coordinator, FluidFactory, RunOutputs
from cosim.run.record import versions, write_atomic, write_json


@dataclass
class RunOptions:
    """Options of :func:`run_scenario` (grouped, not keyword sprawl).

    Attributes:
        out_dir: run directory; default ``runs/<name>-<UTC time>`` under the working directory.
        plot: write the PNG plots at the end.
        progress: called as ``progress(t_s, stop_time_s, wall_s)``; None for silence.
        resume: continue the run in ``out_dir`` from its ``checkpoint.snap``.
        overwrite: replace the results of an earlier run in ``out_dir`` (otherwise a directory
            that holds one is refused: two runs' files must never mix).
        fluid_factory: builds the fluid backend instead of the registry
            (:data:`cosim.run.coordinator.FluidFactory`; for embedding code and tests).
        one_process: step the observation chain (sensing and observers) in this process even
            where a second core could take it
            (:meth:`cosim.run.coordinator.Coordinator.chain_in_parallel`; the same results either way).
    """

    out_dir: Path | None = None
    plot: bool = True
    progress: Callable[[float, float, float], None] | None = None
    resume: bool = False
    overwrite: bool = False
    fluid_factory: FluidFactory | None = None
    one_process: bool = False


@dataclass
class RunResult:
    """What a run produced.

    Attributes:
        status: ``complete``, ``incomplete`` or ``failed``.
        run_dir: where everything was written.
        metrics: figures of merit (cosim.analysis.metrics).
        expectations: (metric, passed, message) for the scenario's ``expect`` bounds.
        message: failure or interruption reason ("" when complete).
        signals: recorded signals by name.
        wall_time_s: wall-clock time of the run [s] (setup included, writing the results not).
        resume: the command that continues an unfinished run (None when complete).
    """

    status: str
    run_dir: Path
    metrics: dict[str, Any]
    expectations: list[tuple[str, bool, str]] = field(default_factory=list)
    message: str = ""
    signals: dict[str, Any] = field(default_factory=dict)
    wall_time_s: float = 0.0
    resume: str | None = None

    @property
    def expectations_met(self) -> bool:
        return all(ok for _, ok, _ in self.expectations)


def default_run_dir(sc: Scenario) -> Path:
    stamp = _dt.datetime.now(_dt.timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    return Path("runs") / f"{sc.name}-{stamp}"


def run_scenario(path: str | Path, options: RunOptions | None = None, loaded: Scenario | None = None) -> RunResult:
    """Load, validate and run the scenario file ``path``; see :func:`run_loaded`. ``loaded``:
    the caller's own ``load_scenario(path)``, not parsed twice."""
    p = Path(path)
    sc = loaded if loaded is not None else load_scenario(p)
    return run_loaded(sc, p.read_text(), p.resolve().parent, options or RunOptions(), source=str(p))


def resume_run(run_dir: str | Path, options: RunOptions | None = None) -> RunResult:
    """Continue an interrupted or failed run from the checkpoint in its directory."""
    d = Path(run_dir)
    info = json.loads((d / "run.json").read_text()) if (d / "run.json").exists() else {}
    if not (d / checkpoint.CHECKPOINT).exists():
        checkpoint.load(d)  # says what is missing (exit 2)
    src = info.get("source", str(d / "scenario.yaml"))
    scenario_dir = Path(info.get("scenario_dir", d))
    # the copy's relative paths (parameter files, a user's FMU) are the original scenario's
    path = d / "scenario.yaml"
    text = read_text_file(path, ScenarioError)
    _check_inputs_unchanged(parse_scenario(text, str(path)), scenario_dir, d, src)
    sc = parse_scenario(text, str(path), scenario_dir)
    opts = dataclasses.replace(options or RunOptions(), out_dir=d, resume=True)
    return run_loaded(sc, text, scenario_dir, opts, source=src)


def run_loaded(sc: Scenario, text: str, scenario_dir: Path, options: RunOptions, source: str = "<scenario>"
               ) -> RunResult:
    """Run a validated scenario; writes the run directory whatever happens."""
    run_dir = Path(options.out_dir) if options.out_dir else default_run_dir(sc)
    lock = claim_run_dir(run_dir, options)
    try:
        resolved = dump_scenario(sc)
        # a damaged checkpoint is bad input: refused before anything in the directory changes
        snap = checkpoint.load(run_dir, resolved) if options.resume else None
        return _run_in(sc, text, resolved, scenario_dir, options, source, run_dir, snap)
    finally:
        lock.unlink(missing_ok=True)


LOCK = ".lock"
"""A run directory's lock file (the pid of the run writing it)."""
RUN_FILES = ("scenario.yaml", "scenario.resolved.yaml", "run.json", "metrics.json", "events.json", "timeseries.csv",
             "timeseries.h5", "timeseries.parquet", "report.html", "error.txt")
"""What a run writes in its directory (besides ``plots/`` and the checkpoint files)."""


def claim_run_dir(run_dir: Path, options: RunOptions) -> Path:
    """Make ``run_dir`` this run's own and return its lock file: a ParameterError (exit 2,
    nothing written) when it is a file, cannot be created or written, is in use by another
    live run, or holds an earlier run's results and neither ``resume`` nor ``overwrite`` is
    asked (``overwrite`` then removes those results first)."""
    where = "--out"
    if run_dir.exists() and not run_dir.is_dir():
        raise ParameterError(where, str(run_dir), "a directory (this is a file)")
    try:
        run_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ParameterError(where, str(run_dir), f"a directory that can be created ({exc.strerror or exc})") from None
    if not os.access(run_dir, os.W_OK | os.X_OK):
        raise ParameterError(where, str(run_dir), "a writable directory")
    lock = run_dir / LOCK
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        except FileExistsError:
            holder = _lock_holder(lock)
            if holder is not None:
                raise ParameterError(where, str(run_dir), f"a directory no other run is writing (pid {holder} "
                                                          f"holds {lock})") from None
            lock.unlink(missing_ok=True)  # a killed run's lock: take it over
            continue
        with os.fdopen(fd, "w") as f:
            f.write(f"{os.getpid()}\n")
        break
    else:
        raise ParameterError(where, str(run_dir), f"a directory whose lock {lock} can be taken")
    if not options.resume and (run_dir / "run.json").exists():
        if not options.overwrite:
            lock.unlink(missing_ok=True)
            raise ParameterError(where, str(run_dir), "a new or empty run directory (it holds an earlier run: "
                                                      "--overwrite replaces it, --resume continues it)")
        import shutil

        for name in (*RUN_FILES, *checkpoint.FILES):
            (run_dir / name).unlink(missing_ok=True)
        shutil.rmtree(run_dir / "plots", ignore_errors=True)
        shutil.rmtree(run_dir / INPUTS, ignore_errors=True)
    return lock


INPUTS = "inputs"
"""The run directory's copies of the files a scenario names besides itself (parameter files)."""


def _input_files(sc: Scenario, scenario_dir: Path) -> dict[str, Path]:
    """The parameter files the scenario reads, by scenario field (``fluid.params_file``,
    ``observer.model_params_files.<kind>``): a fitted file or family can change after the run."""
    files: dict[str, Path] = {}
    name = (sc.fluid.model_extra or {}).get("params_file")
    if isinstance(name, str):
        files["fluid.params_file"] = scenario_dir / name
    if sc.observer is not None:
        for kind, name in (sc.observer.model_params_files or {}).items():
            files[f"observer.model_params_files.{kind}"] = scenario_dir / name
    return files


def _copy_input_files(sc: Scenario, scenario_dir: Path, run_dir: Path) -> None:
    """Copy the scenario's parameter files into ``run_dir/inputs/`` as ``<field>.yaml``, so the
    run directory alone reproduces the run (their SHA-256 go into run.json)."""
    import shutil

    shutil.rmtree(run_dir / INPUTS, ignore_errors=True)
    for where, path in _input_files(sc, scenario_dir).items():
        if path.is_file():
            (run_dir / INPUTS).mkdir(exist_ok=True)
            shutil.copyfile(path, run_dir / INPUTS / f"{where}.yaml")


def _check_inputs_unchanged(sc: Scenario, scenario_dir: Path, run_dir: Path, source: str) -> None:
    """Before a resume: each parameter file the scenario names must still be the one the run
    started with (its copy in ``run_dir/inputs/``), or the resumed part would run another
    model than the first; a ParameterError (exit 2, nothing written) says which and how to go on."""
    for where, path in _input_files(sc, scenario_dir).items():
        copy = run_dir / INPUTS / f"{where}.yaml"
        if not copy.is_file():  # a run from before the copies were kept
            continue
        if not path.is_file() or path.read_bytes() != copy.read_bytes():
            state = "is missing" if not path.is_file() else "changed"
            raise ParameterError(where, str(path), (
                f"the file this run started with; it {state} since. To resume with the run's own copy: "
                f"cp {shlex.quote(str(copy))} {shlex.quote(str(path))}; to start over with the new one: "
                f"slosh-cosim run {shlex.quote(source)} --out {shlex.quote(str(run_dir))} --overwrite"))


def _input_file_record(run_dir: Path) -> dict[str, dict[str, str]]:
    import hashlib

    folder = run_dir / INPUTS
    return {f.stem: {"copy": f"{INPUTS}/{f.name}", "sha256": hashlib.sha256(f.read_bytes()).hexdigest()}
            for f in sorted(folder.glob("*.yaml"))} if folder.is_dir() else {}


def _lock_holder(lock: Path) -> int | None:
    """The pid in a lock file if that process is alive (and not this one), else None."""
    try:
        pid = int(lock.read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return None
    if pid == os.getpid():
        return None
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return None
    except PermissionError:
        return pid  # alive, another user's
    return pid


def _run_in(sc: Scenario, text: str, resolved: str, scenario_dir: Path, options: RunOptions, source: str,
            run_dir: Path, snap: checkpoint.Snapshot | None) -> RunResult:
    started = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
    if not options.resume:
        write_atomic(run_dir / "scenario.yaml", text)
        write_atomic(run_dir / "scenario.resolved.yaml", resolved)
        checkpoint.remove(run_dir)
        _copy_input_files(sc, scenario_dir, run_dir)
    # until the end replaces it: what a killed run leaves (and where --resume finds its inputs)
    write_json(run_dir / "run.json", {
        "scenario": sc.name, "source": source, "status": "running", "started_utc": started,
        "message": f"if this run is no longer running it was killed: slosh-cosim run --resume "
                   f"{shlex.quote(str(run_dir))} continues from its last checkpoint",
        "versions": versions(), "scenario_dir": str(scenario_dir),
        "command": " ".join(shlex.quote(a) for a in sys.argv)})
    t0 = time.perf_counter()

    def progress(t: float, stop: float) -> None:
        if options.progress is not None:
            options.progress(t, stop, time.perf_counter() - t0)

    coord = Coordinator(sc, scenario_dir, progress, run_dir=run_dir, fluid_factory=options.fluid_factory,
                        one_process=options.one_process)
    status, message = "complete", ""
    try:
        coord.setup()
        rows_on_disk = frames_on_disk = surfaces_on_disk = 0
        if snap is not None:
            coord.restore_snapshot(*snap)
            rows_on_disk, frames_on_disk = len(coord.recorder.rows), len(coord.chain.frames)
            surfaces_on_disk = len(coord.surfaces.t) if coord.surfaces is not None else 0
        writer = checkpoint.CheckpointWriter(run_dir, coord.recorder, resolved, rows_on_disk,
                                             frames=lambda: coord.chain.frames, frames_on_disk=frames_on_disk,
                                             surfaces=lambda: coord.surfaces, surfaces_on_disk=surfaces_on_disk)
        coord.run(on_checkpoint=writer)
        if coord.state.stopped_by:
            message = f"stopped by event {coord.state.stopped_by!r}"
        if coord.state.checkpoint_error:
            message = ((message + "; " if message else "")
                       + f"warning: checkpoints stopped at {coord.state.checkpoint_error}")
    except KeyboardInterrupt:
        status, message = "incomplete", f"interrupted by the user at t = {coord.state.k * coord.h:.3f} s"
    except Exception as exc:  # a component failed: keep what was recorded, say where
        status = "failed"
        message = f"{type(exc).__name__}: {exc}"
        import traceback

        (run_dir / "error.txt").write_text(traceback.format_exc())
    finally:
        coord.close()
    wall = time.perf_counter() - t0
    with _sigint_deferred() as interrupted:  # a Ctrl-C now would leave no run.json: finish first
        result = _finish(sc, coord, run_dir, status, message, wall, started, source, scenario_dir, options)
    if interrupted[0]:
        raise KeyboardInterrupt(f"interrupted while writing the results; they are complete in {run_dir}")
    return result


@contextlib.contextmanager
def _sigint_deferred() -> Iterator[list[bool]]:
    """Hold SIGINT (Ctrl-C) back while the results are written; yields ``[interrupted]``. Only
    in the main thread (signal handlers live there; elsewhere nothing changes)."""
    hit = [False]
    if threading.current_thread() is not threading.main_thread():
        yield hit
        return
    old = signal.signal(signal.SIGINT, lambda *_: hit.__setitem__(0, True))
    try:
        yield hit
    finally:
        signal.signal(signal.SIGINT, old)


def _finish(sc: Scenario, coord: Coordinator, run_dir: Path, status: str, message: str, wall: float,
            started: str, source: str, scenario_dir: Path, options: RunOptions) -> RunResult:
    """Write what the run recorded (time series, metrics, events, run.json, plots, report) and
    say what it was."""
    out = coord.outputs()
    signals = out.recorder.as_dict() if out is not None and out.recorder.rows else {}
    notes = [message] if message else []
    metrics: dict[str, Any] = {}
    expectations: list[tuple[str, bool, str]] = []
    if out is not None and signals:
        only = None if sc.outputs.signals == "all" else ["time_s"] + [s for s in sc.outputs.signals if s != "time_s"]
        if only is not None:
            unknown = [s for s in only if s not in out.recorder.index]
            if unknown:
                status = "failed"
                notes.append(f"outputs.signals: unknown signals {unknown}")
                only = [s for s in only if s in out.recorder.index]
        _write_timeseries(sc, out, run_dir, only, {"scenario": sc.name, "status": status}, notes)
        metrics = _run_metrics(coord, out, signals, notes)
        if status == "complete":
            expectations = check_expectations(metrics, {k: (b.min, b.max) for k, b in sc.expect.items()})
        metrics["wall_time_s"] = wall
        metrics["real_time_factor"] = metrics["simulated_time_s"] / wall if wall > 0 else None
        write_json(run_dir / "metrics.json", metrics)
        write_json(run_dir / "events.json", [e.__dict__ for e in coord.state.events])
    message = "; ".join(notes)
    resume = _resume_hint(coord, out, run_dir, source) if status != "complete" else None
    if status == "complete":
        checkpoint.remove(run_dir)  # a completed run leaves no stale leftovers
        (run_dir / "error.txt").unlink(missing_ok=True)
    write_json(run_dir / "run.json", {
        "scenario": sc.name, "source": source, "status": status, "message": message,
        "started_utc": started, "wall_time_s": wall,
        "simulated_time_s": metrics.get("simulated_time_s", 0.0), "stop_time_s": sc.stop_time_s,
        "versions": versions(), "fmu": str(coord.fmu_path) if coord.fmu_path else None,
        "fmu_guid": coord.vehicle.model_description.guid if coord.vehicle else None,
        "command": " ".join(shlex.quote(a) for a in sys.argv),
        "expectations": [{"metric": n, "passed": ok, "message": m} for n, ok, m in expectations],
        "scenario_dir": str(scenario_dir),
        "input_files": _input_file_record(run_dir),
        "resumed_from_s": coord.resumed_from_s,
        "resume": resume,
    })
    if options.plot and signals:
        _plot(run_dir)
    if signals:
        _write_report(run_dir)
    return RunResult(status, run_dir, metrics, expectations, message, signals, wall, resume)


def _write_timeseries(sc: Scenario, out: RunOutputs, run_dir: Path, only: list[str] | None,
                      attrs: dict[str, str], notes: list[str]) -> None:
    """Write the recorded signals (``only`` those, None: all) in ``outputs.formats``, with the
    stored frames and surfaces in HDF5; what cannot be written goes to ``notes``."""
    rec = out.recorder
    if "csv" in sc.outputs.formats:
        rec.write_csv(run_dir / "timeseries.csv", only)
    chain = out.chain
    frames = (np.stack(chain.frames), np.array(chain.frame_times)) if chain.frames else None
    surfaces = out.surfaces.arrays() if out.surfaces is not None else None
    if "parquet" in sc.outputs.formats:
        rec.write_parquet(run_dir / "timeseries.parquet", only, attrs)
    if "hdf5" in sc.outputs.formats:
        rec.write_hdf5(run_dir / "timeseries.h5", only, attrs, frames, surfaces)
    elif surfaces is not None:
        notes.append("outputs.surface_rate_Hz needs outputs.formats hdf5")
    elif frames is not None:
        notes.append("sensing.store_frames needs outputs.formats hdf5")


def _run_metrics(coord: Coordinator, out: RunOutputs, signals: dict[str, Any], notes: list[str]) -> dict[str, Any]:
    """The run's metrics (vehicle, sensing, observers, fusion, gates); warnings about
    saturation and failed observers go to ``notes``."""
    metrics = compute_metrics(signals, coord.m_liq, coord.tank.g_mps2, out.path_start_s)
    metrics.update(sensing_metrics(signals))
    metrics.update(observer_run_metrics(signals))
    chain = out.chain
    if chain.observers:
        for label, frac in chain.observed_fractions().items():
            metrics[f"observer_{label}_observed_fraction"] = frac
    sat = metrics.get("sensing_saturated_fraction") or 0.0
    if sat > SATURATION_WARN:
        notes.append(f"warning: the float board was saturated {100 * sat:.0f} % of the time (more than "
                     f"{100 * SATURATION_WARN:.0f} %): the observers ran on their models alone then")
    for label, (t_fail, err) in chain.failures.items():
        metrics[f"observer_{label}_failed_at_s"] = t_fail
        notes.append(f"observer {label} failed at t = {t_fail:.3f} s ({err}); its estimates are NaN from then on")
    pend = truth_model_of(coord.fluid)
    if pend is not None and pend.kind == "dmtp":
        metrics.update(fusion_comparison_metrics(signals, pend.params, coord.tank, coord.fill))
    metrics["gates_passed"] = sum(1 for e in coord.state.events if e.action == "gate-pass")
    metrics["gates_failed"] = sum(1 for e in coord.state.events if e.action == "gate-fail")
    return metrics


def _resume_hint(coord: Coordinator, out: RunOutputs | None, run_dir: Path, source: str) -> str:
    """The command that continues an unfinished run: from its last checkpoint, or from t = 0."""
    k_ck = checkpoint.saved_step(run_dir)
    if k_ck is not None:
        return (f"slosh-cosim run --resume {shlex.quote(str(run_dir))}  "
                f"(continues from the checkpoint at t = {k_ck * coord.h:.3f} s)")
    checkpoint.remove(run_dir)  # a rows file without its snapshot
    if not coord.fluid_resumable and coord.fluid is not None:
        why = f"fluid backend {coord.fluid.name!r} can neither checkpoint nor restart"
    elif out is not None and not out.checkpointable:
        why = "an observer without state()/set_state() cannot be checkpointed"
    else:
        why = "no checkpoint yet"
    return (f"slosh-cosim run {shlex.quote(source)} --out {shlex.quote(str(run_dir))} --overwrite  "
            f"({why}: starts again from t = 0)")


def _plot(run_dir: Path) -> None:
    """A run directory's plots; a failure is printed, never raised (plots are a convenience:
    never lose a run over them)."""
    try:
        from cosim.analysis.report import plot_run

        plot_run(run_dir)
    except Exception as exc:
        print(f"plots: failed: {exc}", file=sys.stderr)


def _write_report(run_dir: Path) -> None:
    """A run directory's ``report.html``; a failure is printed, never raised (as the plots)."""
    try:
        from cosim.analysis.html_report import write_run_report

        write_run_report(run_dir)
    except Exception as exc:
        print(f"report.html: failed: {exc}", file=sys.stderr)
