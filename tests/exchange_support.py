"""What the exchange tests share: a tiny fake backend, the faulty solver the fault tests
launch (this file run as a script: ``python tests/exchange_support.py --fault MODE --at K ...``,
see :func:`fault_server`), a protocol step message and scenario runs with a given fluid."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from cosim.adapters import protocol as P

THIS = Path(__file__).resolve()
REPO = THIS.parents[1]
FAST = {"timeout_s": 1.0, "start_timeout_s": 20.0}
"""Short exchange timeouts [s] for the tests."""

# ================================================================================================
# the faulty solver (runs as a script)
# ================================================================================================
class FakeBackend:
    """A tiny backend (no pendulum): loads = (k, t, dt), one state value."""

    capabilities = frozenset({"checkpoint"})
    state_names = ("x",)

    def __init__(self) -> None:
        self.x = 0.0

    def start(self, init: Any) -> Any:
        from cosim.contract import FluidReply

        z = np.zeros(3)
        return FluidReply(z, z, 0.0, np.array([self.x]))

    def step(self, k: int, t_s: float, dt_s: float, u0: np.ndarray, u1: np.ndarray) -> Any:
        from cosim.contract import FluidReply

        if not math.isfinite(float(u1[0])):
            raise ValueError("non-finite kinematics")
        self.x += float(u1[0]) * dt_s
        f = np.array([k, t_s, dt_s], dtype=float)
        return FluidReply(f, f, 0.0, np.array([self.x]))

    def surface(self) -> Any:
        raise NotImplementedError

    def checkpoint(self) -> dict[str, np.ndarray]:
        return {"x": np.array([self.x])}

    def restore(self, token: dict[str, np.ndarray]) -> None:
        self.x = float(token["x"][0])

    def close(self) -> None:
        pass


def _send_garbage(a: Any, tr: Any, req: Any, reply: bytes, obj: dict[str, Any]) -> None:
    tr.send(b"\x00\xffnot json at all{")


def _send_bad_truth(a: Any, tr: Any, req: Any, reply: bytes, obj: dict[str, Any]) -> None:
    """A bob far below the tank."""
    tr.send(json.dumps({**obj, "truth": {"kind": "sp", "params": {"m1_kg": 1e4, "L_m": 5.0, "H_m": 0.1,
                                                                 "c1_1ps": 0.1}}}).encode())


def _send_wrong_version(a: Any, tr: Any, req: Any, reply: bytes, obj: dict[str, Any]) -> None:
    tr.send(json.dumps({**obj, "version": 99}).encode())


def _send_wrong_run_id(a: Any, tr: Any, req: Any, reply: bytes, obj: dict[str, Any]) -> None:
    tr.send(json.dumps({**obj, "run_id": "another-run"}).encode())


def _send_wrong_seq(a: Any, tr: Any, req: Any, reply: bytes, obj: dict[str, Any]) -> None:
    tr.send(json.dumps({**obj, "seq": obj["seq"] - 1}).encode())


def _send_truncated(a: Any, tr: Any, req: Any, reply: bytes, obj: dict[str, Any]) -> None:
    from cosim.adapters import transport_files as TF

    if a.transport == "files":  # a data file shorter than its flag says
        TF.write_atomic(tr.dir / "reply.json", reply[: len(reply) // 2])
        TF.write_atomic(tr.dir / "reply.flag", json.dumps(
            {"run_id": a.run_id, "seq": req.seq, "bytes": len(reply)}).encode())
    else:
        tr.send(reply[: len(reply) // 2])


def _send_oversized(a: Any, tr: Any, req: Any, reply: bytes, obj: dict[str, Any]) -> None:
    tr.send(reply + b" " * (P.MAX_MESSAGE_BYTES + 10))


def _post_stale_flag(a: Any, tr: Any, req: Any, reply: bytes, obj: dict[str, Any]) -> None:
    """Files: a reply flag of an older run."""
    from cosim.adapters import transport_files as TF

    TF.post(tr.dir, "reply", reply, "old-run-0001", req.seq)


_BAD_REPLIES = {  # fault -> how the solver sends the reply it owes
    "garbage": _send_garbage, "bad-truth": _send_bad_truth, "wrong-version": _send_wrong_version,
    "wrong-run-id": _send_wrong_run_id, "wrong-seq": _send_wrong_seq, "truncated": _send_truncated,
    "oversized": _send_oversized, "stale-flag": _post_stale_flag,
}


def _fault_due(a: Any, req: Any) -> bool:
    """Whether ``a.fault`` strikes at request ``req``."""
    if a.fault == "bad-truth":  # the init reply announces a pendulum that is none
        return req.type == "init"
    return (a.at < 0 and req.type == "hello") or (req.type == "step" and req.k == a.at)


def _misbehave(a: Any, tr: Any, req: Any, reply: bytes) -> None:
    """Fault ``a.fault`` instead of sending ``reply`` to ``req``: die, hang, or send a bad reply."""
    if a.fault == "die":
        os._exit(7)
    if a.fault in ("hang", "kill-me"):
        time.sleep(3600)
    obj = json.loads(reply)
    bad_reply = _BAD_REPLIES.get(a.fault)
    if bad_reply is None:
        raise SystemExit(f"unknown fault {a.fault}")
    bad_reply(a, tr, req, reply, obj)


def fault_server(argv: list[str]) -> int:
    """Serve the fake backend and misbehave as told at step ``--at`` (or at hello: ``--at -1``)."""
    from cosim.adapters import serve as S
    from cosim.adapters import transport_files as TF

    p = argparse.ArgumentParser()
    S.add_arguments(p)
    p.add_argument("--fault", required=True)
    p.add_argument("--at", type=int, default=2)
    a = p.parse_args(argv)
    if a.transport == "files":
        tr: Any = TF.FileServer(Path(a.exchange_dir), a.run_id, S._log)
    else:
        from cosim.adapters.transport_zmq import ZmqServer

        tr = ZmqServer(a.endpoint, bind=not a.connect)
    server = S.FluidServer(a.backend, a.run_id, factory=(lambda name, options, base: FakeBackend())
                           if a.backend == "fake" else None)
    S._log(f"fault server: {a.fault} at {a.at}")
    while not server.done:
        data = tr.recv(0.5)
        if data is None:
            if a.parent_pid and os.getppid() != a.parent_pid:
                return 4
            continue
        req = P.decode(data, "request")
        hit = _fault_due(a, req)
        reply = server.handle(data)
        if not hit or a.fault == "none":
            tr.send(reply)
            continue
        S._log(f"fault {a.fault} now (request {req.type} seq {req.seq})")
        _misbehave(a, tr, req, reply)
    return 0




def step_message(seq: int = 1, k: int = 0, **kw: Any) -> P.Step:
    u = P.Kinematics.from_array(np.array([0.1, -0.2, 0.01, 0.02, 0.03]))
    return P.Step(run_id="run-1", seq=seq, k=k, t_s=0.0, dt_s=0.01, u0=u, u1=u, **kw)



def exchange_scenario(tmp: Path, fluid: str, sensing: bool = False) -> Any:
    from cosim.config.scenario import load_scenario

    text = (REPO / "scenarios" / "step_steer.yaml").read_text()
    text = text.replace("stop_time_s: 10.0", "stop_time_s: 3.0").replace("fluid: {backend: dmtp}", f"fluid: {fluid}")
    text += "outputs: {formats: [csv]}\n"
    if sensing:  # and an observer: the truth's SP angle beside it needs the served pendulum
        text += "sensing: {}\nobserver: {run: [{name: open-loop-sp}]}\n"
    path = tmp / f"s{abs(hash(fluid))}.yaml"
    path.write_text(text)
    return load_scenario(path), text, path


def run_with_fluid(tmp: Path, fluid: str, name: str, sensing: bool = False) -> Any:
    from cosim.api import RunOptions, run_loaded

    sc, text, path = exchange_scenario(tmp, fluid, sensing)
    return run_loaded(sc, text, path.parent, RunOptions(out_dir=tmp / name, plot=False))


if __name__ == "__main__":
    sys.exit(fault_server(sys.argv[1:]))
