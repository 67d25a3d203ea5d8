"""The external-solver protocol: messages round-trip bit for bit, the parsers only ever raise
ProtocolError (hypothesis), and the solver-side server refuses wrong run ids, order and
phase."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cosim.adapters import protocol as P
from tests.exchange_support import FakeBackend, step_message


# ================================================================================================
# protocol
# ================================================================================================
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
        step_message(3, 7, want_surface=True),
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
    good = P.encode(step_message())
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
    hello = json.loads(P.encode(P.HelloReply(run_id="run-1", seq=0, backend="dmtp", capabilities=["surface"])))
    with pytest.raises(P.ProtocolError, match="capabilities"):  # only the capabilities cosim.contract names
        P.decode(json.dumps({**hello, "capabilities": ["surface", "teleport"]}).encode(), "reply")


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
    from cosim.adapters.transport_files import parse_flag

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
    from cosim.adapters.serve import FluidServer

    srv = FluidServer("fake", "run-1", factory=lambda n, o, b: FakeBackend())

    def ask(m: Any) -> Any:
        return P.decode(srv.handle(P.encode(m)), "reply")

    assert ask(P.Hello(run_id="run-2", seq=0, backend="fake")).type == "error"
    r = ask(P.Hello(run_id="run-1", seq=0, backend="other"))
    assert r.type == "error" and "serves 'fake'" in r.message
    srv.seq = -1
    assert ask(step_message(seq=0)).type == "error"  # step before hello
    srv.seq = -1
    assert ask(P.Hello(run_id="run-1", seq=0, backend="fake")).type == "hello_ok"
    r = ask(step_message(seq=5))
    assert r.type == "error" and "out of order" in r.message
    r = ask(step_message(seq=1))
    assert r.type == "error" and "before init" in r.message
    r = P.decode(srv.handle(b"garbage"), "reply")
    assert r.type == "error" and "not valid JSON" in r.message


# ================================================================================================
# transports (unit)
# ================================================================================================
