"""Run a sweep's cases with Dask (dask.distributed) and gather one row per case.

A LocalCluster of ``n_workers`` processes (one thread each, loopback only, no dashboard) by
default, or an existing scheduler (``tcp://host:8786``; its workers need slosh-cosim
installed and the sweep's output directory on a shared disk). Cases whose run directory
holds a ``run.json`` with ``status: complete`` are not run again. A failing case (an
exception, a failed run, a dead worker) becomes a row with its error; the others go on.
"""

from __future__ import annotations

import json
import logging
import math
import sys
import time
import traceback
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cosim.sweep.spec import Case, SweepFile, expand_sweep


def case_finished(run_dir: Path) -> bool:
    """True when ``run_dir/run.json`` says the run completed."""
    try:
        return json.loads((run_dir / "run.json").read_text()).get("status") == "complete"
    except (OSError, ValueError):
        return False


def _scalars(metrics: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in metrics.items():
        if isinstance(v, bool):
            out[k] = v
        elif isinstance(v, (int, float)):
            out[k] = float(v) if not isinstance(v, int) else v
    return out


def _row(case: Case, status: str, error: str, metrics: dict[str, Any], wall_s: float, ran: bool) -> dict[str, Any]:
    return {"case": case.index, "hash": case.hash, **case.overrides, "status": status, "error": error,
            "ran": ran, "case_wall_s": wall_s, **_scalars(metrics)}


def row_from_run_dir(case: Case, run_dir: Path) -> dict[str, Any]:
    """The row of a case finished earlier (from its run.json and metrics.json)."""
    info = json.loads((run_dir / "run.json").read_text())
    metrics = json.loads((run_dir / "metrics.json").read_text()) if (run_dir / "metrics.json").exists() else {}
    return _row(case, str(info.get("status")), str(info.get("message", "")), metrics,
                float(info.get("wall_time_s", 0.0)), ran=False)


def run_case(case: Case, scenario_dir: str, run_dir: str, plot: bool = False, one_process: bool = False
             ) -> dict[str, Any]:
    """Run one case into ``run_dir`` (on a Dask worker); never raises for a failing case.
    ``one_process``: keep its observation chain in the case's process (cases already run side
    by side: a second process per case would only take turns with the other cases)."""
    t0 = time.perf_counter()
    try:
        from cosim.api import RunOptions, run_loaded
        from cosim.config.scenario import parse_scenario
        from cosim.run.record import write_json

        d = Path(run_dir)
        d.mkdir(parents=True, exist_ok=True)
        write_json(d / "case.json", {"index": case.index, "hash": case.hash, "overrides": case.overrides})
        from cosim.common.errors import ParameterError
        from cosim.run import checkpoint

        sc = parse_scenario(case.text, f"case {case.index}")
        # a case that ran before without finishing continues from its checkpoint (a killed
        # worker, an interrupted sweep), or runs again into its own directory
        resume = (d / checkpoint.CHECKPOINT).exists()
        try:
            res = run_loaded(sc, case.text, Path(scenario_dir), RunOptions(out_dir=d, plot=plot, resume=resume,
                                                                           overwrite=not resume,
                                                                           one_process=one_process),
                             source=f"sweep case {case.index}")
        except ParameterError:
            if not resume:
                raise
            res = run_loaded(sc, case.text, Path(scenario_dir), RunOptions(out_dir=d, plot=plot, overwrite=True,
                                                                           one_process=one_process),
                             source=f"sweep case {case.index}")  # a damaged checkpoint: from t = 0
        return _row(case, res.status, res.message, res.metrics, time.perf_counter() - t0, ran=True)
    except Exception as exc:  # noqa: BLE001 - one bad case must not stop the sweep
        return _row(case, "failed", f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=3)}".strip(), {},
                    time.perf_counter() - t0, ran=True)


@dataclass
class SweepResult:
    """What a sweep produced: one row per case (in case order) and where the outputs are."""

    sweep: SweepFile
    rows: list[dict[str, Any]]
    out_dir: Path
    n_ran: int
    n_skipped: int
    failed: list[dict[str, Any]] = field(default_factory=list)
    table: Path | None = None
    plot: Path | None = None
    wall_s: float = 0.0


class ProgressBar:
    """``sweep NAME [#####     ] 3/6 cases  1 failed  12 s  ETA 10 s  LAST`` on stderr
    (``kind`` replaces "sweep", e.g. "dataset"; ``last`` names the case that just finished)."""

    def __init__(self, name: str, total: int, stream: Any = sys.stderr, kind: str = "sweep") -> None:
        self.name, self.total, self.stream, self.kind, self.t0 = name, total, stream, kind, time.perf_counter()

    def __call__(self, done: int, failed: int, last: str = "") -> None:
        el = time.perf_counter() - self.t0
        frac = done / self.total if self.total else 1.0
        eta = el / done * (self.total - done) if done else math.inf
        bar = "#" * int(30 * frac)
        self.stream.write(f"\r{self.kind} {self.name} [{bar:<30s}] {done}/{self.total} cases  {failed} failed  "
                          f"{el:5.0f} s  ETA {eta:5.0f} s" + (f"  {last:<24s}" if last else ""))
        if done >= self.total:
            self.stream.write("\n")
        self.stream.flush()


def _client(scheduler: str | None, n_workers: int) -> tuple[Any, Any]:
    from distributed import Client, LocalCluster

    if scheduler:
        return Client(scheduler, timeout="20s"), None
    cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address=None, silence_logs=logging.ERROR)
    return Client(cluster), cluster


def run_parallel(fn: Callable[..., Any], args: list[tuple[Any, ...]], keys: list[str], scheduler: str | None = None,
                 n_workers: int = 2) -> Iterator[tuple[tuple[Any, ...], Any, BaseException | None]]:
    """Run ``fn(*a)`` for every ``a`` in ``args`` on Dask workers; yields ``(a, result, None)`` or
    ``(a, None, exception)`` in completion order (an exception, e.g. KilledWorker, never stops the others).

    ``keys`` name the tasks (unique); ``scheduler`` an existing Dask scheduler, else a LocalCluster of
    ``n_workers`` one-thread processes, closed at the end (also when the consumer stops early).
    With no scheduler and ``n_workers <= 1`` the tasks run one after the other in this process
    (no cluster start-up: small jobs and tests).
    """
    if not args:
        return
    if scheduler is None and n_workers <= 1:
        for a in args:
            try:
                yield a, fn(*a), None
            except Exception as exc:  # noqa: BLE001 - as on a worker
                yield a, None, exc
        return
    from distributed import as_completed

    client, cluster = _client(scheduler, max(1, min(n_workers, len(args))))
    try:
        futs = {client.submit(fn, *a, key=k, pure=False, retries=0): a for a, k in zip(args, keys, strict=True)}
        for fut in as_completed(futs):
            try:
                yield futs[fut], fut.result(), None
            except Exception as exc:  # noqa: BLE001 - reported to the caller, the others go on
                yield futs[fut], None, exc
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def run_sweep(path: str | Path, out_dir: str | Path | None = None, scheduler: str | None = None,
              n_workers: int = 2, progress: Callable[[int, int], None] | bool = True, plot: bool = True,
              case_plots: bool = False) -> SweepResult:
    """Validate every case, run the unfinished ones with Dask, write the table and the plot.

    Args:
        path: sweep file.
        out_dir: sweep output directory (default ``sweeps/<name>``); case run dirs are ``<out>/<hash>/``.
        scheduler: address of an existing Dask scheduler; None starts a LocalCluster.
        n_workers: LocalCluster worker processes.
        progress: True for the stderr bar, a callable ``(done, failed)``, or False.
        plot: write ``summary.png``; case_plots: write each run's own plots.
    """
    from cosim.sweep.report import plot_sweep, write_table

    t0 = time.perf_counter()
    sw, cases, scenario_dir = expand_sweep(path)
    out = Path(out_dir) if out_dir else Path("sweeps") / sw.name
    out.mkdir(parents=True, exist_ok=True)
    rows: dict[int, dict[str, Any]] = {}
    todo: list[Case] = []
    for c in cases:
        d = out / c.hash
        if case_finished(d):
            rows[c.index] = row_from_run_dir(c, d)
        else:
            todo.append(c)
    bar: Callable[[int, int], None] | None
    bar = ProgressBar(sw.name, len(todo)) if progress is True else (progress or None)
    n_failed = 0
    if bar and todo:
        bar(0, 0)
    side_by_side = scheduler is not None or (n_workers > 1 and len(todo) > 1)
    for job, row, exc in run_parallel(run_case, [(c, str(scenario_dir), str((out / c.hash).resolve()), case_plots,
                                                  side_by_side) for c in todo],
                                    [f"slosh-case-{c.hash}" for c in todo], scheduler, n_workers):
        c = job[0]
        if exc is not None:
            row = _row(c, "failed", f"{type(exc).__name__}: {exc}", {}, 0.0, ran=True)
        rows[c.index] = row
        n_failed += row["status"] != "complete"
        if bar:
            bar(len(rows) - (len(cases) - len(todo)), n_failed)
    ordered = [rows[c.index] for c in cases]
    res = SweepResult(sw, ordered, out, len(todo), len(cases) - len(todo),
                      [r for r in ordered if r["status"] != "complete"])
    res.table = write_table(ordered, out, sw.axis_names(), sw.metrics)
    if plot:
        try:
            res.plot = plot_sweep(ordered, sw, out / "summary.png")
        except Exception as exc:  # a plot is a convenience: never lose the table over it
            print(f"sweep plot: failed: {exc}", file=sys.stderr)
    try:
        from cosim.analysis.html_report import write_sweep_report

        write_sweep_report(out, sw.name, ordered, sw.axis_names(), sw.metrics)
    except Exception as exc:  # as the plot
        print(f"sweep report.html: failed: {exc}", file=sys.stderr)
    res.wall_s = time.perf_counter() - t0
    return res
