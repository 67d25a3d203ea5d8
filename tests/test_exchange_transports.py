"""The file and ZeroMQ transports, and out-of-process backends through the coordinator: a 3 s
step steer with DMTP served over files and over ZeroMQ records exactly the in-process signals;
checkpoint / restore over the wire."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from cosim.adapters import protocol as P
from tests.exchange_support import FAST, run_with_fluid


# ================================================================================================
# transports
# ================================================================================================
def test_file_transport_rejects_stale_truncated_oversized(tmp_path: Path) -> None:
    from cosim.adapters import transport_files as TF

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
    from cosim.adapters.transport_zmq import ZmqClient, ZmqServer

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
@pytest.fixture(scope="module")
def inprocess_runs(tmp_path_factory: pytest.TempPathFactory) -> dict[bool, Any]:
    """The in-process DMTP step steer without and with the sensing stage."""
    import cosim.adapters.external  # noqa: F401  (registers external-files / external-zmq)

    out = {}
    for sensing in (False, True):
        out[sensing] = run_with_fluid(tmp_path_factory.mktemp("inproc"), "{backend: dmtp}", "run", sensing)
        assert out[sensing].status == "complete", out[sensing].message
    return out


@pytest.mark.parametrize("backend,sensing", [("external-files", False), ("external-zmq", True)])
def test_served_dmtp_gives_the_in_process_signals_bit_for_bit(backend: str, sensing: bool, inprocess_runs: Any,
                                                              tmp_path: Path) -> None:
    """files: the coordinator's 1 s checkpoints go over the wire too; zmq: with the sensing
    stage, whose surfaces come from the served backend (on-demand surface requests)."""
    res = run_with_fluid(tmp_path, f"{{backend: {backend}, serve: dmtp, timeout_s: 10}}", "run", sensing)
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
    from cosim import adapters
    from cosim.contract import FluidInit
    from cosim.physics.tank import EllipticalTank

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

