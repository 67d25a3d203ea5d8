"""The dashboard's HTTP side against a real ``serve --http``: authentication, submission with
validation messages, live events, cancel, confinement of run and file names, bad ``--http``."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import time

from tests.conftest import REPO
from tests.dashboard.conftest import AS_ROOT, Served

BAD_YAML = "name: broken\nstop_time_s: -3\ntank:\n  fill: 1.7\n"


def test_unauthenticated_requests_are_refused(served: Served) -> None:
    for path in ("/api/jobs", "/api/scenarios", "/api/events", "/api/runs/job~x", "/api/sweeps"):
        status, _, body = served.request(path, auth=False)
        assert status == 401 and json.loads(body)["error"] == "unauthorized", path
    status, headers, _ = served.request("/", auth=False)
    assert status == 303 and headers["location"] == "/login"
    status, _, body = served.request("/api/jobs", headers={"Authorization": "Bearer not-the-token"}, auth=False)
    assert status == 401
    status, _, body = served.request("/api/submit", json.dumps({"scenario": "scenarios/smoke.yaml"}).encode(),
                                     {"Content-Type": "application/json"}, auth=False)
    assert status == 401
    status, _, body = served.request("/login?token=wrong", auth=False)
    assert status == 401 and b'id="login-error"' in body and b"not the service" in body
    status, _, _ = served.request("/static/dashboard.js", auth=False)  # code only, no data: open
    assert status == 200


def test_login_sets_a_session_cookie_not_the_token(served: Served) -> None:
    status, headers, _ = served.request(f"/login?token={served.token}", auth=False)
    assert status == 303 and headers["location"] == "/"
    cookie = headers["set-cookie"]
    assert "HttpOnly" in cookie and "SameSite=strict" in cookie.replace("Strict", "strict")
    value = cookie.split(";")[0].split("=", 1)[1]
    assert served.token not in cookie
    status, headers, body = served.request("/", headers={"Cookie": f"slosh_dashboard={value}"}, auth=False)
    assert status == 200 and b'data-page="jobs"' in body
    assert "script-src 'self'" in headers["content-security-policy"]
    status, _, _ = served.request("/api/jobs", headers={"Cookie": "slosh_dashboard=forged"}, auth=False)
    assert status == 401


def test_a_malformed_upload_gets_the_file_line_and_field(served: Served) -> None:
    status, r = served.json("/api/submit", {"yaml": BAD_YAML, "filename": "mine.yaml"})
    assert status == 400 and r["error"] == "bad-scenario"
    where = {(p["file"], p["line"], p["field"]) for p in r["problems"]}
    assert ("mine.yaml", 2, "stop_time_s") in where and ("mine.yaml", 4, "tank.fill") in where
    assert "Traceback" not in r["message"]
    status, r = served.json("/api/submit", {"yaml": "a: [unclosed\n", "filename": "x.yaml"})
    assert status == 400 and r["problems"][0]["file"] == "x.yaml"
    status, _, body = served.request("/api/submit", b"scenario=smoke",
                                     {"Content-Type": "application/x-www-form-urlencoded"})
    assert status == 400 and b"send JSON" in body  # a cross-site form cannot post here
    status, r = served.json("/api/submit", {"scenario": "../../etc/passwd"})
    assert status == 400 and "not one of the offered" in r["message"]
    status, _, body = served.request("/api/submit", b"{" * 300_000, {"Content-Type": "application/json"})
    assert status == 400 and b"larger than" in body


def test_submit_watch_and_read_the_run(served: Served) -> None:
    import urllib.request

    req = urllib.request.Request(served.url + "/api/events", headers={"Authorization": f"Bearer {served.token}"})
    stream = urllib.request.urlopen(req, timeout=30)
    first = stream.readline() + stream.readline()
    assert first.startswith(b"retry: 1000")
    status, r = served.json("/api/submit", {"scenario": "scenarios/smoke.yaml"})
    assert status == 200 and r["job"]["state"] == "queued"
    job_id = r["job"]["id"]
    seen, deadline = [], time.monotonic() + 60
    while time.monotonic() < deadline:
        line = stream.readline()
        if line.startswith(b"data: ") and b'"job_id"' in line:
            ev = json.loads(line[6:])
            if ev["job_id"] == job_id:
                seen.append((ev["type"], ev["state"]))
                if ev["state"] == "complete":
                    break
    stream.close()
    assert ("state", "running") in seen and ("progress", "running") in seen and seen[-1] == ("state", "complete")
    ref = f"job~{job_id}"
    status, s = served.json(f"/api/runs/{ref}")
    assert status == 200 and s["status"] == "complete" and s["metrics"]["peak_LTR_trailer"] > 0
    status, d = served.json(f"/api/runs/{ref}/signals?names=liquid_Mx_Nm,LTR_trailer&points=200")
    assert status == 200 and d["decimated"] and len(d["t"]) == len(d["series"]["LTR_trailer"])
    status, d = served.json(f"/api/runs/{ref}/animation")
    assert status == 200 and len(d["t"]) == len(d["theta_rad"]) == len(d["offset_m"]) > 100
    status, headers, body = served.request(f"/api/runs/{ref}/files/timeseries.csv")
    assert status == 200 and "attachment" in headers["content-disposition"] and body.startswith(b"time_s")
    for bad in (f"/api/runs/{ref}/files/checkpoint.snap", f"/api/runs/{ref}/files/..%2F..%2Ftoken",
                "/api/runs/job~..%2F..%2Fetc", "/api/runs/job~nosuchjob", "/api/runs/sweep~x~y"):
        status, _, body = served.request(bad)
        assert status in (400, 404), bad
        assert served.token.encode() not in body
    status, r = served.json(f"/api/runs/{ref}/signals?names=nope")
    assert status == 404 and "no signal" in r["message"]
    status, r = served.json(f"/api/runs/{ref}/signals?names=LTR_trailer&points=5")
    assert status == 400 and "10..200000" in r["message"]


def test_cancel_a_running_job(served: Served) -> None:
    long = (REPO / "scenarios" / "smoke.yaml").read_text().replace("stop_time_s: 6.0", "stop_time_s: 120.0")
    status, r = served.json("/api/submit", {"yaml": long, "filename": "long.yaml"})
    assert status == 200
    job_id = r["job"]["id"]
    deadline = time.monotonic() + 30
    while served.json("/api/jobs")[1]["jobs"][0]["state"] != "running" and time.monotonic() < deadline:
        time.sleep(0.05)
    status, r = served.json(f"/api/jobs/{job_id}/cancel", {})
    assert status == 200
    assert served.wait_job(job_id)["state"] == "cancelled"
    status, r = served.json(f"/api/jobs/{job_id}/cancel", {})
    assert status == 409 and r["error"] == "not-cancellable"


def test_bad_http_addresses_exit_2(tmp_path) -> None:
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen(1)
        port = busy.getsockname()[1]
        for http, why in (("nonsense", "expected [HOST:]PORT"), ("0.0.0.0:8123", "--allow-remote"),
                          (f"127.0.0.1:{port}", "cannot bind"), ("70000", "outside 0..65535")):
            p = subprocess.run([sys.executable, "-m", "cosim.cli", "serve", "--dir", str(tmp_path / "s"), "--port", "0",
                                "--http", http, *AS_ROOT], cwd=REPO, capture_output=True, text=True, timeout=60)
            assert p.returncode == 2 and why in p.stderr and "Traceback" not in p.stderr, (http, p.stderr)
