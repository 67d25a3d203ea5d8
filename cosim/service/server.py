"""``slosh-cosim serve``: the job service loop (one thread, ZeroMQ poller with timeouts).

Sockets: a ROUTER for commands (clients use REQ; one JSON frame per request, one per reply)
and a PUB for events (topic ``job.<id>``). Bound to loopback by default; binding any other
address needs ``allow_remote``. Every request must carry the shared-secret token, loopback
included (any local user can reach a loopback port): the configured one, or the one the
service writes at first start to ``<dir>/token`` with mode 0600, so that file permissions decide
which local users may submit (the PUB socket carries only progress and states, no token and
no scenario text).

What a submitted scenario may do (:func:`check_submission`): read and write files only inside
the jobs root (``jobs_root``: the scenario file and every ``*_file`` / ``*_dir`` option,
parameter file and FMU it names, relative ones resolved against ``scenario_dir``, symlinks
resolved; whoever may write into the jobs root decides what runs; errors about a file given
by path name its lines, never its content); start no process
(the external backends' ``launch`` and ``command``) unless the service was started with
``allow_solver_commands``, and then only commands whose executable is in ``solver_commands``.
The service refuses to run as root unless ``allow_root`` (its jobs would run with root's
rights).

Jobs run one per spawned worker process (:mod:`cosim.service.worker`), at most
``max_workers`` at a time, queued in submission order. The loop reaps workers by exit code:
a worker killed by a signal fails its job with "worker process died (signal N)"; the service
keeps serving. Cancelling terminates the worker (SIGTERM). Restart policy: see
:mod:`cosim.service.jobs`.

Service directory layout: ``jobs.sqlite`` (the job table), ``runs/<job id>/`` (run
directories), ``service.json`` (the bound endpoints and pid, while the service runs).
"""

from __future__ import annotations

import ipaddress
import json
import multiprocessing as mp
import os
import pickle
import signal
import socket
import sys
import threading
import time
from dataclasses import dataclass, field
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

import zmq

from cosim.run.record import write_atomic
from cosim.service import DEFAULT_PORT
from cosim.service.jobs import JobStore, utc_now
from cosim.service.protocol import (
    MAX_MESSAGE_BYTES,
    Cancel,
    JobInfo,
    ListJobs,
    Ping,
    ProgressEvent,
    ProtocolError,
    Result,
    Status,
    Submit,
    decode_request,
    encode,
    error_reply,
    ok_reply,
)
from cosim.service.worker import Done, Progress

"""Default command port; events are published on the next port."""

WORKER_THREAD_ENV = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
"""Set to 1 for the workers unless already set: one job per core, no BLAS oversubscription
(what Dask's nanny does for the sweep workers)."""

POLL_MS = 100
"""Poller timeout of the service loop [ms]: the longest a worker exit or a stop waits."""


class ServiceConfigError(ValueError):
    """A service configuration that must not start (e.g. a non-loopback bind without a token)."""


def is_loopback(host: str) -> bool:
    """True for ``localhost`` and addresses in 127.0.0.0/8 or ``::1``."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


@dataclass
class ServiceConfig:
    """Where and how the service runs.

    Attributes:
        directory: service directory (job table, run directories, service.json).
        host: bind address; loopback unless ``allow_remote``.
        port: command port (0 = a free port, written to service.json).
        pub_port: event port (None = ``port + 1``, or a free one when ``port`` is 0).
        token: shared secret checked on every request; None: the one in ``<directory>/token``
            (created with mode 0600 at first start). A non-loopback ``host`` needs an explicit
            one of at least 16 characters.
        allow_remote: explicit consent to bind a non-loopback address.
        max_workers: jobs running at once (worker processes).
        max_message_bytes: largest accepted request [bytes].
        jobs_root: the only directory submitted jobs may read or write files in (None: the
            current directory).
        allow_solver_commands: submitted scenarios may launch external solvers.
        solver_commands: with it, the executables a scenario's ``command`` may start (names
            looked up on PATH, or paths); empty: only the built-in solver server.
        allow_root: run even as root (the jobs then run as root).
    """

    directory: Path
    host: str = "127.0.0.1"
    port: int = DEFAULT_PORT
    pub_port: int | None = None
    token: str | None = None
    allow_remote: bool = False
    max_workers: int = 2
    max_message_bytes: int = MAX_MESSAGE_BYTES
    jobs_root: Path | None = None
    allow_solver_commands: bool = False
    solver_commands: tuple[str, ...] = ()
    allow_root: bool = False

    def check(self) -> None:
        if hasattr(os, "geteuid") and os.geteuid() == 0 and not self.allow_root:
            raise ServiceConfigError("refusing to run as root: submitted jobs would run with root's rights; run the "
                                     "service as an unprivileged user, or pass --allow-root")
        if self.solver_commands and not self.allow_solver_commands:
            raise ServiceConfigError("solver commands given without --allow-solver-commands")
        if not is_loopback(self.host):
            if not self.allow_remote:
                raise ServiceConfigError(f"--host {self.host}: not a loopback address; binding it needs --allow-remote "
                                         "and a token (SLOSH_COSIM_TOKEN)")
            if not self.token or len(self.token) < 16:
                raise ServiceConfigError(f"--host {self.host}: a non-loopback bind needs a shared-secret token of at "
                                         "least 16 characters (SLOSH_COSIM_TOKEN or --token-file)")
        if self.max_workers < 1:
            raise ServiceConfigError(f"--workers {self.max_workers}: at least 1")


@dataclass
class _Running:
    proc: Any  # multiprocessing.Process (spawn context)
    conn: Connection
    started_wall: float
    t_s: float = 0.0
    stop_time_s: float = 0.0
    wall_s: float = 0.0
    done: Done | None = None
    cancelled: bool = False
    last_db_write: float = field(default_factory=time.monotonic)

    @property
    def rate(self) -> float | None:
        return self.t_s / self.wall_s if self.wall_s > 0 and self.t_s > 0 else None

    @property
    def eta_s(self) -> float | None:
        r = self.rate
        return (self.stop_time_s - self.t_s) / r if r else None


class Service:
    """The job service. ``bind()`` then ``serve_forever()`` (or ``run()`` for both)."""

    def __init__(self, config: ServiceConfig) -> None:
        config.check()
        self.cfg = config
        self.dir = Path(config.directory).resolve()
        self.runs = self.dir / "runs"
        self.runs.mkdir(parents=True, exist_ok=True)
        self.token = config.token or service_token(self.dir)
        self.jobs_root = Path(config.jobs_root or Path.cwd()).resolve()
        self.store = JobStore(self.dir / "jobs.sqlite")
        for var in WORKER_THREAD_ENV:  # inherited by the spawned workers
            os.environ.setdefault(var, "1")
        self.recovered = self.store.recover()
        self.running: dict[str, _Running] = {}
        self.exiting: list[Any] = []  # worker processes that sent their result and are exiting
        self.ctx = zmq.Context()
        self.mp = mp.get_context("spawn")
        self._stop = threading.Event()
        self.endpoint = self.events_endpoint = ""

    # --- sockets ------------------------------------------------------------------------

    def bind(self) -> tuple[str, str]:
        """Bind the ROUTER and PUB sockets; returns their endpoints and writes service.json."""
        host = f"[{self.cfg.host}]" if ":" in self.cfg.host else self.cfg.host
        self.router = self.ctx.socket(zmq.ROUTER)
        self.router.setsockopt(zmq.LINGER, 0)
        self.router.setsockopt(zmq.MAXMSGSIZE, 8 * self.cfg.max_message_bytes)  # hard cap: drops the peer
        self.router.setsockopt(zmq.ROUTER_MANDATORY, 0)
        if ":" in self.cfg.host:
            self.router.setsockopt(zmq.IPV6, 1)
        self.pub = self.ctx.socket(zmq.PUB)
        self.pub.setsockopt(zmq.LINGER, 0)
        self.pub.setsockopt(zmq.SNDHWM, 10000)
        if ":" in self.cfg.host:
            self.pub.setsockopt(zmq.IPV6, 1)
        self.router.bind(f"tcp://{host}:{self.cfg.port if self.cfg.port else '*'}")
        self.endpoint = self.router.getsockopt_string(zmq.LAST_ENDPOINT)
        pub_port = self.cfg.pub_port
        if pub_port is None:
            pub_port = self.cfg.port + 1 if self.cfg.port else 0
        self.pub.bind(f"tcp://{host}:{pub_port if pub_port else '*'}")
        self.events_endpoint = self.pub.getsockopt_string(zmq.LAST_ENDPOINT)
        write_atomic(self.dir / "service.json", json.dumps({
            "v": 1, "endpoint": self.endpoint, "events": self.events_endpoint, "pid": os.getpid(),
            "host": socket.gethostname(), "started_utc": utc_now(), "token_required": True,
            "token_file": None if self.cfg.token else str(self.dir / TOKEN_FILE),
            "max_workers": self.cfg.max_workers}, indent=2))
        return self.endpoint, self.events_endpoint

    def stop(self) -> None:
        """Ask the loop to stop (thread- and signal-safe)."""
        self._stop.set()

    def run(self) -> None:
        self.bind()
        self.serve_forever()

    def serve_forever(self) -> None:
        """The loop: requests, worker reaping, scheduling, until :meth:`stop` or SIGTERM/SIGINT."""
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGTERM, signal.SIGINT):
                signal.signal(sig, lambda *_: self._stop.set())
        poller = zmq.Poller()
        poller.register(self.router, zmq.POLLIN)
        try:
            self._schedule()
            while not self._stop.is_set():
                events = dict(poller.poll(POLL_MS))
                if self.router in events:
                    for _ in range(100):  # drain, but keep reaping under a flood
                        try:
                            frames = self.router.recv_multipart(zmq.NOBLOCK)
                        except zmq.Again:
                            break
                        self._on_frames(frames)
                self._reap()
                self._schedule()
        finally:
            self._shutdown()

    def _shutdown(self) -> None:
        for job_id, r in list(self.running.items()):
            r.proc.terminate()
            r.proc.join(2.0)
            if r.proc.is_alive():
                r.proc.kill()
                r.proc.join(1.0)
            self._finish(job_id, "failed", "service stopped while the job was running", None)
        for p in self.exiting:
            p.join(1.0)
        self.router.close(0)
        self.pub.close(0)
        self.ctx.term()
        (self.dir / "service.json").unlink(missing_ok=True)
        self.store.close()

    # --- requests -----------------------------------------------------------------------

    def _on_frames(self, frames: list[bytes]) -> None:
        if len(frames) >= 3 and frames[1] == b"":
            envelope, body = frames[:2], frames[2:]  # REQ client
        else:
            envelope, body = frames[:1], frames[1:]  # DEALER client
        if len(body) != 1:
            reply = error_reply("bad-message", f"one frame per request, got {len(body)}")
        else:
            reply = self._handle(body[0])
        try:
            self.router.send_multipart(envelope + [encode(reply)], zmq.NOBLOCK)
        except zmq.ZMQError:
            pass  # the peer went away: nothing to answer

    def _handle(self, frame: bytes) -> dict[str, Any]:
        try:
            req = decode_request(frame, self.cfg.max_message_bytes, token=self.token)
            if isinstance(req, Ping):
                from cosim import __version__

                return ok_reply(service="slosh-cosim", version=__version__, running=len(self.running),
                                max_workers=self.cfg.max_workers)
            if isinstance(req, Submit):
                return self._submit(req)
            if isinstance(req, ListJobs):
                return ok_reply(jobs=[self._live(j).model_dump(mode="json")
                                      for j in self.store.list(req.state, req.limit)])
            job = self._job(req.job_id)
            if isinstance(req, Status):
                return ok_reply(job=job.model_dump(mode="json"))
            if isinstance(req, Cancel):
                return self._cancel(job)
            if isinstance(req, Result):
                metrics = self.store.metrics(job.id)
                return ok_reply(job=job.model_dump(mode="json"), run_dir=job.run_dir, metrics=metrics)
            raise ProtocolError("invalid", f"unhandled request type {type(req).__name__}")
        except ProtocolError as exc:
            return error_reply(exc.code, exc.message)
        except Exception as exc:  # noqa: BLE001 - never let a request crash the service
            return error_reply("internal", f"{type(exc).__name__}: {exc}")

    def _job(self, job_id: str) -> JobInfo:
        job = self.store.get(job_id)
        if job is None:
            raise ProtocolError("unknown-job", f"job_id: no job {job_id!r}")
        return self._live(job)

    def _live(self, job: JobInfo) -> JobInfo:
        """The stored job with the in-memory progress of its worker, if running."""
        r = self.running.get(job.id)
        if r is None:
            return job
        return job.model_copy(update={"t_s": r.t_s, "stop_time_s": r.stop_time_s or job.stop_time_s, "rate": r.rate,
                                      "eta_s": r.eta_s, "pid": r.proc.pid})

    def _submit(self, req: Submit) -> dict[str, Any]:
        from cosim.config.scenario import ScenarioError, parse_scenario, read_text_file

        if (req.scenario_yaml is None) == (req.scenario_path is None):
            raise ProtocolError("invalid", "submit: give exactly one of scenario_yaml and scenario_path")
        root = self.jobs_root
        if req.scenario_path is not None:
            p = confined(root, root, req.scenario_path, "scenario_path")
            if not _is_file(p):
                raise ProtocolError("bad-scenario", "scenario_path: no such file in the service's jobs root")
            try:
                text = read_text_file(p, ScenarioError)
            except ScenarioError as exc:
                raise ProtocolError("bad-scenario", str(exc)) from None
            where, sdir = str(p), p.parent
        else:
            text, where, sdir = req.scenario_yaml or "", "<submitted scenario>", root
        if req.scenario_dir is not None:  # only where relative file names resolve: those are confined below
            sdir = Path(req.scenario_dir) if Path(req.scenario_dir).is_absolute() else root / req.scenario_dir
        try:
            sc = parse_scenario(text, where)
        except ScenarioError as exc:
            if req.scenario_path is None:  # the client's own text: the full problem list
                raise ProtocolError("bad-scenario", str(exc)) from None
            # a file on the service's machine: where the problems are, never what the file says
            lines = sorted({str(line) for line, _, _ in exc.problems if line})
            raise ProtocolError("bad-scenario", f"scenario_path: {where}: not a valid scenario ({len(exc.problems)} "
                                                f"problem(s), at line(s) {', '.join(lines) or '?'}); run `slosh-cosim "
                                                f"validate` on it for the details") from None
        if check_submission(text, sdir, root, self.cfg) == 0:
            sdir = root  # names no file: a client's own directory (maybe on another machine) is of no use
        else:  # its files are inside the jobs root: check them now, not when the job runs
            try:
                parse_scenario(text, where, sdir)
            except ScenarioError as exc:
                raise ProtocolError("bad-scenario", "; ".join(f"line {ln}: {loc}: {msg.split(': ', 1)[0]}"
                                                              for ln, loc, msg in exc.problems)) from None
        job = self.store.add(req.name or sc.name, text, str(sdir), self.runs, sc.stop_time_s, req.plot)
        self._publish(job.id, "state", "queued")
        return ok_reply(job=job.model_dump(mode="json"))

    def _cancel(self, job: JobInfo) -> dict[str, Any]:
        if job.state == "queued":
            self._finish(job.id, "cancelled", "cancelled before it started", None)
        elif job.state == "running" and job.id in self.running:
            r = self.running[job.id]
            r.cancelled = True
            r.proc.terminate()
        else:
            raise ProtocolError("not-cancellable", f"job {job.id} is {job.state}: nothing to cancel")
        return ok_reply(job=self._job(job.id).model_dump(mode="json"))

    # --- workers ------------------------------------------------------------------------

    def _schedule(self) -> None:
        if len(self.running) >= self.cfg.max_workers:
            return
        from cosim.service.worker import run_job

        for row in self.store.queued()[: self.cfg.max_workers - len(self.running)]:
            reader, writer = self.mp.Pipe(duplex=False)
            proc = self.mp.Process(target=run_job, name=f"slosh-job-{row['id']}", daemon=True,
                                   args=(row["scenario_yaml"], row["scenario_dir"], row["run_dir"], writer,
                                         bool(row["plot"]), self.cfg.max_workers > 1))
            proc.start()
            writer.close()
            self.running[row["id"]] = _Running(proc, reader, time.monotonic(), stop_time_s=row["stop_time_s"])
            self.store.update(row["id"], state="running", started_utc=utc_now(), pid=proc.pid)
            self._publish(row["id"], "state", "running")

    def _drain(self, job_id: str, r: _Running) -> None:
        """Take the worker's messages (:class:`cosim.service.worker.Progress`, ``Done``)."""
        try:
            while r.conn.poll(0):
                msg = r.conn.recv()
                if isinstance(msg, Progress):
                    r.t_s, r.stop_time_s, r.wall_s = msg.t_s, msg.stop_time_s, msg.wall_s
                    self._publish(job_id, "progress", "running", r)
                elif isinstance(msg, Done):
                    r.done = msg
        except (EOFError, OSError, pickle.UnpicklingError):
            pass  # a dead worker's half message: its exit code tells the rest

    def _reap(self) -> None:
        self.exiting = [p for p in self.exiting if p.is_alive()]  # reap finished workers' processes
        for job_id, r in list(self.running.items()):
            self._drain(job_id, r)
            if r.done is not None and not r.cancelled:  # the result is in: finish now, let the process exit
                self.exiting.append(r.proc)
                self._finish(job_id, r.done.status, r.done.message, r.done.metrics, r)
                continue
            if r.proc.is_alive():
                if time.monotonic() - r.last_db_write > 2.0:
                    self.store.update(job_id, t_s=r.t_s)
                    r.last_db_write = time.monotonic()
                continue
            r.proc.join(0.1)
            self._drain(job_id, r)
            code = r.proc.exitcode
            if r.cancelled:
                self._finish(job_id, "cancelled", "cancelled by request (worker terminated)", None, r)
            elif r.done is not None:
                self._finish(job_id, r.done.status, r.done.message, r.done.metrics, r)
            elif code is not None and code < 0:
                self._finish(job_id, "failed", f"worker process died (signal {-code})", None, r)
            else:
                self._finish(job_id, "failed", f"worker process exited with code {code} without a result", None, r)

    def _finish(self, job_id: str, state: str, message: str, metrics: dict[str, Any] | None,
                r: _Running | None = None) -> None:
        fields: dict[str, Any] = {"state": state, "message": message, "finished_utc": utc_now(), "pid": None}
        if metrics is not None:
            fields["metrics"] = metrics
        if r is not None:
            fields["t_s"] = r.t_s
            r.conn.close()
        self.store.update(job_id, **fields)
        self.running.pop(job_id, None)
        self._publish(job_id, "state", state, r, message)

    def _publish(self, job_id: str, kind: str, state: str, r: _Running | None = None, message: str = "") -> None:
        ev = ProgressEvent(type=kind, job_id=job_id, state=state, message=message,
                           t_s=r.t_s if r else 0.0, stop_time_s=r.stop_time_s if r else 0.0,
                           rate=r.rate if r else None, eta_s=r.eta_s if r else None)
        try:
            self.pub.send_multipart([f"job.{job_id}".encode(), encode(ev)], zmq.NOBLOCK)
        except zmq.ZMQError:
            pass


TOKEN_FILE = "token"
"""The service's token file in its directory (mode 0600: who can read it may submit)."""


def service_token(directory: Path) -> str:
    """The token in ``<directory>/token``, created (random, mode 0600) if there is none; a
    token file that others can read or write is refused."""
    import secrets
    import stat

    path = directory / TOKEN_FILE
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except FileExistsError:
        mode = path.stat().st_mode
        if mode & (stat.S_IRWXG | stat.S_IRWXO):
            raise ServiceConfigError(f"{path}: readable or writable by others (mode {stat.filemode(mode)}); "
                                     f"chmod 600 it or delete it for a new one") from None
        token = path.read_text().strip()
        if len(token) < 16:
            raise ServiceConfigError(f"{path}: the token must be at least 16 characters") from None
        return token
    token = secrets.token_urlsafe(32)
    with os.fdopen(fd, "w") as f:
        f.write(token + "\n")
    return token


def confined(root: Path, base: Path, path: str, what: str) -> Path:
    """``path`` (relative to ``base``) resolved, symlinks included; a ProtocolError naming
    ``what`` (never the file's content) unless it lies inside ``root``."""
    try:
        p = Path(path)
        resolved = (p if p.is_absolute() else base / p).resolve()
    except (OSError, ValueError) as exc:  # too long, a NUL byte, a symlink loop
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else "not a usable path"
        raise ProtocolError("forbidden", f"{what}: {reason}") from None
    if resolved != root and root not in resolved.parents:
        raise ProtocolError("forbidden", f"{what}: outside the service's jobs root {root} (symlinks resolved)")
    return resolved


def _is_file(p: Path) -> bool:
    try:
        return p.is_file()
    except OSError:
        return False


_LAUNCHING = ("external-files", "external-zmq")
"""Backends that launch a solver process (``launch: true``, the default, or ``command``)."""


def check_submission(text: str, scenario_dir: Path, root: Path, cfg: ServiceConfig) -> int:
    """What a submitted scenario may do (module docstring); ProtocolError ``forbidden`` otherwise.
    Returns how many files or directories it names (each inside the jobs root)."""
    from cosim.common.yamlio import load_yaml

    data = load_yaml(text) or {}
    fluid = data.get("fluid") or {}
    if isinstance(fluid, dict) and fluid.get("backend") in _LAUNCHING and fluid.get("launch", True):
        if not cfg.allow_solver_commands:
            raise ProtocolError("forbidden", f"fluid.launch: backend {fluid['backend']} would start a solver process; "
                                             "this service does not let submitted scenarios start processes "
                                             "(serve --allow-solver-commands); use launch: false with a running solver")
        command = fluid.get("command")
        if command:
            first = str(command[0]) if isinstance(command, list) and command else ""
            exe = _executable(sys.executable if first == "{python}" else first)
            if exe is None or exe not in {_executable(c) for c in cfg.solver_commands}:
                raise ProtocolError("forbidden", "fluid.command: its executable is not in the service's allow-list "
                                                 "(serve --allow-solver-commands EXE ...)")
    observer = data.get("observer") or {}
    for i, item in enumerate(observer.get("run") or [] if isinstance(observer, dict) else []):
        if isinstance(item, dict) and ":" in str(item.get("name", "")):
            raise ProtocolError("forbidden", f"observer.run[{i}].name: a submitted scenario may not import code "
                                             "(module:Class); install the observer as a plugin package instead")
    if isinstance(fluid, dict) and fluid.get("run_as_user") is not None and not cfg.allow_solver_commands:
        raise ProtocolError("forbidden", "fluid.run_as_user: a submitted scenario may not choose the user its solver "
                                         "runs as (the service's SLOSH_OPENFOAM_USER decides; serve "
                                         "--allow-solver-commands lifts this)")
    files = _file_options(data)
    for where, value in files:
        confined(root, scenario_dir, value, where)
    return len(files)


def _executable(name: str) -> str | None:
    """The real path of an executable given by name (looked up on PATH) or path, or None."""
    import shutil

    found = shutil.which(name)
    return os.path.realpath(found) if found else None


def _file_options(data: dict[str, Any]) -> list[tuple[str, str]]:
    """(field, path) of every file or directory a scenario names: ``fluid.*_file``,
    ``fluid.*_dir`` (the solvers' own options too), a ``vehicle.fmu`` other than the built-in
    one and ``observer.model_params_files.*``."""
    out: list[tuple[str, str]] = []

    def walk(prefix: str, d: Any) -> None:
        if isinstance(d, dict):
            for k, v in d.items():
                key = f"{prefix}.{k}"
                if isinstance(v, str) and (str(k).endswith("_file") or str(k).endswith("_dir")):
                    out.append((key, v))
                else:
                    walk(key, v)

    walk("fluid", data.get("fluid"))
    vehicle = data.get("vehicle")
    fmu = vehicle.get("fmu") if isinstance(vehicle, dict) else None
    if isinstance(fmu, str) and fmu != "builtin":  # native code the worker loads: only from the jobs root
        out.append(("vehicle.fmu", fmu))
    obs = data.get("observer")
    files = obs.get("model_params_files") if isinstance(obs, dict) else None
    if isinstance(files, dict):
        out += [(f"observer.model_params_files.{k}", str(v)) for k, v in files.items()]
    return out


def main_serve(cfg: ServiceConfig, http: str | None = None) -> int:
    """Run the service in the foreground; prints the endpoints. ``http``: also serve the
    dashboard at ``[HOST:]PORT`` (:mod:`cosim.dashboard`). Returns the exit code."""
    http_sock = None
    if http is not None:
        from cosim.dashboard.server import bind_http, parse_http_address

        host, port = parse_http_address(http)
        if not is_loopback(host) and not cfg.allow_remote:
            raise ServiceConfigError(f"--http {http}: not a loopback address; binding it needs --allow-remote and a "
                                     "token (SLOSH_COSIM_TOKEN)")
        cfg.check()  # the service's own refusals first (e.g. root), then the port
        http_sock = bind_http(host, port)
    svc = Service(cfg)
    cmd, ev = svc.bind()
    dashboard = None
    try:
        if http_sock is not None:
            from cosim.dashboard.app import DashboardConfig
            from cosim.dashboard.server import start_dashboard

            dashboard = start_dashboard(DashboardConfig(cmd, ev, svc.token, svc.runs, svc.jobs_root, svc.jobs_root),
                                        http_sock)
            info = json.loads((svc.dir / "service.json").read_text())
            write_atomic(svc.dir / "service.json", json.dumps({**info, "http": dashboard.url}, indent=2))
        if svc.recovered:
            print(f"marked failed after a restart: {', '.join(svc.recovered)}", file=sys.stderr)
        print(f"slosh-cosim service: commands {cmd}, events {ev}, directory {svc.dir}, workers {cfg.max_workers}, "
              f"jobs root {svc.jobs_root}", flush=True)
        if not cfg.token:
            print(f"clients authenticate with the token in {svc.dir / TOKEN_FILE} (mode 0600)", flush=True)
        if dashboard is not None:
            print(f"dashboard: {dashboard.url}/login?token={svc.token}  (the token is the service's; "
                  "keep the URL private)", flush=True)
        svc.serve_forever()
    finally:
        if dashboard is not None:
            dashboard.stop()
    return 0
