"""The solver end of the exchange protocol: serve any registered fluid backend out of process.

``python -m cosim.adapters.serve --backend dmtp --transport zmq --endpoint tcp://127.0.0.1:5555``
(or ``slosh-cosim fluid-serve ...``) answers the requests of an ``external-files`` /
``external-zmq`` backend with an in-process :class:`cosim.contract.FluidAdapter` of this
machine. It is also the worked example of the other end of ``adapters/PROTOCOL.md`` for teams
wrapping their own solver: :class:`FluidServer` maps bytes to bytes and knows no transport;
:func:`serve` is the loop over a transport.

The server exits after a ``stop`` request, when its parent process (``--parent-pid``) is gone,
or after ``--idle-timeout`` seconds without a request.
"""

from __future__ import annotations

import argparse
import os
import socket
import sys
import time
import traceback
from pathlib import Path
from typing import Any

import numpy as np

from cosim.adapters import protocol as P
from cosim.adapters.serve_args import add_arguments
from cosim.contract import RESUMABLE, Capability, FluidAdapter, FluidInit, FluidReply, truth_model_of
from cosim.physics.tank import EllipticalTank


def _log(msg: str) -> None:
    sys.stderr.write(f"[fluid-serve {time.strftime('%H:%M:%S')}] {msg}\n")
    sys.stderr.flush()


class FluidServer:
    """Protocol state machine around one backend: ``handle(request bytes) -> reply bytes``.

    Args:
        backend: the registered backend to serve; None to serve whatever the hello asks for.
        run_id: accept only requests of this run (None: adopt the run id of the hello).
        factory: ``factory(name, options, base_dir) -> FluidAdapter``; default the registry.
    """

    def __init__(self, backend: str | None = None, run_id: str | None = None, factory: Any = None) -> None:
        self.backend = backend
        self.run_id = run_id
        self.factory = factory
        self.adapter: FluidAdapter | None = None
        self.seq = -1
        self.k: int | None = None
        self.done = False
        self.phase = "hello"

    # --- the state machine ---------------------------------------------------------------
    def handle(self, data: bytes) -> bytes:
        """Answer one request (always one reply; errors become ``error`` replies)."""
        run_id, seq = self.run_id or "unknown", self.seq + 1
        try:
            req = P.decode(data, "request")
            run_id, seq = req.run_id, req.seq
            if self.run_id is not None and req.run_id != self.run_id:
                raise P.ProtocolError(f"wrong run id {req.run_id!r}; this server serves run {self.run_id!r}")
            if req.seq != self.seq + 1:
                raise P.ProtocolError(f"request seq {req.seq} out of order; expected {self.seq + 1}")
            self.seq = req.seq
            reply = self._dispatch(req)
        except Exception as exc:  # a bad request or a failing backend: tell the client, keep serving
            k = self.k
            text = f"{type(exc).__name__}: {exc}"
            if not isinstance(exc, P.SloshCosimError):
                text += "\n" + traceback.format_exc(limit=6)
            _log(f"error reply (seq {seq}): {text}")
            reply = P.ErrorReply(run_id=run_id, seq=seq, message=text[:90_000], k=k)
        return P.encode(reply)

    def _dispatch(self, req: Any) -> Any:
        base = {"run_id": req.run_id, "seq": req.seq}
        if isinstance(req, P.Stop):
            self.done = True
            self._close_adapter()
            return P.StopReply(**base)
        if isinstance(req, P.Hello):
            if self.phase != "hello":
                raise P.ProtocolError(f"hello in phase {self.phase!r}")
            name = self.backend or req.backend
            if self.backend is not None and req.backend != self.backend:
                raise P.ProtocolError(f"hello asks for backend {req.backend!r}; this server serves {self.backend!r}")
            if not servable(name):
                raise P.ProtocolError(f"backend {name!r}: an external backend cannot be served again")
            self.run_id = req.run_id
            self.adapter = self._create(name, req.options, Path(req.base_dir) if req.base_dir else None)
            self.backend = name
            self.phase = "init"
            return P.HelloReply(**base, backend=name, capabilities=sorted(self.adapter.capabilities),
                                pid=os.getpid(), host=socket.gethostname())
        if self.adapter is None:
            raise P.ProtocolError(f"{req.type} before hello")
        if isinstance(req, P.Init):
            if self.phase != "init":
                raise P.ProtocolError(f"init in phase {self.phase!r}")
            t = req.tank
            tank = EllipticalTank(t.a_m, t.b_m, t.length_m, t.rho_kgpm3, t.g_mps2)
            reply = self.adapter.start(FluidInit(tank, req.fill, req.start_time_s, req.macro_step_s))
            self.phase = "running"
            model = truth_model_of(self.adapter)
            truth = None if model is None else P.TruthModelMsg(kind=model.kind, params={
                k: float(v) for k, v in model.params.as_dict().items() if v is not None})
            return P.InitReply(**base, **self._result(reply, False), state_names=list(self.adapter.state_names),
                               truth=truth)
        if self.phase != "running":
            raise P.ProtocolError(f"{req.type} before init")
        if isinstance(req, P.Step):
            self.k = req.k
            reply = self.adapter.step(req.k, req.t_s, req.dt_s, req.u0.to_array(), req.u1.to_array())
            return P.StepReply(**base, k=req.k, **self._result(reply, req.want_surface))
        if isinstance(req, P.SurfaceRequest):
            self._need(Capability.SURFACE)
            return P.SurfaceReply(**base, surface=P.surface_to_msg(self.adapter.surface()))
        if isinstance(req, P.Checkpoint):
            self._need_resumable()
            return P.CheckpointReply(**base, token=P.token_to_msg(self.adapter.checkpoint()))
        if isinstance(req, P.Restore):
            self._need_resumable()
            self.adapter.restore(P.token_from_msg(req.token))
            return P.RestoreReply(**base)
        raise P.ProtocolError(f"unhandled request {req.type!r}")  # pragma: no cover

    def _need(self, cap: str) -> None:
        assert self.adapter is not None
        if cap not in self.adapter.capabilities:
            raise P.ProtocolError(f"backend {self.backend!r} has no {cap!r} capability")

    def _need_resumable(self) -> None:
        assert self.adapter is not None
        if not RESUMABLE & self.adapter.capabilities:
            raise P.ProtocolError(f"backend {self.backend!r} can neither checkpoint nor restart")

    def _result(self, r: FluidReply, want_surface: bool) -> dict[str, Any]:
        assert self.adapter is not None
        out: dict[str, Any] = {
            "loads_end": P.Loads.from_array(r.loads_end), "loads_mean": P.Loads.from_array(r.loads_mean),
            "surface_angle_rad": float(r.surface_angle_rad),
            "state": [float(v) for v in np.asarray(r.state, float).reshape(-1)],
            "diagnostics": {str(k): float(v) for k, v in (r.diagnostics or {}).items()}}
        if want_surface and Capability.SURFACE in self.adapter.capabilities:
            out["surface"] = P.surface_to_msg(self.adapter.surface())
        return out

    def _create(self, name: str, options: dict[str, Any], base_dir: Path | None) -> FluidAdapter:
        if self.factory is not None:
            return self.factory(name, options, base_dir)
        from cosim import adapters

        return adapters.create(name, options=options, base_dir=base_dir)

    def _close_adapter(self) -> None:
        if self.adapter is not None:
            try:
                self.adapter.close()
            finally:
                self.phase = "closed"

    def close(self) -> None:
        self._close_adapter()


def serve(server: FluidServer, transport: Any, idle_timeout_s: float = 0.0, parent_pid: int | None = None) -> int:
    """Answer requests on ``transport`` (FileServer / ZmqServer) until stop; returns an exit code
    (0 after stop, 3 idle timeout, 4 parent gone)."""
    last = time.monotonic()
    try:
        while not server.done:
            try:
                data = transport.recv(0.5)
            except P.ProtocolError as exc:
                _log(f"rejected message: {exc}")
                continue
            if data is None:
                if parent_pid is not None and os.getppid() != parent_pid:
                    _log(f"parent process {parent_pid} is gone: exiting")
                    return 4
                if idle_timeout_s and time.monotonic() - last > idle_timeout_s:
                    _log(f"no request for {idle_timeout_s:g} s: exiting")
                    return 3
                continue
            last = time.monotonic()
            transport.send(server.handle(data))
        _log("stopped")
        return 0
    finally:
        server.close()
        transport.close()


def servable(backend: str) -> bool:
    """Whether ``backend`` can be served: any registered one but the external backends (a
    server of a server)."""
    return not backend.startswith("external")


def _argument_problem(a: argparse.Namespace) -> str | None:
    """What is wrong with the ``fluid-serve`` arguments (None: nothing): the transport's own
    argument, a backend that is registered and not itself external."""
    if a.transport == "files" and not a.exchange_dir:
        return "--transport files needs --exchange-dir"
    if a.transport != "files" and not a.endpoint:
        return "--transport zmq needs --endpoint"
    if a.backend is not None:
        from cosim.adapters.registry import available

        names = sorted(n for n in available() if servable(n))
        if a.backend not in names:
            return f"--backend: got {a.backend!r}; allowed: {', '.join(names)}"
    return None


def run(a: argparse.Namespace) -> int:
    """Serve according to parsed ``fluid-serve`` arguments; returns the exit code (2: bad
    arguments, said on stderr)."""
    problem = _argument_problem(a)
    if problem:
        print(f"fluid-serve: {problem}", file=sys.stderr)
        return 2
    if a.transport == "files":
        from cosim.adapters.transport_files import FileServer

        transport: Any = FileServer(Path(a.exchange_dir), a.run_id, _log)
        where = f"exchange directory {a.exchange_dir}"
    else:
        from cosim.adapters.transport_zmq import ZmqServer

        transport = ZmqServer(a.endpoint, bind=not a.connect)
        where = f"endpoint {transport.endpoint}"
    _log(f"serving backend {a.backend!r} over {a.transport} ({where}), protocol "
         f"{P.PROTOCOL_NAME} v{P.PROTOCOL_VERSION}, pid {os.getpid()}")
    return serve(FluidServer(a.backend, a.run_id), transport, a.idle_timeout, a.parent_pid)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m cosim.adapters.serve", description=__doc__.splitlines()[0])
    add_arguments(p)
    return run(p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
