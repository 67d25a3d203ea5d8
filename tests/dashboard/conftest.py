"""A job service with the dashboard (``serve --http``) in a subprocess, on fixed free ports so
that a restart comes back at the same addresses; run directories of the smoke scenario."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from tests.conftest import REPO

AS_ROOT = ["--allow-root"] if os.geteuid() == 0 else []


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@dataclass
class Served:
    """A running ``serve --http``: its directory, addresses, token and process."""

    directory: Path
    port: int
    http_port: int
    token: str
    jobs_root: Path = REPO
    proc: subprocess.Popen | None = None
    pub_port: int = field(default_factory=free_port)
    """Its own free port (port + 1 may be another process's)."""

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.http_port}"

    def start(self) -> None:
        (self.directory / "service.json").unlink(missing_ok=True)
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "cosim.cli", "serve", "--dir", str(self.directory), "--port", str(self.port),
             "--pub-port", str(self.pub_port), "--http", f"127.0.0.1:{self.http_port}", "--workers", "2", "--jobs-root",
             str(self.jobs_root), *AS_ROOT], cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + 30
        while True:
            info = self.directory / "service.json"
            if info.exists() and "http" in json.loads(info.read_text() or "{}"):
                break
            if self.proc.poll() is not None or time.monotonic() > deadline:
                self.stop()
                raise RuntimeError(f"serve --http did not start: {self.proc.stdout.read().decode()}")  # type: ignore[union-attr]
            time.sleep(0.05)
        self.token = (self.directory / "token").read_text().strip()

    def stop(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(15)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)

    def request(self, path: str, data: bytes | None = None, headers: dict[str, str] | None = None,
                auth: bool = True, method: str | None = None) -> tuple[int, dict[str, str], bytes]:
        """(status, headers, body) of one HTTP request (no redirects followed)."""
        h = dict(headers or {})
        if auth:
            h["Authorization"] = f"Bearer {self.token}"
        req = urllib.request.Request(self.url + path, data=data, headers=h, method=method)

        class NoRedirect(urllib.request.HTTPRedirectHandler):
            def redirect_request(self, *a, **k):  # type: ignore[no-untyped-def]
                return None

        opener = urllib.request.build_opener(NoRedirect)
        try:
            with opener.open(req, timeout=20) as r:
                return r.status, dict(r.headers), r.read()
        except urllib.error.HTTPError as e:
            return e.code, dict(e.headers), e.read()

    def json(self, path: str, payload: dict | None = None, auth: bool = True) -> tuple[int, dict]:
        data = None if payload is None else json.dumps(payload).encode()
        status, _, body = self.request(path, data, {"Content-Type": "application/json"} if data else None, auth)
        return status, json.loads(body)

    def wait_job(self, job_id: str, timeout_s: float = 60.0) -> dict:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            _, r = self.json("/api/jobs")
            job = next(j for j in r["jobs"] if j["id"] == job_id)
            if job["state"] in ("complete", "incomplete", "failed", "cancelled"):
                return job
            time.sleep(0.1)
        raise AssertionError(f"job {job_id} did not finish")


@contextmanager
def serving(tmp_path_factory: pytest.TempPathFactory, jobs_root: Path = REPO) -> Iterator[Served]:
    """``serve --http`` in a new service directory, stopped on exit."""
    s = Served(tmp_path_factory.mktemp("dash") / "service", free_port(), free_port(), "", jobs_root=jobs_root)
    s.directory.mkdir()
    s.start()
    try:
        yield s
    finally:
        s.stop()


@pytest.fixture(scope="module")
def served(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Served]:
    with serving(tmp_path_factory) as s:
        yield s
