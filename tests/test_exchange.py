"""The external-solver exchange: protocol, file and ZeroMQ transports, out-of-process backends.

Checks: messages round-trip bit for bit and the parsers only ever raise ProtocolError
(hypothesis); a 3 s step steer through the coordinator with DMTP served over files and over
ZeroMQ records exactly the in-process signals; every fault (dead, hanging, killed, garbage,
wrong version, wrong run id, stale flag, truncated, oversized, error reply) ends, within the
timeout, in an ExternalFluidError naming backend, step and time and quoting the solver log.

This file is also the faulty solver the fault tests launch: ``python tests/test_exchange.py
--fault MODE --at K ...`` (see :func:`_fault_server`).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

if __name__ != "__main__":
    import pytest
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st

from adapters import protocol as P

THIS = Path(__file__).resolve()
REPO = THIS.parents[1]
FAST = {"timeout_s": 1.0, "start_timeout_s": 20.0}


# ================================================================================================
# the faulty solver (runs as a script)
# ================================================================================================
class _Fake:
    """A tiny backend (no pendulum): loads = (k, t, dt), one state value."""

    capabilities = frozenset({"checkpoint"})
    state_names = ("x",)

    def __init__(self) -> None:
        self.x = 0.0

    def start(self, init: Any) -> Any:
        from cosim.stages import FluidReply

        z = np.zeros(3)
        return FluidReply(z, z, 0.0, np.array([self.x]))

    def step(self, k: int, t_s: float, dt_s: float, u0: np.ndarray, u1: np.ndarray) -> Any:
        from cosim.stages import FluidReply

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
    from adapters import transport_files as TF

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
    from adapters import transport_files as TF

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


def _fault_server(argv: list[str]) -> int:
    """Serve the fake backend and misbehave as told at step ``--at`` (or at hello: ``--at -1``)."""
    from adapters import serve as S
    from adapters import transport_files as TF

    p = argparse.ArgumentParser()
    S.add_arguments(p)
    p.add_argument("--fault", required=True)
    p.add_argument("--at", type=int, default=2)
    a = p.parse_args(argv)
    if a.transport == "files":
        tr: Any = TF.FileServer(Path(a.exchange_dir), a.run_id, S._log)
    else:
        from adapters.transport_zmq import ZmqServer

        tr = ZmqServer(a.endpoint, bind=not a.connect)
    server = S.FluidServer(a.backend, a.run_id, factory=(lambda name, options, base: _Fake())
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


if __name__ == "__main__":
    sys.exit(_fault_server(sys.argv[1:]))


# ================================================================================================
# protocol
# ================================================================================================
def _step(seq: int = 1, k: int = 0, **kw: Any) -> P.Step:
    u = P.Kinematics.from_array(np.array([0.1, -0.2, 0.01, 0.02, 0.03]))
    return P.Step(run_id="run-1", seq=seq, k=k, t_s=0.0, dt_s=0.01, u0=u, u1=u, **kw)


def _all_messages() -> list[Any]:
    r = {"run_id": "run-1", "seq": 3}
    res = {"loads_end": P.Loads(Fy_N=1.0, Fz_N=-2.0, Mx_Nm=3.5),
           "loads_mean": P.Loads(Fy_N=0.1, Fz_N=0.2, Mx_Nm=1e-300),
           "surface_angle_rad": -0.1, "state": [1.0, 2.0]}
    arr = P.Array.from_numpy(np.arange(6.0).reshape(2, 3) / 7.0)
    return [
        P.Hello(**r, backend="dmtp", options={"params": {"c1_1ps": 0.5}}, base_dir="/tmp"),
        P.HelloReply(**r, backend="dmtp", capabilities=["checkpoint", "surface"], pid=12, host="h"),
        P.Init(**r, tank=P.TankSpec(a_m=1.24, b_m=0.9, length_m=11.0, rho_kgpm3=1000.0, g_mps2=9.80665), fill=0.5,
               start_time_s=0.0, macro_step_s=0.01),
        P.InitReply(**r, **res, state_names=["a", "b"]),
        P.InitReply(**r, **res, state_names=["a", "b"],
                    truth=P.TruthModelMsg(kind="sp", params={"m1_kg": 1e4, "L_m": 0.9})),
        _step(3, 7, want_surface=True),
        P.StepReply(**r, k=7, **res, surface=P.SurfaceLineMsg(theta_rad=0.1, offset_m=-0.2), diagnostics={"it": 3.0}),
        P.StepReply(**r, k=7, **res, surface=P.SurfacePolylineMsg(y_m=[0.0, 1.0], z_m=[0.1, 0.2])),
        P.StepReply(**r, k=7, **res, surface=P.SurfaceFieldMsg(alpha=arr, y0_m=-1.0, z0_m=-1.0, dy_m=0.1, dz_m=0.1)),
        P.SurfaceRequest(**r), P.SurfaceReply(**r, surface=P.SurfaceLineMsg(theta_rad=0.0, offset_m=0.0)),
        P.Checkpoint(**r), P.CheckpointReply(**r, token={"x": arr, "n": P.Array.from_numpy(np.array([1, 2]))}),
        P.Restore(**r, token={"x": arr}), P.RestoreReply(**r), P.Stop(**r), P.StopReply(**r),
        P.ErrorReply(**r, message="boom", k=4),
    ]


def test_every_message_round_trips() -> None:
    for m in _all_messages():
        kind = "reply" if m.type.endswith("_ok") or m.type == "error" else "request"
        back = P.decode(P.encode(m), kind)
        assert back == m, m.type


@settings(max_examples=300, deadline=None)
@given(st.lists(st.floats(width=64), min_size=5, max_size=5))
def test_floats_round_trip_bit_for_bit(v: list[float]) -> None:
    m = P.Step(run_id="r", seq=0, k=0, t_s=v[0], dt_s=0.01, u0=P.Kinematics.from_array(np.array(v)),
               u1=P.Kinematics.from_array(np.array(v[::-1])))
    data = P.encode(m)
    back = P.decode(data, "request")
    for a, b in ((m.u0.to_array(), back.u0.to_array()), (m.u1.to_array(), back.u1.to_array())):
        nan = np.isnan(a)
        assert np.array_equal(nan, np.isnan(b))  # NaN stays NaN (its payload bits are not kept)
        assert a[~nan].tobytes() == b[~nan].tobytes()  # everything else bit for bit, -0.0 and inf too
    assert (b"NaN" in data) == bool(np.isnan(m.u0.to_array()).any())  # only ever as the string "NaN"
    assert b":NaN" not in data and b",NaN" not in data


def test_clear_errors_for_bad_messages() -> None:
    good = P.encode(_step())
    obj = json.loads(good)
    cases = {
        "wrong protocol version": json.dumps({**obj, "version": 2}).encode(),
        "protocol 'other'": json.dumps({**obj, "protocol": "other"}).encode(),
        "truncated": good[:-7],
        "oversized": good + b" " * P.MAX_MESSAGE_BYTES,
        "empty": b"   ",
        "not UTF-8": b"\xff\xfe{}",
        "expected a JSON object": b"[1, 2]",
        "u0.ay_mps2": json.dumps({**obj, "u0": {**obj["u0"], "ay_mps2": "fast"}}).encode(),
        "k": json.dumps({k: v for k, v in obj.items() if k != "k"}).encode(),
        "bare NaN": good.replace(b'"t_s":0.0', b'"t_s":NaN'),
        "nested too deeply": b"[" * 100_000 + b"]" * 100_000,
    }
    for text, data in cases.items():
        with pytest.raises(P.ProtocolError, match=text):
            P.decode(data, "request")
    with pytest.raises(P.ProtocolError, match="type"):
        P.decode(good, "reply")  # a request is not a reply


@settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.binary(max_size=400))
def test_fuzz_bytes_only_protocol_errors(data: bytes) -> None:
    for kind in ("request", "reply"):
        try:
            P.decode(data, kind)  # type: ignore[arg-type]
        except P.ProtocolError:
            pass


@settings(max_examples=200, deadline=None)
@given(st.binary(max_size=200))
def test_fuzz_flag_parser_only_protocol_errors(raw: bytes) -> None:
    from adapters.transport_files import parse_flag

    try:
        parse_flag(raw, Path("request.flag"))
    except P.ProtocolError:
        pass


_json = st.recursive(st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=8),
                     lambda c: st.lists(c, max_size=4) | st.dictionaries(st.text(max_size=8), c, max_size=4),
                     max_leaves=20)


@settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, len(_all_messages()) - 1), st.data())
def test_fuzz_mutated_messages_only_protocol_errors(i: int, data: st.DataObject) -> None:
    """Valid messages with one field replaced, removed or added: parse or ProtocolError."""
    m = _all_messages()[i]
    obj = json.loads(P.encode(m))
    key = data.draw(st.sampled_from(sorted(obj) + ["extra"]))
    action = data.draw(st.sampled_from(["replace", "delete", "nest"]))
    if action == "delete":
        obj.pop(key, None)
    elif action == "replace":
        obj[key] = data.draw(_json)
    else:
        obj[key] = {"x": [obj.get(key), data.draw(_json)]}
    raw = json.dumps(obj, allow_nan=True).encode()
    for kind in ("request", "reply"):
        try:
            P.decode(raw, kind)  # type: ignore[arg-type]
        except P.ProtocolError:
            pass
    for s in (raw[: data.draw(st.integers(0, len(raw)))],):  # truncations
        try:
            P.decode(s, "reply")
        except P.ProtocolError:
            pass


def test_surface_and_token_conversions() -> None:
    from cosim.sensing.surface import SurfaceField, SurfaceLine, SurfacePolyline

    for s in (SurfaceLine(0.1, -0.2), SurfacePolyline(np.array([0.0, 0.5, 1.0]), np.array([0.1, 0.2, 0.1])),
              SurfaceField(np.eye(3, dtype=np.float32), -1.0, -1.0, 0.5, 0.5)):
        back = P.surface_from_msg(P.decode(P.encode(P.SurfaceReply(run_id="r", seq=1, surface=P.surface_to_msg(s))),
                                           "reply").surface)
        assert type(back) is type(s)
        y = np.linspace(-0.9, 0.9, 7)
        assert np.array_equal(back.z_at(y), s.z_at(y)) if not isinstance(s, SurfaceField) else \
            np.array_equal(back.alpha, s.alpha)
    with pytest.raises(P.ProtocolError, match="bad surface"):
        P.surface_from_msg(P.SurfacePolylineMsg(y_m=[1.0, 0.0], z_m=[0.0, 0.0]))
    with pytest.raises(P.ProtocolError, match="needs 6 elements"):
        P.Array(shape=[2, 3], data=[1.0]).to_numpy()
    tok = {"x": np.array([1 / 3, -0.0, 5e-324]), "i": np.array([[1, 2]], dtype=np.int64)}
    back = P.token_from_msg(P.decode(P.encode(P.Restore(run_id="r", seq=1, token=P.token_to_msg(tok))),
                                     "request").token)
    assert back["x"].tobytes() == tok["x"].tobytes() and back["i"].dtype == np.int64 and back["i"].shape == (1, 2)


# ================================================================================================
# the server state machine (in process)
# ================================================================================================
def test_server_rejects_wrong_run_id_order_and_phase() -> None:
    from adapters.serve import FluidServer

    srv = FluidServer("fake", "run-1", factory=lambda n, o, b: _Fake())

    def ask(m: Any) -> Any:
        return P.decode(srv.handle(P.encode(m)), "reply")

    assert ask(P.Hello(run_id="run-2", seq=0, backend="fake")).type == "error"
    r = ask(P.Hello(run_id="run-1", seq=0, backend="other"))
    assert r.type == "error" and "serves 'fake'" in r.message
    srv.seq = -1
    assert ask(_step(seq=0)).type == "error"  # step before hello
    srv.seq = -1
    assert ask(P.Hello(run_id="run-1", seq=0, backend="fake")).type == "hello_ok"
    r = ask(_step(seq=5))
    assert r.type == "error" and "out of order" in r.message
    r = ask(_step(seq=1))
    assert r.type == "error" and "before init" in r.message
    r = P.decode(srv.handle(b"garbage"), "reply")
    assert r.type == "error" and "not valid JSON" in r.message


# ================================================================================================
# transports (unit)
# ================================================================================================
def test_file_transport_rejects_stale_truncated_oversized(tmp_path: Path) -> None:
    from adapters import transport_files as TF

    c = TF.FileClient(tmp_path, "run-A")
    TF.post(tmp_path, "reply", b"{}", "run-OLD", 0)
    with pytest.raises(P.ProtocolError, match="stale flag .*run-OLD"):
        c.recv(0, 1.0)
    TF.post(tmp_path, "reply", b"{}", "run-A", 4)
    with pytest.raises(P.ProtocolError, match="sequence number 4, expected 5"):
        c.recv(5, 1.0)
    TF.write_atomic(tmp_path / "reply.json", b"{}")
    TF.write_atomic(tmp_path / "reply.flag", b'{"run_id":"run-A","seq":1,"bytes":99}')
    with pytest.raises(P.ProtocolError, match="truncated message"):
        c.recv(1, 1.0)
    TF.write_atomic(tmp_path / "reply.flag", b'{"run_id":"run-A","seq":1,"bytes":%d}' % (P.MAX_MESSAGE_BYTES + 1))
    with pytest.raises(P.ProtocolError, match="oversized"):
        c.recv(1, 1.0)
    TF.write_atomic(tmp_path / "reply.flag", b"\x00junk")
    with pytest.raises(P.ProtocolError, match="bad flag file"):
        c.recv(1, 1.0)
    t0 = time.perf_counter()
    with pytest.raises(P.PeerTimeout, match="no reply within 0.2 s"):
        c.recv(1, 0.2)
    assert time.perf_counter() - t0 < 1.0
    with pytest.raises(P.PeerGone, match="dead"):
        c.recv(1, 5.0, alive=lambda: "dead")
    # the server side drops requests of other runs (and says so) instead of answering them
    logs: list[str] = []
    s = TF.FileServer(tmp_path, "run-A", logs.append)
    TF.post(tmp_path, "request", b"x", "run-OLD", 0)
    assert s.recv(0.2) is None and "stale" in logs[-1]
    c.send(b"hello", 0)
    assert s.recv(1.0) == b"hello"


def test_zmq_transport_timeouts() -> None:
    from adapters.transport_zmq import ZmqClient, ZmqServer

    c = ZmqClient("tcp://127.0.0.1:*", bind=True)
    try:
        t0 = time.perf_counter()
        with pytest.raises(P.PeerTimeout, match="no solver connected"):
            c.send(b"x", 0, 0.2)
        s = ZmqServer(c.endpoint, bind=False)
        try:
            c.send(b"ping", 0, 2.0)
            assert s.recv(2.0) == b"ping"
            with pytest.raises(P.PeerTimeout, match="no reply within 0.2 s"):
                c.recv(0, 0.2)
        finally:
            s.close()
        assert time.perf_counter() - t0 < 3.0
    finally:
        c.close()


# ================================================================================================
# out-of-process backends through the coordinator: bit for bit
# ================================================================================================
def _scenario(tmp: Path, fluid: str, sensing: bool = False) -> Any:
    from cosim.scenario import load_scenario

    text = (REPO / "scenarios" / "step_steer.yaml").read_text()
    text = text.replace("stop_time_s: 10.0", "stop_time_s: 3.0").replace("fluid: {backend: dmtp}", f"fluid: {fluid}")
    text += "outputs: {formats: [csv]}\n"
    if sensing:  # and an observer: the truth's SP angle beside it needs the served pendulum
        text += "sensing: {}\nobserver: {run: [{name: open-loop-sp}]}\n"
    path = tmp / f"s{abs(hash(fluid))}.yaml"
    path.write_text(text)
    return load_scenario(path), text, path


def _run(tmp: Path, fluid: str, name: str, sensing: bool = False) -> Any:
    from cosim.api import RunOptions, run_loaded

    sc, text, path = _scenario(tmp, fluid, sensing)
    return run_loaded(sc, text, path.parent, RunOptions(out_dir=tmp / name, plot=False))


@pytest.fixture(scope="module")
def inprocess_runs(tmp_path_factory: pytest.TempPathFactory) -> dict[bool, Any]:
    """The in-process DMTP step steer without and with the sensing stage."""
    import adapters.external  # noqa: F401  (registers external-files / external-zmq)

    out = {}
    for sensing in (False, True):
        out[sensing] = _run(tmp_path_factory.mktemp("inproc"), "{backend: dmtp}", "run", sensing)
        assert out[sensing].status == "complete", out[sensing].message
    return out


@pytest.mark.parametrize("backend,sensing", [("external-files", False), ("external-zmq", True)])
def test_served_dmtp_gives_the_in_process_signals_bit_for_bit(backend: str, sensing: bool, inprocess_runs: Any,
                                                              tmp_path: Path) -> None:
    """files: the coordinator's 1 s checkpoints go over the wire too; zmq: with the sensing
    stage, whose surfaces come from the served backend (on-demand surface requests)."""
    res = _run(tmp_path, f"{{backend: {backend}, serve: dmtp, timeout_s: 10}}", "run", sensing)
    assert res.status == "complete", res.message
    ref = inprocess_runs[sensing].signals
    assert set(res.signals) == set(ref)
    assert len(ref["time_s"]) == 301
    assert not sensing or any(n.startswith("sensor_") for n in ref)
    for name, v in ref.items():
        assert np.array_equal(np.asarray(res.signals[name]), np.asarray(v), equal_nan=True), name
    assert np.max(np.abs(ref["fluid_theta1_rad"])) > 0.01  # the liquid really moved
    # the served pendulum is known (its kind and parameters came with the init reply): the same
    # truth SP angle, the seed's fusion comparison and the observers' metrics as in process
    ref_m = {k: v for k, v in inprocess_runs[sensing].metrics.items() if k not in ("wall_time_s", "real_time_factor")}
    assert any(k.startswith("fusion_conv22") for k in ref_m)
    assert {k: res.metrics.get(k) for k in ref_m} == ref_m
    if sensing:
        assert np.all(np.isfinite(np.asarray(res.signals["truth_theta_sp_rad"])))


def test_checkpoint_restore_over_the_wire() -> None:
    import adapters
    import adapters.external
    from cosim.stages import FluidInit
    from cosim.tank import EllipticalTank

    ext = adapters.create("external-files", options={"serve": "dmtp", "surface_with_step": True, **FAST})
    ref = adapters.create("dmtp")
    try:
        init = FluidInit(EllipticalTank(), 0.6, 0.0, 0.01)
        assert np.array_equal(ext.start(init).loads_end, ref.start(init).loads_end)
        assert ext.state_names == ref.state_names and ext.capabilities == ref.capabilities
        u0, u1 = np.zeros(5), np.array([1.5, 0.2, 0.02, 0.05, 0.1])
        for k in range(5):
            ext.step(k, 0.01 * k, 0.01, u0, u1), ref.step(k, 0.01 * k, 0.01, u0, u1)
        ca, cr = ext.checkpoint(), ref.checkpoint()
        assert all(ca[n].tobytes() == cr[n].tobytes() for n in cr)
        first = ext.step(5, 0.05, 0.01, u1, u0).loads_end
        ext.restore(ca)
        again = ext.step(5, 0.05, 0.01, u1, u0)
        assert np.array_equal(first, again.loads_end)
        assert np.array_equal(again.loads_end, ref.step(5, 0.05, 0.01, u1, u0).loads_end)
        assert np.array_equal(ext.surface().z_at(np.zeros(1)), ref.surface().z_at(np.zeros(1)))
    finally:
        ext.close(), ref.close()
    assert ext.proc is not None and ext.proc.poll() == 0 and not ext.dir.exists()


# ================================================================================================
# faults: always a clear error within the timeout, never a hang
# ================================================================================================
def _faulty(transport: str, fault: str, at: int = 2, where: Path | None = None) -> dict[str, Any]:
    """Options of an external backend launching this file as a faulty solver (exchange and
    log directory ``where``; a failed adapter keeps it for the post-mortem)."""
    cmd = ["{python}", str(THIS), "--fault", fault, "--at", str(at), "--backend", "{backend}", "--transport",
           "{transport}", "--run-id", "{run_id}", "--parent-pid", "{parent_pid}"]
    cmd += ["--exchange-dir", "{exchange_dir}"] if transport == "files" else ["--endpoint", "{endpoint}", "--connect"]
    return {"serve": "fake", "command": cmd, **FAST, **({"exchange_dir": str(where)} if where else {})}


def _drive(a: Any, n: int = 6) -> None:
    from cosim.stages import FluidInit
    from cosim.tank import EllipticalTank

    a.start(FluidInit(EllipticalTank(), 0.5, 0.0, 0.01))
    for k in range(n):
        a.step(k, 0.01 * k, 0.01, np.zeros(5), np.full(5, 0.1))


FAULTS = [  # (transport, fault, at, expected text)
    ("files", "die", 2, "died \\(exit code 7\\)"), ("zmq", "die", 2, "died \\(exit code 7\\)|disconnected"),
    ("files", "hang", 2, "no reply within 1 s.*hangs"), ("zmq", "hang", 2, "no reply within 1 s.*hangs"),
    ("files", "garbage", 2, "garbage from the solver: bad reply: not UTF-8"),
    ("zmq", "garbage", 2, "garbage from the solver: bad reply: not UTF-8"),
    ("files", "wrong-version", 2, "wrong protocol version in reply: got 99; allowed: 1"),
    ("zmq", "wrong-version", -1, "wrong protocol version in reply: got 99; allowed: 1"),
    ("files", "wrong-run-id", 2, "stale reply: run id 'another-run'"),
    ("zmq", "wrong-seq", 3, "stale reply: seq 4, expected 5"),
    ("files", "stale-flag", 2, "stale flag .*run id 'old-run-0001'"),
    ("files", "truncated", 2, "truncated message"), ("zmq", "truncated", 2, "not valid JSON .*truncated"),
    ("files", "oversized", 2, "oversized"), ("zmq", "oversized", 2, "oversized"),
    ("zmq", "die", -1, "start \\(t=0.0000 s\\): .*(died|disconnected)"),
    ("zmq", "bad-truth", -1, "truth model is not a valid pendulum .*sp.L_m"),
]


def _one_fault(transport: str, fault: str, at: int, where: Path) -> tuple[str, float]:
    """(error message or "no error: ...", seconds until the error)."""
    import adapters.external as E

    t0 = time.perf_counter()
    a = None
    try:
        a = E.ExternalFluid(transport, _faulty(transport, fault, at, where))
        _drive(a)
        return "no error: the run went through", time.perf_counter() - t0
    except E.ExternalFluidError as exc:
        return str(exc), time.perf_counter() - t0
    finally:
        if a is not None:
            a.close()


@pytest.fixture(scope="module")
def fault_results(tmp_path_factory: pytest.TempPathFactory) -> dict[tuple[str, str, int], tuple[str, float]]:
    """All fault cases at once (a few in parallel: most of the time is solver start-up)."""
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(max_workers=4) as pool:
        futures = {(t, f, at): pool.submit(_one_fault, t, f, at, tmp_path_factory.mktemp(f"{t}-{f}"))
                   for t, f, at, _ in FAULTS}
        return {key: fut.result(timeout=120) for key, fut in futures.items()}


@pytest.mark.parametrize("transport,fault,at,text", FAULTS)
def test_faults_give_clear_errors(transport: str, fault: str, at: int, text: str,
                                  fault_results: dict[tuple[str, str, int], tuple[str, float]]) -> None:
    msg, seconds = fault_results[(transport, fault, at)]
    where = "start (t=0.0000 s)" if at < 0 else f"step {at} (t={0.01 * at:.4f} s)"
    assert msg.startswith(f"fluid external-{transport}(fake): {where}: "), msg
    assert __import__("re").search(text, msg), msg
    assert "solver.log (last lines)" in msg and f"fault {fault} now" in msg, msg
    assert seconds < 25.0  # start-up (<= start_timeout_s 20 s on a loaded machine) + timeout_s


def test_coordinator_run_with_a_dying_solver_fails_cleanly(tmp_path: Path) -> None:
    """The run directory keeps what was recorded before the failure and says where it failed."""
    import adapters.external  # noqa: F401

    cmd = json.dumps(_faulty("zmq", "die", 150)["command"])
    res = _run(tmp_path, f"{{backend: external-zmq, serve: dmtp, timeout_s: 5, command: {cmd}, "
                         f"exchange_dir: {tmp_path / 'x'}}}", "run")
    assert res.status == "failed"
    assert res.message.startswith("ExternalFluidError: fluid external-zmq(dmtp): step 150 (t=1.5000 s): "), res.message
    assert "fault die now" in res.message
    info = json.loads((tmp_path / "run" / "run.json").read_text())
    assert info["status"] == "failed"
    assert res.signals["time_s"][-1] == pytest.approx(1.5)


def test_never_answering_solver_times_out_at_start(tmp_path: Path) -> None:
    import adapters.external as E

    t0 = time.perf_counter()
    with pytest.raises(E.ExternalFluidError, match=r"^fluid external-zmq\(fake\): start \(t=0.0000 s\): no reply "
                                                   r"within 4 s.*hangs or is too slow for start_timeout_s") as info:
        E.ExternalFluid("zmq", {**_faulty("zmq", "hang", -1, tmp_path), "start_timeout_s": 4.0})
    assert "fault hang now" in str(info.value)
    assert time.perf_counter() - t0 < 12.0


def test_error_reply_and_launch_failures(tmp_path: Path) -> None:
    import adapters.external as E

    a = E.ExternalFluid("files", _faulty("files", "none", where=tmp_path / "a"))
    try:
        from cosim.stages import FluidInit
        from cosim.tank import EllipticalTank

        a.start(FluidInit(EllipticalTank(), 0.5, 0.0, 0.01))
        with pytest.raises(E.ExternalFluidError, match=r"step 3 \(t=0.0300 s\): the solver reports an error: "
                                                       r"ValueError: non-finite kinematics"):
            a.step(3, 0.03, 0.01, np.zeros(5), np.full(5, np.nan))
    finally:
        a.close()
    with pytest.raises(E.ExternalFluidError, match=r"start .*died \(exit code 2\)"):
        E.ExternalFluid("zmq", {**FAST, "exchange_dir": str(tmp_path / "b"), "serve": "x", "command": ["{python}", "-c",
                                                                                       "import sys; sys.exit(2)"]})
    with pytest.raises(E.ExternalFluidError, match="bad placeholder"):
        E.ExternalFluid("files", {**FAST, "exchange_dir": str(tmp_path / "c"), "command": ["{nope}"]})


def _kill_when_logged(log: Path, kill: Any, text: bytes = b"fault kill-me now", limit_s: float = 20.0) -> None:
    """Call ``kill()`` (in a thread) once ``text`` shows in ``log``: the solver is mid-step."""

    def watch() -> None:
        deadline = time.monotonic() + limit_s
        while time.monotonic() < deadline:
            if log.exists() and text in log.read_bytes():
                break
            time.sleep(0.02)
        kill()

    threading.Thread(target=watch, daemon=True).start()


def test_killed_mid_step_and_process_cleanup(tmp_path: Path) -> None:
    import adapters.external as E

    a = E.ExternalFluid("zmq", _faulty("zmq", "kill-me", 3, tmp_path))
    pid = a.proc.pid  # type: ignore[union-attr]
    _kill_when_logged(a.dir / "solver.log", lambda: os.kill(pid, signal.SIGKILL))
    with pytest.raises(E.ExternalFluidError, match=r"step 3 \(t=0.0300 s\): .*(killed by signal 9|disconnected)"):
        _drive(a)
    a.close()
    assert a.proc is not None and a.proc.poll() is not None
    assert a.dir.exists() and (a.dir / "solver.log").exists()  # kept after a failure


def test_launch_false_connects_to_a_running_server(tmp_path: Path) -> None:
    """An already running solver (bound endpoint, no run id given): works; then it is killed
    mid-run and the next step fails clearly (socket disconnect or pid check)."""
    import adapters.external as E

    ep = f"ipc://{tmp_path}/fluid.sock"
    log = tmp_path / "server.log"
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    with open(log, "wb") as f:
        proc = subprocess.Popen([sys.executable, str(THIS), "--fault", "kill-me", "--at", "4", "--backend", "fake",
                                 "--transport", "zmq", "--endpoint", ep], stdout=f, stderr=subprocess.STDOUT,
                                cwd=str(REPO), env=env)
    try:
        deadline = time.monotonic() + 20
        while b"fault server" not in log.read_bytes() and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.05)
        a = E.ExternalFluid("zmq", {"launch": False, "endpoint": ep, "serve": "fake", **FAST,
                                "exchange_dir": str(tmp_path / "x")})
        _kill_when_logged(log, proc.kill)
        with pytest.raises(E.ExternalFluidError, match=r"step 4 \(t=0.0400 s\): .*(disconnected|is gone)") as info:
            _drive(a)
        assert "no solver log" in str(info.value)
        a.close()
    finally:
        proc.kill()
        proc.wait(5)


def test_cli_fluid_serve_is_registered() -> None:
    from cosim.cli import build_parser

    a = build_parser().parse_args(["fluid-serve", "--backend", "dmtp", "--transport", "zmq", "--endpoint",
                                   "tcp://127.0.0.1:5555"])
    assert a.backend == "dmtp" and a.transport == "zmq"
