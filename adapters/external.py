"""External fluid solvers in the lockstep loop: the coordinator end of the exchange protocol.

Registered backends (scenario ``fluid: {backend: external-zmq, serve: dmtp}``):

- ``external-files``: file-flag exchange in a directory (:mod:`cosim.adapters.transport_files`);
- ``external-zmq``: ZeroMQ REQ/REP (:mod:`cosim.adapters.transport_zmq`).

By default the adapter launches the solver itself (``python -m cosim.adapters.serve`` serving the
registered backend ``serve``, or your ``command``) with stdout and stderr going to
``solver.log`` in the exchange directory, and stops it in :meth:`ExternalFluid.close` (always,
also after a failure). With ``launch: false`` it talks to a solver that is already running.

Every failure (solver died, no answer within ``timeout_s``, garbage, an error reply, a stale or
foreign message) raises :class:`ExternalFluidError` whose message starts
``fluid <backend>: step <k> (t=<t> s): `` and ends with the tail of the solver log.
The protocol is specified in ``adapters/PROTOCOL.md``.
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import uuid
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

import cosim
from cosim.adapters import protocol as P
from cosim.adapters.registry import register
from cosim.adapters.solver_process import die_with_parent
from cosim.common.errors import SloshCosimError
from cosim.contract import RESUMABLE, Capability, FluidInit, FluidReply

REPO = Path(cosim.__file__).resolve().parents[1]
"""The folder holding the package ``cosim`` (a checkout, or site-packages): the solver's PYTHONPATH."""
LOG_NAME = "solver.log"
LOG_TAIL_LINES = 15


class ExternalFluidError(SloshCosimError):
    """An external fluid solver failed; the message names backend, step, time and the log tail."""


class ExternalOptions(BaseModel):
    """Options shared by the external backends (scenario ``fluid:`` section besides ``backend``)."""

    model_config = ConfigDict(extra="forbid")
    serve: str = Field("dmtp", description="backend the solver runs (for the built-in server: a registered name)")
    serve_options: dict[str, Any] = Field(default_factory=dict, description="that backend's own options")
    launch: bool = Field(True, description="launch the solver (false: connect to a running one)")
    command: list[str] | None = Field(
        None, description="launch command; placeholders {python} {backend} {transport} {exchange_dir} "
                          "{endpoint} {run_id} {parent_pid}; default: python -m cosim.adapters.serve ...")
    exchange_dir: str | None = Field(None, description="exchange / log directory (relative to the scenario); "
                                                       "default a fresh temporary directory")
    timeout_s: float = Field(30.0, gt=0.0, le=86400.0, description="longest wait for one step's reply [s]")
    start_timeout_s: float = Field(60.0, gt=0.0, le=86400.0,
                                   description="longest wait for the solver to start and answer hello / init [s]")
    surface_with_step: bool = Field(False, description="ask for the free surface in every step reply "
                                                       "(default: only when the sensing stage asks)")


class FilesOptions(ExternalOptions):
    """Options of ``external-files``."""


class ZmqOptions(ExternalOptions):
    """Options of ``external-zmq``."""

    endpoint: str | None = Field(None, description="ZeroMQ endpoint; launch: the coordinator binds it (default "
                                                   "tcp://127.0.0.1:* a free port); launch false: the solver's")


class ExternalFluid:
    """A :class:`cosim.contract.FluidAdapter` whose fluid runs in another process.

    Launch (or connect) and the hello exchange happen on construction, so that
    ``capabilities`` is known before :meth:`start` (the coordinator checks it).
    """

    def __init__(self, transport: Literal["files", "zmq"], options: dict[str, Any] | None = None,
                 base_dir: Path | None = None) -> None:
        model = FilesOptions if transport == "files" else ZmqOptions
        self.options = model(**(options or {}))
        self.transport_kind = transport
        self.base_dir = Path(base_dir or Path.cwd())
        self.name = f"external-{transport}({self.options.serve})"
        self.capabilities: frozenset[str] = frozenset()
        self.state_names: tuple[str, ...] = ()
        self.run_id = f"{time.strftime('%Y%m%dT%H%M%S')}-{uuid.uuid4().hex[:12]}"
        self.seq = -1
        self.proc: subprocess.Popen[bytes] | None = None
        self.peer_pid: int | None = None
        self._log_file: Any = None
        self._tmp_dir = self.options.exchange_dir is None
        self._failed = False
        self._closed = False
        self._surface: Any = None
        self._surface_msg: Any = None
        self._truth: Any = None
        self._k, self._t = -1, 0.0
        if self._tmp_dir:
            _remove_dead_runs_dirs()
        self.dir = (Path(tempfile.mkdtemp(prefix=f"{TMP_PREFIX}{os.getpid()}-")) if self._tmp_dir
                    else (self.base_dir / str(self.options.exchange_dir)).resolve())
        self.dir.mkdir(parents=True, exist_ok=True)
        self.log_path = self.dir / LOG_NAME
        self.link: Any = None
        try:
            self._open()
            hello = self._request(P.Hello(run_id=self.run_id, seq=0, backend=self.options.serve,
                                          options=self.options.serve_options, base_dir=str(self.base_dir)),
                                  "start", self.options.start_timeout_s)
            self.capabilities = frozenset(hello.capabilities)
            self.served = hello.backend
            if hello.pid is not None and hello.host == socket.gethostname() and self.proc is None:
                self.peer_pid = hello.pid
        except BaseException:
            self._failed = True
            self.close()
            raise

    # --- process and transport -------------------------------------------------------------
    def _open(self) -> None:
        o = self.options
        if self.transport_kind == "files":
            from cosim.adapters.transport_files import FileClient

            self.link = FileClient(self.dir, self.run_id)
            endpoint = ""
        else:
            from cosim.adapters.transport_zmq import ZmqClient

            ep = getattr(o, "endpoint", None)
            if not o.launch and not ep:
                raise ExternalFluidError(f"fluid {self.name}: start: launch false needs the solver's endpoint")
            try:
                self.link = ZmqClient(ep or "tcp://127.0.0.1:*", bind=o.launch)
            except P.TransportError as exc:
                raise ExternalFluidError(f"fluid {self.name}: start: {exc}") from None
            endpoint = self.link.endpoint
        if not o.launch:
            return
        fields = {"python": sys.executable, "backend": o.serve, "transport": self.transport_kind,
                  "exchange_dir": str(self.dir), "endpoint": endpoint, "run_id": self.run_id,
                  "parent_pid": str(os.getpid())}
        if o.command:
            try:
                cmd = [part.format(**fields) for part in o.command]
            except (KeyError, IndexError, ValueError) as exc:
                raise ExternalFluidError(f"fluid {self.name}: start: command: bad placeholder {exc}; allowed: "
                                         + ", ".join("{" + k + "}" for k in fields)) from None
        else:
            cmd = [sys.executable, "-m", "cosim.adapters.serve", "--backend", o.serve,
                   "--transport", self.transport_kind, "--run-id", self.run_id, "--parent-pid", str(os.getpid())]
            cmd += (["--exchange-dir", str(self.dir)] if self.transport_kind == "files"
                    else ["--endpoint", endpoint, "--connect"])
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join([str(REPO)] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
        self._log_file = open(self.log_path, "wb")
        try:
            self.proc = subprocess.Popen(cmd, stdout=self._log_file, stderr=subprocess.STDOUT,
                                         stdin=subprocess.DEVNULL, cwd=str(self.base_dir), env=env,
                                         start_new_session=True, preexec_fn=die_with_parent)
        except OSError as exc:
            raise ExternalFluidError(f"fluid {self.name}: start: cannot launch {cmd[0]!r}: {exc}") from None

    def _alive(self) -> str | None:
        """None while the solver lives, else why it is gone."""
        if self.proc is not None:
            rc = self.proc.poll()
            if rc is not None:
                how = f"killed by signal {-rc}" if rc < 0 else f"exit code {rc}"
                return f"the solver process (pid {self.proc.pid}) died ({how})"
        elif self.peer_pid is not None:
            try:
                os.kill(self.peer_pid, 0)
            except ProcessLookupError:
                return f"the solver process (pid {self.peer_pid}) is gone"
            except PermissionError:
                pass
        return None

    def log_tail(self) -> str:
        """The last lines of the solver log (for error messages)."""
        if self.proc is None and not self.log_path.exists():
            return f"no solver log (solver not launched by slosh-cosim; {self.link.describe() if self.link else ''})"
        try:
            if self._log_file is not None:
                self._log_file.flush()
            with open(self.log_path, "rb") as f:
                f.seek(max(0, self.log_path.stat().st_size - 4000))
                lines = f.read().decode("utf-8", "replace").splitlines()[-LOG_TAIL_LINES:]
        except OSError as exc:
            return f"solver log {self.log_path}: unreadable ({exc})"
        if not lines:
            return f"solver log {self.log_path}: (empty)"
        return f"solver log {self.log_path} (last lines):\n" + "\n".join("  | " + ln for ln in lines)

    def _fail(self, where: str, what: str) -> ExternalFluidError:
        self._failed = True
        return ExternalFluidError(f"fluid {self.name}: {where}: {what}\n{self.log_tail()}")

    def _where(self) -> str:
        return f"step {self._k} (t={self._t:.4f} s)" if self._k >= 0 else f"start (t={self._t:.4f} s)"

    def _request(self, msg: Any, where: str | None = None, timeout_s: float | None = None) -> Any:
        """Send ``msg`` (its seq must be the next), wait for and validate the reply."""
        where = where or self._where()
        if where == "start":
            where = f"start (t={self._t:.4f} s)"
        timeout = timeout_s if timeout_s is not None else self.options.timeout_s
        if self._failed and not isinstance(msg, P.Stop):
            raise self._fail(where, "the exchange failed earlier; no further requests")
        self.seq = msg.seq
        try:
            self.link.send(P.encode(msg), msg.seq, timeout, self._alive)
            data = self.link.recv(msg.seq, timeout, self._alive)
            reply = P.decode(data, "reply")
        except P.PeerGone as exc:
            raise self._fail(where, f"{exc} while waiting for the {msg.type!r} reply") from None
        except P.PeerTimeout as exc:
            option = "start_timeout_s" if msg.type in ("hello", "init") else "timeout_s"
            raise self._fail(where, f"{exc}: the solver hangs or is too slow for {option} "
                                    f"(waiting for the {msg.type!r} reply)") from None
        except P.ProtocolError as exc:
            text = str(exc)
            raise self._fail(where, text if text.startswith("stale") else f"garbage from the solver: {text}") from None
        except SloshCosimError as exc:
            raise self._fail(where, str(exc)) from None
        if isinstance(reply, P.ErrorReply):
            raise self._fail(where, f"the solver reports an error: {reply.message}")
        if reply.run_id != self.run_id:
            raise self._fail(where, f"stale reply: run id {reply.run_id!r}, this run is {self.run_id!r}")
        if reply.seq != msg.seq:
            raise self._fail(where, f"stale reply: seq {reply.seq}, expected {msg.seq}")
        want = P.REPLY_TO[msg.type]
        if reply.type != want:
            raise self._fail(where, f"garbage from the solver: a {reply.type!r} reply to {msg.type!r}; "
                                    f"expected {want!r}")
        return reply

    def _next(self) -> dict[str, Any]:
        return {"run_id": self.run_id, "seq": self.seq + 1}

    def _reply(self, r: Any) -> FluidReply:
        self._surface, self._surface_msg = None, r.surface
        return FluidReply(r.loads_end.to_array(), r.loads_mean.to_array(), float(r.surface_angle_rad),
                          np.array(r.state, dtype=float), dict(r.diagnostics))

    # --- FluidAdapter --------------------------------------------------------------------------
    def start(self, init: FluidInit) -> FluidReply:
        """Send init (tank, fill, start time, macro step); returns the loads at rest."""
        self._work_dir = init.work_dir
        self._t = float(init.start_time_s)
        t = init.tank
        msg = P.Init(**self._next(), tank=P.TankSpec(a_m=t.a_m, b_m=t.b_m, length_m=t.length_m,
                                                     rho_kgpm3=t.rho_kgpm3, g_mps2=t.g_mps2),
                     fill=float(init.fill), start_time_s=float(init.start_time_s),
                     macro_step_s=float(init.macro_step_s))
        r = self._request(msg, "start", self.options.start_timeout_s)
        self.state_names = tuple(r.state_names)
        self._truth = None
        if r.truth is not None:  # the served pendulum, checked as any parameter set is
            from cosim.common.errors import ParameterError
            from cosim.pendulum.models import make_model
            from cosim.pendulum.params import params_from_dict

            try:
                self._truth = make_model(r.truth.kind, init.tank, init.fill,
                                         params_from_dict(r.truth.kind, dict(r.truth.params), "truth."))
            except (ParameterError, ValueError) as exc:
                raise self._fail(self._where(), f"the solver's truth model is not a valid pendulum ({exc})") from None
        return self._reply(r)

    def truth_model(self) -> Any:
        """The pendulum the solver steps, as it announced it at init (None if it is none)."""
        return self._truth

    def step(self, k: int, t_s: float, dt_s: float, u0: np.ndarray, u1: np.ndarray) -> FluidReply:
        """One macro step from ``t_s`` [s] over ``dt_s`` [s]; ``u0``, ``u1``: tank kinematics (5,)."""
        self._k, self._t = int(k), float(t_s)
        try:
            msg = P.Step(**self._next(), k=int(k), t_s=float(t_s), dt_s=float(dt_s),
                         u0=P.Kinematics.from_array(u0), u1=P.Kinematics.from_array(u1),
                         want_surface=self.options.surface_with_step and Capability.SURFACE in self.capabilities)
        except (P.ProtocolError, ValueError) as exc:
            raise self._fail(self._where(), f"bad step request: {exc}") from None
        return self._reply(self._request(msg))

    def surface(self) -> Any:
        """The free surface after the last step (a cosim.sensing.surface description)."""
        if Capability.SURFACE not in self.capabilities:
            raise self._fail(self._where(), f"backend {self.served!r} gives no free surface (no 'surface' capability)")
        if self._surface is None:
            if self._surface_msg is None:
                self._surface_msg = self._request(P.SurfaceRequest(**self._next())).surface
            try:
                self._surface = P.surface_from_msg(self._surface_msg)
            except P.ProtocolError as exc:
                raise self._fail(self._where(), f"garbage from the solver: {exc}") from None
        return self._surface

    def checkpoint(self) -> dict[str, np.ndarray]:
        """The solver's state as arrays (it must announce ``checkpoint`` or ``restart``)."""
        self._need_resumable("checkpoint")
        r = self._request(P.Checkpoint(**self._next()))
        try:
            return P.token_from_msg(r.token)
        except P.ProtocolError as exc:
            raise self._fail(self._where(), f"garbage from the solver: {exc}") from None

    def restore(self, token: dict[str, np.ndarray]) -> None:
        """Roll the solver back to a :meth:`checkpoint`."""
        self._need_resumable("restore")
        self._request(P.Restore(**self._next(), token=P.token_to_msg(token)))
        self._surface = self._surface_msg = None

    def _need_resumable(self, what: str) -> None:
        if not RESUMABLE & self.capabilities:
            raise self._fail(self._where(), f"backend {self.served!r} cannot {what} "
                                            "(no 'checkpoint' or 'restart' capability)")

    def close(self) -> None:
        """Stop the solver (stop request, then terminate / kill a launched process); idempotent."""
        if self._closed:
            return
        self._closed = True
        try:
            if self.link is not None and not self._failed and (self.proc is None or self.proc.poll() is None):
                try:
                    self._request(P.Stop(**self._next()), timeout_s=min(2.0, self.options.timeout_s))
                except Exception:
                    self._failed = True
        finally:
            self._stop_process()
            if self.link is not None:
                try:
                    self.link.close()
                except Exception:
                    pass
            if self._log_file is not None:
                self._log_file.close()
            work = getattr(self, "_work_dir", None)
            if work is not None and self.log_path.exists():  # the run directory keeps the solver log
                Path(work).mkdir(parents=True, exist_ok=True)
                shutil.copy2(self.log_path, Path(work) / LOG_NAME)
            if self._tmp_dir and (not self._failed or work is not None):  # a failure's log is in the run directory
                shutil.rmtree(self.dir, ignore_errors=True)

    def _stop_process(self) -> None:
        p = self.proc
        if p is None:
            return
        if not self._failed:  # it got a stop request: give it a moment to exit by itself
            try:
                p.wait(timeout=2.0)
                return
            except subprocess.TimeoutExpired:
                pass
        for sig in (signal.SIGTERM, signal.SIGKILL):
            try:
                os.killpg(p.pid, sig)  # the solver's own session: its children go too
            except (ProcessLookupError, PermissionError):
                p.send_signal(sig)
            try:
                p.wait(timeout=2.0)
                return
            except subprocess.TimeoutExpired:
                continue


TMP_PREFIX = "slosh-cosim-fluid-"
"""Exchange folders in the temp folder: ``slosh-cosim-fluid-<pid of the run>-<random>``."""


def _remove_dead_runs_dirs() -> None:
    """Remove this user's exchange folders left by runs that were killed (their pid is gone)."""
    for d in Path(tempfile.gettempdir()).glob(f"{TMP_PREFIX}*-*"):
        try:
            pid = int(d.name[len(TMP_PREFIX):].split("-", 1)[0])
            if d.stat().st_uid != os.getuid() or pid == os.getpid():
                continue
            os.kill(pid, 0)
        except ProcessLookupError:
            shutil.rmtree(d, ignore_errors=True)
        except (ValueError, OSError):
            continue


def _factory(transport: Literal["files", "zmq"]):
    def make(options: dict[str, Any] | None = None, base_dir: Path | None = None) -> ExternalFluid:
        return ExternalFluid(transport, options, base_dir)

    return make


register("external-files", "an external fluid solver over file-flag exchange (adapters/PROTOCOL.md)",
         FilesOptions)(_factory("files"))
register("external-zmq", "an external fluid solver over ZeroMQ REQ/REP (adapters/PROTOCOL.md)",
         ZmqOptions)(_factory("zmq"))
