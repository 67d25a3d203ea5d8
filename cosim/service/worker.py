"""One job in one spawned process: parse, run into the job's run directory, report back.

The worker talks to the service through its own one-way :func:`multiprocessing.Pipe` (a
killed worker can only break its own pipe, never a lock shared with other workers) with two
message types:

- :class:`Progress` at most every ``PROGRESS_EVERY_S``;
- :class:`Done` once at the end (metrics of JSON types only).

The service watches the process's exit code: a worker that dies without ``done`` fails its job
("worker process died (signal 9)"). A worker whose service went away stops itself.
"""

from __future__ import annotations

import math
import os
import signal
import sys
from dataclasses import dataclass, field
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

PROGRESS_EVERY_S = 0.2
"""Smallest wall-clock interval between two progress messages [s]."""


@dataclass(frozen=True)
class Progress:
    """How far the job's run is: simulated time [s] of ``stop_time_s`` after ``wall_s`` [s]."""

    t_s: float
    stop_time_s: float
    wall_s: float


@dataclass(frozen=True)
class Done:
    """The job's end: run status (``complete``, ``incomplete``, ``failed``), message, metrics
    (JSON types; ``expectations`` among them)."""

    status: str
    message: str
    metrics: dict[str, Any] = field(default_factory=dict)


def _plain(metrics: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in metrics.items():
        if isinstance(v, bool) or v is None or isinstance(v, (int, str)):
            out[k] = v
        elif isinstance(v, float) or hasattr(v, "__float__"):
            f = float(v)
            out[k] = f if math.isfinite(f) else None
        elif isinstance(v, (list, dict)):
            out[k] = v
        else:
            out[k] = str(v)
    return out


def run_job(scenario_yaml: str, scenario_dir: str, run_dir: str, conn: Connection, plot: bool = True,
            one_process: bool = False) -> None:
    """Entry point of the worker process (``multiprocessing`` spawn target); ``one_process``:
    keep the run's observation chain in this process (jobs run side by side)."""
    parent = os.getppid()
    signal.signal(signal.SIGTERM, lambda *_: os._exit(128 + signal.SIGTERM))  # cancel: stop now
    from cosim.api import RunOptions, run_loaded
    from cosim.config.scenario import parse_scenario

    last = [-math.inf]

    def progress(t: float, stop: float, wall: float) -> None:
        if os.getppid() != parent:  # the service died: do not run on as an orphan
            os._exit(3)
        if wall - last[0] >= PROGRESS_EVERY_S or t >= stop:
            last[0] = wall
            conn.send(Progress(float(t), float(stop), float(wall)))

    try:
        sc = parse_scenario(scenario_yaml, "<job>")
        res = run_loaded(sc, scenario_yaml, Path(scenario_dir), RunOptions(out_dir=Path(run_dir), plot=plot,
                                                                          progress=progress, overwrite=True,
                                                                          one_process=one_process),
                         source="<service job>")
        expectations = [{"metric": n, "passed": ok, "message": m} for n, ok, m in res.expectations]
        conn.send(Done(res.status, res.message, {**_plain(res.metrics), "expectations": expectations}))
    except BaseException as exc:  # noqa: BLE001 - everything is reported to the service
        conn.send(Done("failed", f"{type(exc).__name__}: {exc}"))
    conn.close()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)  # the run directory is written and closed: skip the slow interpreter teardown
