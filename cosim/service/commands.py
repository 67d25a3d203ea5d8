"""The service's command-line side: ``serve``, ``submit``, ``status``, ``cancel``, ``jobs``.

``cosim.cli`` registers these; each ``cmd_*`` returns an exit code (0 ok, 1 failed or
unreachable, 2 bad input).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Any

DEFAULT_DIR = "slosh-service"


def _service_dir(a: argparse.Namespace) -> Path:
    return Path(a.dir or os.environ.get("SLOSH_COSIM_SERVICE_DIR") or DEFAULT_DIR)


def add_connection_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--endpoint", help="command endpoint tcp://HOST:PORT (default: from --dir's service.json, "
                                      "$SLOSH_COSIM_ENDPOINT, or tcp://127.0.0.1:5570)")
    p.add_argument("--dir", help=f"service directory to read service.json from (default $SLOSH_COSIM_SERVICE_DIR "
                                 f"or ./{DEFAULT_DIR})")
    p.add_argument("--timeout", type=float, default=10.0, help="reply timeout [s]")
    p.add_argument("--json", action="store_true", help="print replies as JSON")


def add_serve_args(p: argparse.ArgumentParser) -> None:
    from cosim.service import DEFAULT_PORT

    p.add_argument("--dir", help=f"service directory: job table, run directories (default $SLOSH_COSIM_SERVICE_DIR "
                                 f"or ./{DEFAULT_DIR})")
    p.add_argument("--host", default="127.0.0.1", help="bind address (default loopback)")
    p.add_argument("--port", type=int, default=DEFAULT_PORT, help="command port; 0 = any free port")
    p.add_argument("--pub-port", type=int, help="event (PUB) port (default port + 1)")
    p.add_argument("--workers", type=int, default=max(1, (os.cpu_count() or 2)), help="jobs running at once")
    p.add_argument("--allow-remote", action="store_true", help="allow a non-loopback --host (needs a token)")
    p.add_argument("--token-file", help="file holding the shared-secret token (default $SLOSH_COSIM_TOKEN, else "
                                        "DIR/token, created with mode 0600 at first start)")
    p.add_argument("--jobs-root", help="the only directory submitted jobs may read or write files in "
                                       "(default: the current directory)")
    p.add_argument("--allow-solver-commands", nargs="*", metavar="EXE",
                   help="let submitted scenarios launch external solvers: the built-in solver server, and "
                        "`command:`s whose executable is one of EXE (default: no process may be started)")
    p.add_argument("--allow-root", action="store_true", help="run even as root (the jobs then run as root)")
    p.add_argument("--http", metavar="[HOST:]PORT", help="also serve the web dashboard there (loopback unless "
                                                          "--allow-remote; 0 = any free port)")


def _endpoints(a: argparse.Namespace) -> tuple[str, str | None]:
    from cosim.service.client import DEFAULT_ENDPOINT, endpoints_from_dir

    if a.endpoint:
        return a.endpoint, None
    d = _service_dir(a)
    if (d / "service.json").is_file():
        return endpoints_from_dir(d)
    return os.environ.get("SLOSH_COSIM_ENDPOINT", DEFAULT_ENDPOINT), None


def _client(a: argparse.Namespace) -> Any:
    from cosim.service.client import ServiceClient, token_from_dir

    token = os.environ.get("SLOSH_COSIM_TOKEN") or token_from_dir(_service_dir(a))
    return ServiceClient(_endpoints(a)[0], token=token, timeout_s=a.timeout)


def _line(j: dict[str, Any]) -> str:
    prog = ""
    if j["state"] == "running" and j.get("stop_time_s"):
        eta = f"ETA {j['eta_s']:.1f} s" if j.get("eta_s") is not None else "ETA ?"
        rate = f"{j['rate']:.1f}x" if j.get("rate") else "?x"
        prog = f"  {j['t_s']:.2f}/{j['stop_time_s']:.2f} s  {rate} real time  {eta}"
    msg = f"  {j['message']}" if j.get("message") else ""
    return f"{j['id']}  {j['state']:10s} {j['name']}{prog}{msg}"


def _guard(fn: Any) -> Any:
    def wrapped(a: argparse.Namespace) -> int:
        from cosim.service.client import ServiceError, ServiceTimeout

        try:
            return int(fn(a))
        except ServiceTimeout as exc:
            print(f"no reply: {exc} (is `slosh-cosim serve` running?)", file=sys.stderr)
            return 1
        except ServiceError as exc:
            print(f"service: {exc.code}: {exc}", file=sys.stderr)
            return 2 if exc.code in ("bad-scenario", "invalid", "unknown-job", "forbidden") else 1
    return wrapped


def cmd_serve(a: argparse.Namespace) -> int:
    from cosim.service.server import ServiceConfig, ServiceConfigError, main_serve

    token = Path(a.token_file).read_text().strip() if a.token_file else os.environ.get("SLOSH_COSIM_TOKEN")
    cfg = ServiceConfig(_service_dir(a), host=a.host, port=a.port, pub_port=a.pub_port, token=token or None,
                        allow_remote=a.allow_remote, max_workers=a.workers,
                        jobs_root=Path(a.jobs_root) if a.jobs_root else None,
                        allow_solver_commands=a.allow_solver_commands is not None,
                        solver_commands=tuple(a.allow_solver_commands or ()), allow_root=a.allow_root)
    from cosim.dashboard.server import HttpAddressError

    try:
        return main_serve(cfg, a.http)
    except (ServiceConfigError, HttpAddressError) as exc:
        print(f"serve: {exc}", file=sys.stderr)
        return 2


@_guard
def cmd_submit(a: argparse.Namespace) -> int:
    from cosim.service.client import watch

    c = _client(a)
    jobs = []
    for f in a.scenarios:
        p = Path(f)
        if a.by_path:
            job = c.submit_path(p, name=a.name, plot=not a.no_plot)
        else:
            if not p.is_file():
                raise FileNotFoundError(2, "no such file", str(p))
            job = c.submit_yaml(p.read_text(), scenario_dir=str(p.resolve().parent), name=a.name,
                                plot=not a.no_plot)
        jobs.append(job)
        print(json.dumps(job) if a.json else job["id"])
    if a.wait:
        finals = []
        events = _endpoints(a)[1]
        for job in jobs:
            if a.follow and events:
                for ev in watch(events, job["id"], timeout_s=a.wait_timeout):
                    if ev.type == "progress":
                        sys.stderr.write(f"\r{job['id']} {ev.t_s:7.2f}/{ev.stop_time_s:.2f} s "
                                         f"{ev.rate or 0:6.1f}x ETA {ev.eta_s or 0:5.1f} s")
                sys.stderr.write("\n")
            finals.append(c.wait(job["id"], timeout_s=a.wait_timeout))
        for j in finals:
            print(_line(j))
        return 0 if all(j["state"] == "complete" for j in finals) else 1
    return 0


@_guard
def cmd_status(a: argparse.Namespace) -> int:
    c = _client(a)
    res = c.result(a.job_id)
    j = res["job"]
    if a.json:
        print(json.dumps(res if a.metrics else j, indent=2))
        return 0
    print(_line(j))
    print(f"  run directory: {res['run_dir']}")
    if a.metrics and res.get("metrics"):
        for k, v in res["metrics"].items():
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                print(f"  {k:32s} {v:.6g}")
    return 0


@_guard
def cmd_cancel(a: argparse.Namespace) -> int:
    j = _client(a).cancel(a.job_id)
    print(json.dumps(j) if a.json else _line(j))
    return 0


@_guard
def cmd_jobs(a: argparse.Namespace) -> int:
    jobs = _client(a).jobs(a.state, a.limit)
    if a.json:
        print(json.dumps(jobs, indent=2))
    else:
        for j in jobs:
            print(_line(j))
    return 0
