"""How fast the dashboard's run page of the 25 s CDLC loads in a real browser (not a test).

Starts ``slosh-cosim serve --http`` on a temporary service directory whose jobs root holds a
copy of the shipped scenarios, runs the CDLC (and, for the compare page, the same manoeuvre on
the ``modal`` fluid backend) and a 6-case sweep, then opens the pages in headless Chromium
(Debian's, driven by Playwright) and prints, best of 5: the run page from navigation start to
its data on screen (summary, plot and animation), and the size of what it fetched.

    python benchmarks/bench_dashboard.py [--screenshots DIR]

``--screenshots DIR`` also writes a PNG of each page (jobs, run, compare, sweeps, sweep): the
README's pictures come from here.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _api(url: str, token: str, path: str, payload: dict | None = None) -> dict:
    data = None if payload is None else json.dumps(payload).encode()
    req = urllib.request.Request(url + path, data=data, headers={"Authorization": f"Bearer {token}",
                                                                  "Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=30) as r:
        return json.loads(r.read())


def _wait(url: str, token: str, job_id: str) -> None:
    while True:
        job = next(j for j in _api(url, token, "/api/jobs")["jobs"] if j["id"] == job_id)
        if job["state"] in ("complete", "incomplete", "failed", "cancelled"):
            return
        time.sleep(0.2)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--screenshots", type=Path, help="write a PNG of each page here")
    a = ap.parse_args()
    from playwright.sync_api import sync_playwright

    tmp = Path(tempfile.mkdtemp(prefix="bench_dashboard_"))
    root = tmp / "jobs"
    shutil.copytree(REPO / "scenarios", root / "scenarios")
    subprocess.run([sys.executable, "-m", "cosim.cli", "sweep", str(root / "scenarios" / "sweeps" / "smoke_sweep.yaml"),
                    "--out", str(root / "sweeps" / "smoke_sweep"), "--workers", "1"], cwd=root, check=True,
                   capture_output=True)
    svc = tmp / "service"
    port, http = _free_port(), _free_port()
    root_flag = ["--allow-root"] if os.geteuid() == 0 else []
    proc = subprocess.Popen([sys.executable, "-m", "cosim.cli", "serve", "--dir", str(svc), "--port", str(port),
                             "--pub-port", str(port + 1), "--http", f"127.0.0.1:{http}", "--jobs-root", str(root),
                             *root_flag], cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
    try:
        while not (svc / "service.json").exists() or "http" not in (svc / "service.json").read_text():
            time.sleep(0.05)
        url, token = f"http://127.0.0.1:{http}", (svc / "token").read_text().strip()
        cdlc = _api(url, token, "/api/submit", {"scenario": "scenarios/cdlc_70kmh.yaml"})["job"]["id"]
        modal_text = (root / "scenarios" / "cdlc_70kmh.yaml").read_text().replace(
            "  backend: dmtp\n  frequency_scale: 1.05\n  damping_scale: 0.67\n", "  backend: modal\n")
        modal = _api(url, token, "/api/submit", {"yaml": modal_text, "filename": "cdlc_70kmh_modal.yaml"})["job"]["id"]
        _wait(url, token, cdlc)
        _wait(url, token, modal)
        with sync_playwright() as p:
            b = p.chromium.launch(executable_path=shutil.which("chromium") or "/usr/bin/chromium", args=ARGS)
            ctx = b.new_context(viewport={"width": 1300, "height": 900})
            pg = ctx.new_page()
            pg.goto(f"{url}/login?token={token}")
            pg.wait_for_selector("#conn[data-state=live]")
            fetched: list[int] = []
            pg.on("response", lambda r: fetched.append(int(r.headers.get("content-length", "0") or 0)))
            times = []
            for _ in range(5):
                fetched.clear()
                pg.goto(f"{url}/run/job~{cdlc}")
                pg.wait_for_selector("body[data-loaded='1']", timeout=30000)
                times.append(pg.evaluate("performance.now()"))
            print(f"run page of the 25 s CDLC ({len(_api(url, token, f'/api/runs/job~{cdlc}')['signals'])} signals "
                  f"recorded, 2501 samples): {min(times):.0f} ms best of 5 (median {sorted(times)[2]:.0f} ms), "
                  f"navigation start to summary, plot and animation on screen; {sum(fetched) / 1024:.0f} KiB fetched "
                  f"(target <= 1000 ms)")
            if a.screenshots:
                a.screenshots.mkdir(parents=True, exist_ok=True)
                pg.goto(f"{url}/run/job~{cdlc}")
                pg.wait_for_selector("body[data-loaded='1']")
                pg.click("#play")
                pg.wait_for_timeout(2500)
                pg.click("#play")
                pg.screenshot(path=str(a.screenshots / "run.png"), full_page=False)
                pg.goto(f"{url}/compare?runs=job~{cdlc},job~{modal}")
                pg.wait_for_selector("body[data-loaded='1']")
                pg.screenshot(path=str(a.screenshots / "compare.png"))
                pg.goto(f"{url}/sweep/smoke_sweep")
                pg.wait_for_selector("body[data-loaded='1']")
                while not pg.evaluate("document.getElementById('sweep-plot').naturalWidth > 0"):
                    time.sleep(0.05)
                pg.screenshot(path=str(a.screenshots / "sweep.png"))
                pg.goto(url + "/")
                pg.wait_for_selector("#conn[data-state=live]")
                long = (root / "scenarios" / "cdlc_70kmh.yaml").read_text().replace("stop_time_s: 25.0",
                                                                                    "stop_time_s: 600.0")
                job = _api(url, token, "/api/submit", {"yaml": long, "filename": "cdlc_long.yaml"})["job"]["id"]
                pg.wait_for_selector(f"tr[data-job='{job}'][data-state=running]")
                pg.wait_for_timeout(3000)
                pg.screenshot(path=str(a.screenshots / "jobs.png"))
                _api(url, token, f"/api/jobs/{job}/cancel", {})
                print(f"screenshots in {a.screenshots}")
            b.close()
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(20)
        shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
