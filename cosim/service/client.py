"""Client of the job service: one fresh REQ socket per request, bounded by a timeout.

``ServiceClient("tcp://127.0.0.1:5570").submit_yaml(text)`` and friends return the reply
dict (``{"v": 1, "ok": True, ...}``); an error reply raises :class:`ServiceError` with the
service's message, a silent service raises :class:`ServiceTimeout`. Never hangs.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import zmq

from cosim.service.protocol import PROTOCOL_VERSION, ProgressEvent

DEFAULT_ENDPOINT = "tcp://127.0.0.1:5570"


class ServiceError(RuntimeError):
    """The service answered ``ok: false``; ``code`` is its short reason."""

    def __init__(self, code: str, message: str) -> None:
        super().__init__(message)
        self.code = code


class ServiceTimeout(TimeoutError):
    """No reply within the timeout."""


def endpoints_from_dir(directory: str | Path) -> tuple[str, str]:
    """The command and event endpoints a running service wrote to ``<dir>/service.json``."""
    info = json.loads((Path(directory) / "service.json").read_text())
    return str(info["endpoint"]), str(info["events"])


def token_from_dir(directory: str | Path) -> str | None:
    """The token a service keeps in ``<dir>/token`` (None when there is none or it cannot be
    read: then the service answers ``unauthorized``)."""
    try:
        return (Path(directory) / "token").read_text().strip() or None
    except OSError:
        return None


class ServiceClient:
    """Requests to one service endpoint.

    Args:
        endpoint: ``tcp://host:port`` of the command socket.
        token: shared secret (default ``$SLOSH_COSIM_TOKEN``).
        timeout_s: longest wait for one reply [s].
    """

    def __init__(self, endpoint: str = DEFAULT_ENDPOINT, token: str | None = None, timeout_s: float = 10.0,
                 context: zmq.Context | None = None) -> None:
        self.endpoint = endpoint
        self.token = token if token is not None else os.environ.get("SLOSH_COSIM_TOKEN")
        self.timeout_s = timeout_s
        self.ctx = context or zmq.Context.instance()

    def raw(self, frame: bytes, timeout_s: float | None = None) -> dict[str, Any]:
        """Send one raw frame, return the decoded reply (no ``ok`` check); for tests and tools."""
        sock = self.ctx.socket(zmq.REQ)
        sock.setsockopt(zmq.LINGER, 0)
        try:
            sock.connect(self.endpoint)
            sock.send(frame)
            if not sock.poll(int(1000 * (timeout_s or self.timeout_s)), zmq.POLLIN):
                raise ServiceTimeout(f"{self.endpoint}: no reply within {timeout_s or self.timeout_s:g} s")
            return json.loads(sock.recv())
        finally:
            sock.close(0)

    def request(self, type_: str, **fields: Any) -> dict[str, Any]:
        msg = {"v": PROTOCOL_VERSION, "type": type_, **{k: v for k, v in fields.items() if v is not None}}
        if self.token:
            msg["token"] = self.token
        reply = self.raw(json.dumps(msg).encode())
        if not reply.get("ok"):
            raise ServiceError(str(reply.get("code", "error")), str(reply.get("error", reply)))
        return reply

    def ping(self) -> dict[str, Any]:
        return self.request("ping")

    def submit_yaml(self, text: str, scenario_dir: str | None = None, name: str | None = None,
                    plot: bool = True) -> dict[str, Any]:
        """Submit scenario YAML text; returns the queued job (JobInfo dict)."""
        return self.request("submit", scenario_yaml=text, scenario_dir=scenario_dir, name=name, plot=plot)["job"]

    def submit_path(self, path: str | Path, name: str | None = None, plot: bool = True) -> dict[str, Any]:
        """Submit a scenario file that the service can read (same machine or shared disk)."""
        return self.request("submit", scenario_path=str(Path(path).resolve()), name=name, plot=plot)["job"]

    def status(self, job_id: str) -> dict[str, Any]:
        return self.request("status", job_id=job_id)["job"]

    def cancel(self, job_id: str) -> dict[str, Any]:
        return self.request("cancel", job_id=job_id)["job"]

    def jobs(self, state: str | None = None, limit: int = 100) -> list[dict[str, Any]]:
        return self.request("jobs", state=state, limit=limit)["jobs"]

    def result(self, job_id: str) -> dict[str, Any]:
        """``{"job", "run_dir", "metrics"}`` of a job."""
        return self.request("result", job_id=job_id)

    def wait(self, job_id: str, timeout_s: float = 60.0, poll_s: float = 0.2) -> dict[str, Any]:
        """Poll until the job reaches a final state; raises :class:`ServiceTimeout`."""
        deadline = time.monotonic() + timeout_s
        while True:
            job = self.status(job_id)
            if job["state"] in ("complete", "incomplete", "failed", "cancelled"):
                return job
            if time.monotonic() > deadline:
                raise ServiceTimeout(f"job {job_id} still {job['state']} after {timeout_s:g} s")
            time.sleep(poll_s)


def watch(events_endpoint: str, job_id: str | None = None, timeout_s: float = 60.0,
          context: zmq.Context | None = None) -> Iterator[ProgressEvent]:
    """Yield the published events (of one job, or all) until a final state or ``timeout_s`` [s]."""
    ctx = context or zmq.Context.instance()
    sub = ctx.socket(zmq.SUB)
    sub.setsockopt(zmq.LINGER, 0)
    sub.setsockopt(zmq.SUBSCRIBE, f"job.{job_id}".encode() if job_id else b"job.")
    sub.connect(events_endpoint)
    deadline = time.monotonic() + timeout_s
    try:
        while (left := deadline - time.monotonic()) > 0:
            if not sub.poll(int(1000 * min(left, 0.5)), zmq.POLLIN):
                continue
            frames = sub.recv_multipart()
            if len(frames) != 2:
                continue
            ev = ProgressEvent.model_validate_json(frames[1])
            yield ev
            if job_id and ev.type == "state" and ev.state in ("complete", "incomplete", "failed", "cancelled"):
                return
    finally:
        sub.close(0)
