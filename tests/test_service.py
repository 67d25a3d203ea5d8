"""The job service over ZeroMQ on a random loopback port: concurrent jobs, a killed worker,
bad messages, cancel, restart, token. Every wait is bounded (poller timeouts)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import zmq
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cosim.service.client import ServiceClient, ServiceError
from cosim.service.protocol import MAX_MESSAGE_BYTES, ProtocolError, decode_request
from cosim.service.server import Service, ServiceConfig, ServiceConfigError
from tests.conftest import REPO

SMOKE = (REPO / "scenarios" / "smoke.yaml").read_text()
LONG = SMOKE.replace("stop_time_s: 6.0", "stop_time_s: 60.0").replace("name: smoke", "name: long")
"""The smoke scenario run for 60 s simulated (a few seconds of wall time): a job to kill or cancel."""


ROOT = os.geteuid() == 0
AS_ROOT = ["--allow-root"] if ROOT else []
"""The test machine may run as root (CI containers): the service must then be told."""


def _start(directory: Path, workers: int = 3,
           extra: tuple[str, ...] = ()) -> tuple[subprocess.Popen, ServiceClient, str]:
    (directory / "service.json").unlink(missing_ok=True)
    proc = subprocess.Popen([sys.executable, "-m", "cosim.cli", "serve", "--dir", str(directory), "--port", "0",
                             "--workers", str(workers), *AS_ROOT, *extra], cwd=REPO, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT)
    deadline = time.monotonic() + 30
    while not (directory / "service.json").exists():
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            raise RuntimeError(f"service did not start: {proc.stdout.read().decode() if proc.stdout else ''}")
        time.sleep(0.05)
    info = json.loads((directory / "service.json").read_text())
    client = ServiceClient(info["endpoint"], token=(directory / "token").read_text().strip(), timeout_s=10.0)
    return proc, client, info["events"]


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(15)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(5)


@pytest.fixture(scope="module")
def service(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[ServiceClient, str, Path]]:
    d = tmp_path_factory.mktemp("service")
    proc, client, events = _start(d)
    try:
        yield client, events, d
    finally:
        _stop(proc)


def _wait_progress(client: ServiceClient, job_id: str, timeout_s: float = 30.0) -> dict:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        j = client.status(job_id)
        if j["state"] == "running" and j["t_s"] > 0 and j["pid"]:
            return j
        assert j["state"] in ("queued", "running"), j
        time.sleep(0.05)
    raise AssertionError(f"job {job_id} never showed progress")


def test_three_jobs_one_worker_killed(service: tuple[ServiceClient, str, Path]) -> None:
    client, events, _ = service
    sub = zmq.Context.instance().socket(zmq.SUB)
    sub.setsockopt(zmq.LINGER, 0)
    sub.setsockopt(zmq.SUBSCRIBE, b"job.")
    sub.connect(events)
    time.sleep(0.3)  # let the subscription reach the publisher
    ids: list[str] = []
    threads = [threading.Thread(target=lambda t=t, p=p: ids.append(client.submit_yaml(t, plot=p)["id"]))
               for t, p in ((SMOKE, True), (LONG, False), (SMOKE, False))]
    for th in threads:
        th.start()
    for th in threads:
        th.join(15)
    assert len(ids) == 3
    victim = next(i for i in ids if client.status(i)["name"] == "long")
    j = _wait_progress(client, victim)
    assert j["stop_time_s"] == 60.0 and j["rate"] > 0 and j["eta_s"] > 0
    os.kill(j["pid"], signal.SIGKILL)
    finals = {i: client.wait(i, timeout_s=60) for i in ids}
    assert finals[victim]["state"] == "failed"
    assert finals[victim]["message"] == "worker process died (signal 9)"
    for i in ids:
        if i != victim:
            assert finals[i]["state"] == "complete", finals[i]
            res = client.result(i)
            assert res["metrics"]["peak_LTR_trailer"] > 0
            assert Path(res["run_dir"], "metrics.json").exists()
    assert client.ping()["ok"]
    seen = []
    while sub.poll(200, zmq.POLLIN):
        topic, body = sub.recv_multipart()
        seen.append(json.loads(body))
    sub.close(0)
    assert any(e["type"] == "progress" and e["job_id"] == victim for e in seen)
    assert any(e["type"] == "state" and e["job_id"] == victim and e["state"] == "failed" for e in seen)
    assert {j["id"] for j in client.jobs()} >= set(ids)


def test_cancel_running_job(service: tuple[ServiceClient, str, Path]) -> None:
    client, _, _ = service
    job = client.submit_yaml(LONG, plot=False)
    _wait_progress(client, job["id"])
    assert client.cancel(job["id"])["id"] == job["id"]
    assert client.wait(job["id"], timeout_s=20)["state"] == "cancelled"
    with pytest.raises(ServiceError) as err:
        client.cancel(job["id"])
    assert err.value.code == "not-cancellable"


BAD_FRAMES = [
    b"\xff\xfe not utf-8",
    b"{not json",
    b"[1, 2, 3]",
    b'{"type": "ping"}',
    b'{"v": 2, "type": "ping"}',
    b'{"v": "1", "type": "ping"}',
    b'{"v": 1, "type": "launch-missiles"}',
    b'{"v": 1, "type": "status"}',
    b'{"v": 1, "type": "status", "job_id": "nope"}',
    b'{"v": 1, "type": "submit"}',
    b'{"v": 1, "type": "submit", "scenario_yaml": "name: x\\nstop_time_s: -1\\n"}',
    b'{"v": 1, "type": "submit", "scenario_yaml": ": : :"}',
    b'{"v": 1, "type": "submit", "scenario_path": "/no/such/file.yaml"}',
    b'{"v": 1, "type": "ping", "extra": 1}',
    b'{"v": 1, "type": "jobs", "limit": -5}',
    b'{"v": 1, "type": "ping"}' + b" " * (MAX_MESSAGE_BYTES + 10),
]


def test_bad_messages_get_error_replies(service: tuple[ServiceClient, str, Path]) -> None:
    client, _, _ = service
    codes = []
    for frame in BAD_FRAMES:
        reply = client.raw(frame)
        assert reply["v"] == 1 and reply["ok"] is False and reply["error"], (frame[:60], reply)
        codes.append(reply["code"])
    assert codes[:3] == ["bad-json", "bad-json", "bad-message"]
    # without the token a JSON object learns nothing more than that
    assert set(codes[3:-1]) == {"unauthorized"}
    assert codes[-1] == "too-large" and "exceeds the limit" in client.raw(BAD_FRAMES[-1])["error"]
    authed = [client.raw(json.dumps({**json.loads(f), "token": client.token}).encode())["code"]
              for f in BAD_FRAMES[3:6]]
    assert authed == ["bad-version"] * 3
    # with the token, the submitted scenario itself is checked (a bad one: the field named)
    authed = json.dumps({**json.loads(BAD_FRAMES[10]), "token": client.token}).encode()
    assert "stop_time_s" in client.raw(authed)["error"]
    # a multi-frame request from a DEALER
    d = zmq.Context.instance().socket(zmq.DEALER)
    d.setsockopt(zmq.LINGER, 0)
    d.connect(client.endpoint)
    d.send_multipart([b"a", b"b"])
    assert d.poll(5000, zmq.POLLIN)
    assert json.loads(d.recv_multipart()[-1])["code"] == "bad-message"
    d.close(0)
    assert client.ping()["ok"]


@settings(max_examples=40, deadline=None, suppress_health_check=list(HealthCheck))
@given(st.one_of(st.binary(max_size=200),
                 st.dictionaries(st.sampled_from(["v", "type", "job_id", "token", "scenario_yaml", "limit"]),
                                 st.one_of(st.none(), st.integers(), st.text(max_size=20), st.booleans()),
                                 max_size=5).map(lambda d: json.dumps(d).encode())))
def test_fuzzed_messages_never_crash_it(service: tuple[ServiceClient, str, Path], frame: bytes) -> None:
    client, _, _ = service
    reply = client.raw(frame)
    assert reply["v"] == 1 and isinstance(reply["ok"], bool)


def test_restart_fails_running_and_runs_queued(tmp_path: Path) -> None:
    proc, client, _ = _start(tmp_path, workers=1)
    try:
        long = client.submit_yaml(LONG, plot=False)
        short = client.submit_yaml(SMOKE, plot=False)
        j = _wait_progress(client, long["id"])
        assert client.status(short["id"])["state"] == "queued"
        extra = client.submit_yaml(SMOKE, plot=False)
        assert client.cancel(extra["id"])["state"] == "cancelled"  # a queued job is cancelled at once
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
        deadline = time.monotonic() + 10  # the orphaned worker notices and stops itself
        while time.monotonic() < deadline:
            try:
                os.kill(j["pid"], 0)
            except ProcessLookupError:
                break
            time.sleep(0.1)
        else:
            os.kill(j["pid"], signal.SIGKILL)
            raise AssertionError("orphaned worker kept running")
    finally:
        _stop(proc)
    proc, client, _ = _start(tmp_path, workers=1)
    try:
        a = client.status(long["id"])
        assert a["state"] == "failed" and a["message"] == "service restarted while the job was running"
        assert client.wait(short["id"], timeout_s=60)["state"] == "complete"
    finally:
        _stop(proc)


def test_token_and_bind_rules(tmp_path: Path) -> None:
    with pytest.raises(ServiceConfigError, match="--allow-remote"):
        ServiceConfig(tmp_path, host="0.0.0.0", allow_root=ROOT).check()
    with pytest.raises(ServiceConfigError, match="token"):
        ServiceConfig(tmp_path, host="0.0.0.0", allow_remote=True, allow_root=ROOT).check()
    ServiceConfig(tmp_path, host="0.0.0.0", allow_remote=True, token="x" * 16, allow_root=ROOT).check()  # not bound
    svc = Service(ServiceConfig(tmp_path, port=0, token="s3cret-token-0123", allow_root=ROOT))
    svc.bind()
    th = threading.Thread(target=svc.serve_forever, daemon=True)
    th.start()
    try:
        with pytest.raises(ServiceError) as err:
            ServiceClient(svc.endpoint, token="").ping()
        assert err.value.code == "unauthorized"
        assert ServiceClient(svc.endpoint, token="s3cret-token-0123").ping()["ok"]
    finally:
        svc.stop()
        th.join(10)
    assert not th.is_alive()


def test_decode_request_unit() -> None:
    assert decode_request(b'{"v": 1, "type": "status", "job_id": "abc"}').job_id == "abc"  # type: ignore[union-attr]
    with pytest.raises(ProtocolError, match="job_id"):
        decode_request(b'{"v": 1, "type": "cancel"}')


def test_cli_client_commands(service: tuple[ServiceClient, str, Path], capsys) -> None:  # type: ignore[no-untyped-def]
    from cosim.cli import main

    _, _, d = service
    smoke = REPO / "scenarios" / "smoke.yaml"
    assert main(["submit", "--dir", str(d), str(smoke), "--no-plot", "--wait", "--wait-timeout", "60"]) == 0
    out = capsys.readouterr().out
    job_id = out.split()[0]
    assert f"{job_id}  complete" in out
    assert main(["status", "--dir", str(d), job_id, "--metrics"]) == 0
    out = capsys.readouterr().out
    assert "run directory:" in out and "peak_LTR_trailer" in out
    assert main(["jobs", "--dir", str(d), "--state", "complete"]) == 0
    assert job_id in capsys.readouterr().out
    assert main(["status", "--dir", str(d), "no-such-job"]) == 2
    assert main(["cancel", "--dir", str(d), job_id]) == 1  # complete: nothing to cancel
